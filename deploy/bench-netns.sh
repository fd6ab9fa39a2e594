#!/usr/bin/env bash
# State -> command latency across a veth link against loopback, one run of each, side by side
# (docs/deploy.md; not a test). The same real-time deployment (paper trajectory, engaged, one
# controller, SCHED_FIFO 60) for DURATION s: once on loopback, once with the plant in one network
# namespace and the controller, cueing and recorder in another, joined by veth links on a bridge
# (deploy/netns-lib.sh, deploy/cyclonedds-lan.xml). Root.
# Usage: bash deploy/bench-netns.sh [DURATION_S]   (default 30)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
duration="${1:-30}"
[ "$(id -u)" = 0 ] || { echo "bench-netns: run as root (ip netns, SCHED_FIFO)" >&2; exit 2; }
for b in services/stewart-launch/stewart-launch tests/bench/loop_report; do
  [ -x "$build/$b" ] || { echo "bench-netns: $build/$b missing: bash deploy/build.sh" >&2; exit 2; }
done
# shellcheck source=netns-lib.sh
. "$root/deploy/netns-lib.sh"
out=$(mktemp -d /tmp/stewart-bench-netns.XXXXXX)
tag="b$$"
trap 'netns_remove "$tag" plant ctrl' EXIT
netns_make "$tag" plant ctrl
cat > "$out/rt.toml" << 'TOML'
[service]
loop = "realtime"
realtime_priority = 60
standby_controllers = 0
[modes]
start_engaged = true
TOML
run() {  # NAME XML [LAUNCH ARGS...]
  local name="$1" xml="$2"
  shift 2
  CYCLONEDDS_URI="file://$xml" STEWART_DDS_INTERFACE=lan0 "$build/services/stewart-launch/stewart-launch" \
    --config "$out/rt.toml" --domain 160 --duration "$duration" --out "$out/$name" "$@" \
    > "$out/$name.log" 2>&1
  "$build/tests/bench/loop_report" "$out/$name/run.mcap" > "$out/$name.json"
}
run loopback "$root/deploy/cyclonedds-loopback.xml"
run veth "$root/deploy/cyclonedds-lan.xml" --netns "plant=$tag-plant" --netns "controller=$tag-ctrl" \
  --netns "cueing=$tag-ctrl" --netns "recorder=$tag-ctrl"
python3 - "$out" << 'PY'
import json, sys
out = sys.argv[1]
print("%-9s %8s %8s %9s %7s %9s" % ("link", "p50 us", "p99 us", "max us", "lost", "faults"))
for name in ("loopback", "veth"):
    r = json.load(open("%s/%s.json" % (out, name)))
    p = json.load(open("%s/%s/plant.json" % (out, name)))
    l = r["state_to_command_us"]
    print("%-9s %8.1f %8.1f %9.1f %7d %9s" % (name, l["p50"], l["p99"], l["max"],
          r.get("commands_lost", 0), hex(int(p["fault_bits"]))))
PY
echo "outputs: $out"
