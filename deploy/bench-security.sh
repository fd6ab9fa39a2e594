#!/usr/bin/env bash
# What DDS Security costs the loop (docs/security.md; not a test): the loopback deployment
# unsecured, secured with the loop topics signed, and secured with them encrypted, side by side:
#   lockstep: steps per second of the paper scenario (20 000 steps, four processes and the
#     recorder), RUNS runs each, interleaved (this VM's loopback speed drifts), median;
#   real time: SECONDS s at 1 kHz (the default deployment, one hot standby), state -> command
#     latency p50/p99/max (tests/bench/loop_report), ride-through ticks, faults.
# Usage: bash deploy/bench-security.sh [RUNS] [SECONDS]   (default 3 30; after deploy/build.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
runs="${1:-3}" seconds="${2:-30}"
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "bench-security: RUNS must be a positive integer" >&2; exit 2; }
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -ge 5 ]] || { echo "bench-security: SECONDS must be >= 5" >&2; exit 2; }
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
out=$(mktemp -d /tmp/stewart-bench-security.XXXXXX)
launch="$build/services/stewart-launch/stewart-launch"
config="$root/deploy/config/paper-lockstep.toml"
json() { python3 -c "import json,sys; d=json.load(open('$1')); print($2)"; }
for p in sign encrypt; do
  bash "$root/deploy/security/make-pki.sh" "$out/pki-$p" --protection "$p" > "$out/pki-$p.txt"
done
secure_args() { [ "$1" = plain ] || echo "--secure $out/pki-$1"; }
echo "bench-security: $runs lockstep runs and one ${seconds}-s real-time run per mode, outputs in $out"
declare -A sps
for i in $(seq "$runs"); do
  for mode in plain sign encrypt; do
    # shellcheck disable=SC2046
    "$launch" --config "$config" --domain 157 --out "$out/lockstep-$mode-$i" --log-level warn \
      $(secure_args "$mode") > "$out/lockstep-$mode-$i.txt"
    s=$(json "$out/lockstep-$mode-$i/plant.json" "round(d['steps_per_second'])")
    sps[$mode]="${sps[$mode]:-} $s"
  done
done
median() { tr ' ' '\n' | grep . | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
printf '%-8s %-28s %10s | %-34s %6s %6s\n' mode "lockstep steps/s (runs)" median \
  "real time state->command p50/p99/max" ride faults
for mode in plain sign encrypt; do
  # shellcheck disable=SC2046
  "$launch" --config "$config" --loop realtime --standby-controllers 1 --domain 158 \
    --duration "$seconds" --out "$out/rt-$mode" --log-level warn $(secure_args "$mode") \
    > "$out/rt-$mode.txt" 2>&1 || true
  "$build/tests/bench/loop_report" "$out/rt-$mode/run.mcap" > "$out/rt-$mode/loop.json"
  s2c=$(json "$out/rt-$mode/loop.json" "'%.0f / %.0f / %.0f us' % (d['state_to_command_us']['p50'], d['state_to_command_us']['p99'], d['state_to_command_us']['max'])")
  ride=$(json "$out/rt-$mode/plant.json" "d['ride_through_ticks']")
  faults=$(json "$out/rt-$mode/plant.json" "hex(d['fault_bits'])")
  printf '%-8s %-28s %10s | %-34s %6s %6s\n' "$mode" "${sps[$mode]# }" \
    "$(echo "${sps[$mode]}" | median)" "$s2c" "$ride" "$faults"
done
