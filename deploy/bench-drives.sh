#!/usr/bin/env bash
# Benchmark of the actuator bridge over the UDP drive protocol against the in-process
# simulated platform (docs/drives.md; not a test). From one run of this script, side by side:
#   1. lockstep paper scenario (20 000 steps, four services, recorder): plant steps per second
#      with backend "sim" and "udp" (stewart-drive-sim), PAIRS times each, alternating, medians;
#      and whether the two recordings are identical (stewart-telemetry compare);
#   2. real time 1 kHz for DURATION s, started engaged (SCHED_FIFO 80, spin_margin 300 us, as
#      deploy/bench-loop.sh): wake-up jitter, overruns, state -> command handed to the
#      backend p50/p99, and for "udp" setpoint -> applied by the drives p50/p99 (the first
#      feedback that says the drives took it), drive STO trips;
#   3. SIGKILL of the plant during motion (udp, real time, the default 5 ms watchdog): the
#      drive simulator's STO delay after the last setpoint and the braked stop.
# Usage: [PAIRS=N] bash deploy/bench-drives.sh [DURATION_S]   (default 30)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
duration="${1:-30}"
pairs="${PAIRS:-3}"
out=$(mktemp -d /tmp/stewart-bench-drives.XXXXXX)
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
svc="$build/services"
launch="$svc/stewart-launch/stewart-launch"
json() { python3 -c "import json,sys; d=json.load(open('$1')); print($2)"; }
median() { printf '%s\n' "$@" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

echo "== 1. lockstep paper scenario, $pairs runs per backend (domain 156, udp 127.0.0.1:47156)"
sim_sps=() udp_sps=()
for i in $(seq "$pairs"); do
  for backend in sim udp; do
    "$launch" --config "$root/deploy/config/paper-lockstep.toml" --domain 156 \
      --backend "$backend" --drives-address 127.0.0.1:47156 --out "$out/lock-$backend$i" \
      --log-level warn > "$out/lock-$backend$i.txt"
    sps=$(json "$out/lock-$backend$i/plant.json" "round(d['steps_per_second'])")
    if [ "$backend" = sim ]; then sim_sps+=("$sps"); else udp_sps+=("$sps"); fi
  done
  echo "   run $i: sim ${sim_sps[-1]} steps/s, udp ${udp_sps[-1]} steps/s"
done
echo "   median: sim $(median "${sim_sps[@]}") steps/s, udp $(median "${udp_sps[@]}") steps/s"
"$svc/stewart-telemetry/stewart-telemetry" compare "$out/lock-sim1/run.mcap" \
  "$out/lock-udp1/run.mcap" --expect-identical | tail -1

echo "== 2. real time 1 kHz for $duration s, started engaged (domain 157)"
cat > "$out/rt.toml" <<TOML
[service]
loop = "realtime"
realtime_priority = 80
spin_margin = 0.0003
[modes]
start_engaged = true
[scenario]
metrics_start = 5.0
[drives]
address = "127.0.0.1:47157"
TOML
printf '   %-8s %-26s %-9s %-24s %-24s %s\n' backend "jitter p50/p99/max (us)" overruns \
  "state->apply p50/p99" "setpoint->applied p50/p99" "STO trips"
for backend in sim udp; do
  "$launch" --config "$out/rt.toml" --domain 157 --backend "$backend" --out "$out/rt-$backend" \
    --duration "$duration" --log-level warn > "$out/rt-$backend.txt" || true
  p="$out/rt-$backend/plant.json"
  jit=$(json "$p" "'%g/%g/%.0f' % (d['jitter_us']['p50'], d['jitter_us']['p99'], d['jitter_us']['max'])")
  ovr=$(json "$p" "d['overruns']")
  s2a=$(json "$p" "'%g/%g us' % (d['state_to_apply_us']['p50'], d['state_to_apply_us']['p99'])")
  if [ "$backend" = udp ]; then
    s2d=$(json "$p" "'%g/%g us' % (d['actuators']['drives']['setpoint_to_applied_us']['p50'], d['actuators']['drives']['setpoint_to_applied_us']['p99'])")
    trips=$(json "$out/rt-udp/drive-sim.json" "d['watchdog_trips']")
  else
    s2d="(in-process: at once)" trips="-"
  fi
  printf '   %-8s %-26s %-9s %-24s %-24s %s\n' "$backend" "$jit" "$ovr" "$s2a" "$s2d" "$trips"
done

echo "== 3. SIGKILL of the plant during motion (udp, real time, watchdog 5 ms; domain 158)"
sed -e 's/47157/47158/' "$out/rt.toml" > "$out/kill.toml"
"$launch" --config "$out/kill.toml" --domain 158 --backend udp --out "$out/kill" \
  --duration 20 --keep-going --log-level warn > "$out/kill.txt" 2>&1 &
lpid=$!
for _ in $(seq 100); do grep -q running "$out/kill/plant.log" 2> /dev/null && break; sleep 0.1; done
sleep 4
kill -9 "$(awk '$1 == "stewart-plant" {print $2}' "$out/kill/pids.txt")"
wait "$lpid" || true
json "$out/kill/drive-sim.json" "'\n'.join('   STO %.3f ms after the last setpoint (previous period %.3f ms), legs at %.3f m/s braked to rest in %.1f ms over %.2f mm, peak deceleration %.2f m/s^2' % (e['since_last_setpoint']*1e3, e['previous_step_since']*1e3, e['leg_speed'], e['stop_time']*1e3, e['travel']*1e3, e['peak_deceleration']) for e in d['brake_events'])"
echo "   outputs: $out"
