#!/usr/bin/env python3
"""Checks of a deployment's outputs, shared by deploy/compose-test.sh and the namespace test
(tests/integration/netns_test.sh). Each prints what it found and exits 1 when the check fails.

  run_checks.py near SIM_JSON CONTROLLER_JSON   every field of stewart-sim's summary equals the
                                                controller's to 1e-9
  run_checks.py steps CONTROLLER_JSON N         the controller tracked N states
  run_checks.py no-loss RECORDER_JSON           no topic lost a sample
  run_checks.py modes STATES_CSV PATTERN        the platform's mode sequence (export CSV of
                                                stewart_platform_state) matches PATTERN, a
                                                regular expression over "ENGAGED FAULT ..."
  run_checks.py parked STATES_CSV               the last FAULT state is parked: the park pose
                                                [0 0 0.40 0 0 0] and at rest (3 mm, 3 mrad/s)
  run_checks.py neutral REFERENCE_CSV STATES_CSV  the last reference before the platform
                                                parks (platform time of its first PARKING
                                                state) is the neutral pose [0 0 0.55 0 0 0]
                                                (1 mm, 1 mrad), and the references before it
                                                had moved (some axis over 1 cm or 10 mrad)
  run_checks.py export TELEMETRY MCAP TOPIC DIR  runs TELEMETRY (stewart-telemetry) export of
                                                TOPIC into DIR and prints the CSV's path (for
                                                modes, parked, neutral)
"""
import csv
import json
import os
import re
import subprocess
import sys

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


def near(a, b, path, bad):
    if isinstance(a, dict):
        for k, v in a.items():
            near(v, b.get(k) if isinstance(b, dict) else None, path + "." + k, bad)
    elif isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            bad.append(path + ": lengths differ")
            return
        for i, (u, v) in enumerate(zip(a, b)):
            near(u, v, "%s[%d]" % (path, i), bad)
    elif isinstance(a, (int, float)) and not isinstance(a, bool):
        if not isinstance(b, (int, float)) or abs(a - b) > 1e-9:
            bad.append("%s: %r vs %r" % (path, a, b))
    elif a != b:
        bad.append("%s: %r vs %r" % (path, a, b))


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main(argv):
    what = argv[1] if len(argv) > 1 else ""
    if what == "near" and len(argv) == 4:
        bad = []
        near(json.load(open(argv[2])), json.load(open(argv[3])), "summary", bad)
        print("\n".join(bad[:10]) if bad else "equal to 1e-9 on every field of the sim's summary")
        return 1 if bad else 0
    if what == "steps" and len(argv) == 4:
        steps = json.load(open(argv[2]))["steps"]
        print("steps", steps)
        return 0 if steps == int(argv[3]) else 1
    if what == "no-loss" and len(argv) == 3:
        topics = json.load(open(argv[2]))["topics"]
        lost = {t: v["lost"] for t, v in topics.items() if v["lost"]}
        print(lost or "no topic lost a sample (%d topics)" % len(topics))
        return 1 if lost or not topics else 0
    if what == "modes" and len(argv) == 4:
        seq = []
        for r in rows(argv[2]):
            m = r["mode"].replace("MODE_", "")
            if not seq or seq[-1] != m:
                seq.append(m)
        text = " ".join(seq)
        print("modes:", text)
        return 0 if re.search(argv[3], text) else 1
    if what == "parked" and len(argv) == 3:
        last = None
        for r in rows(argv[2]):
            if r["mode"] == "MODE_FAULT":
                last = r
        if last is None:
            print("no FAULT state")
            return 1
        pose = [float(last["pose_" + a]) for a in AXES]
        rate = [float(last["pose_dot_" + a]) for a in AXES]
        print("last FAULT state: pose", pose, "rate", rate)
        target = [0, 0, 0.40, 0, 0, 0]
        ok = all(abs(p - t) < 0.003 for p, t in zip(pose, target)) and all(abs(v) < 0.003 for v in rate)
        return 0 if ok else 1
    if what == "neutral" and len(argv) == 4:
        parking = [float(r["platform_time"]) for r in rows(argv[3]) if r["mode"] == "MODE_PARKING"]
        end = parking[0] if parking else float("inf")
        refs = [[float(r["pose_" + a]) for a in AXES] for r in rows(argv[2])
                if float(r["platform_time"]) < end]
        if not refs:
            print("no reference before the platform parked")
            return 1
        spans = [max(p[i] for p in refs) - min(p[i] for p in refs) for i in range(6)]
        print("last reference before parking", refs[-1], "spans", spans)
        target = [0, 0, 0.55, 0, 0, 0]
        neutral = all(abs(p - t) < 0.001 for p, t in zip(refs[-1], target))
        return 0 if neutral and max(spans) > 0.01 else 1
    if what == "export" and len(argv) == 6:
        telemetry, mcap, topic, out = argv[2:6]
        subprocess.run([telemetry, "export", "-o", out, "--topic", topic, mcap], check=True,
                       stdout=subprocess.DEVNULL)
        print(os.path.join(out, topic + "_p0.csv"))
        return 0
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
