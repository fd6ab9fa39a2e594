#!/usr/bin/env python3
"""Lays each silence of a real-time run (tests/bench/loop_report) beside what the machine did
meanwhile (tests/bench/thread_trace): deploy/soak.sh --trace. Usage:
    stall_report.py LOOP.json TRACE.json PIDS.txt [MIN_MS (default 20)]
For every silence of at least MIN_MS: which stream went quiet, for how long, each CPU's
heartbeat lateness overlapping it (a frozen CPU), and the silent process's threads' windows in
it (waited for a CPU = starved by the guest's scheduler; ran = busy; neither = blocked, or on a
frozen CPU). Ends with a verdict count."""
import json
import sys


def main():
    if len(sys.argv) not in (4, 5):
        sys.exit(__doc__)
    loop = json.load(open(sys.argv[1]))
    trace = json.load(open(sys.argv[2]))
    pids = {}
    for line in open(sys.argv[3]):
        f = line.split()
        if len(f) == 2 and f[1].lstrip('-').isdigit():
            pids[f[0]] = int(f[1])
    min_ms = float(sys.argv[4]) if len(sys.argv) == 5 else 20.0
    interval_ns = trace.get("interval_ms", 10) * 1e6
    owners = {"state": ["stewart-plant"], "reference": ["stewart-cueing"]}
    controllers = [n for n in pids if n.startswith("stewart-controller")]
    verdicts = {}
    shown = 0
    for s in loop.get("silences", []):
        if s["ms"] < min_ms:
            continue
        t0, t1 = s["start_ns"], s["start_ns"] + s["ms"] * 1e6
        stream = s["stream"]
        names = owners.get(stream.split("/")[0], controllers)
        frozen = []
        for c in trace.get("cpus", []):
            for st in c.get("stalls", []):
                a, b = st["start_ns"], st["start_ns"] + st["ms"] * 1e6
                if a < t1 and b > t0:
                    frozen.append("cpu%d heartbeat %.1f ms late" % (c["cpu"], st["ms"]))
        busy, starved, faults = [], [], []
        for t in trace.get("threads", []):
            if t["pid"] not in [pids.get(n) for n in names]:
                continue
            for w in t.get("windows", []):
                if not (t0 - interval_ns <= w["end_ns"] <= t1 + interval_ns):
                    continue
                tag = "%s/%s cpu%d" % (t["process"], t["thread"], w["cpu"])
                if w["wait_ms"] > 3.0:
                    starved.append("%s waited %.1f ms" % (tag, w["wait_ms"]))
                if w["run_ms"] > 0.9 * trace.get("interval_ms", 10):
                    busy.append("%s ran %.1f ms" % (tag, w["run_ms"]))
                if w["majflt"] > 0:
                    faults.append("%s %d major faults" % (tag, w["majflt"]))
        if frozen:
            verdict = "CPU frozen"
        elif starved:
            verdict = "starved by the guest scheduler"
        elif busy or faults:
            verdict = "busy in the process"
        else:
            verdict = "blocked (no CPU frozen, no wait, no run)"
        verdicts[verdict] = verdicts.get(verdict, 0) + 1
        if shown < 8:
            print("%-12s silent %6.1f ms: %s; %s" % (
                stream, s["ms"], verdict,
                "; ".join((frozen + starved + busy + faults)[:4]) or "-"))
            shown += 1
    hb = ", ".join("cpu%d max %.1f ms (%d over 5 ms)" % (
        c["cpu"], c["late_max_us"] * 1e-3, len(c["stalls"])) for c in trace.get("cpus", []))
    listed = "" if loop.get("silences_over_5ms", 0) <= len(loop.get("silences", [])) else \
        " (of the %d longest silences loop_report lists)" % len(loop.get("silences", []))
    print("silences >= %.0f ms%s: %s; heartbeats: %s" % (
        min_ms, listed, ", ".join("%d %s" % (n, v) for v, n in sorted(verdicts.items())) or "none",
        hb))


if __name__ == "__main__":
    main()
