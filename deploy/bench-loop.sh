#!/usr/bin/env bash
# Benchmark of the distributed loop on the loopback deployment (documented in
# docs/service.md; not a test). Prints, from one run of this script:
#   1. ddsperf ping-pong round trips per second (reliable, loopback, same config);
#   2. lockstep closed-loop steps per second of the four processes with the recorder (paper
#      scenario, 20 000 steps) and the ratio to (1); (1) and (2) PAIRS times (default 3),
#      and the median ratio;
#   3. (after the machine's own jitter floor, tick_floor) real time at 1 kHz for DURATION s
#      (SCHED_FIFO 80, the last 300 us of each period polled: spin_margin): tick jitter
#      p50/p99/max, overruns, state -> command latency p50/p99, commands lost;
#   4. the same with a 1 kHz PoseDemand host publishing meanwhile, so that the recorder takes
#      every active topic at 1 kHz: samples and losses per topic;
#   5. host PoseDemand step -> first ActuatorCommand acting on it (50 Hz steps profile).
# Usage: [PAIRS=N] bash deploy/bench-loop.sh [DURATION_S]   (default 60)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
duration="${1:-60}"
out=$(mktemp -d /tmp/stewart-bench.XXXXXX)
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-loopback.xml"
svc="$build/services"
json() { python3 -c "import json,sys; d=json.load(open('$1')); print($2)"; }

# This 2-core VM's loopback speed drifts by +-20 % within minutes: each lockstep run is
# measured right after its own ddsperf run, PAIRS times, and the median ratio reported.
pairs="${PAIRS:-3}"
ratios=()
for i in $(seq "$pairs"); do
  echo "== 1/2. pair $i of $pairs: ddsperf ping-pong (domain 150, 8 s), then lockstep (domain 151)"
  ddsperf -i 150 -D 10 pong > "$out/pong$i.txt" 2>&1 &
  pong=$!
  sleep 1
  ddsperf -i 150 -D 8 ping > "$out/ping$i.txt" 2>&1 || true
  wait $pong || true
  # ddsperf prints one line per second with "cnt N" round trips in that second.
  rt=$(grep -o 'cnt [0-9]*' "$out/ping$i.txt" | awk '{s+=$2; n++} END {if (n>2) print int(s/n); else print 0}')
  "$svc/stewart-launch/stewart-launch" --config "$root/deploy/config/paper-lockstep.toml" \
    --domain 151 --out "$out/lockstep$i" --log-level warn > "$out/lockstep$i.txt"
  sps=$(json "$out/lockstep$i/plant.json" "round(d['steps_per_second'])")
  lost=$(json "$out/lockstep$i/recorder.json" "sum(t['lost'] for t in d['topics'].values())")
  ratio=$(python3 -c "print(round($sps/max($rt,1),3))")
  ratios+=("$ratio")
  echo "   ping-pong round trips/s: $rt   lockstep steps/s: $sps   ratio: $ratio   recorder lost: $lost"
done
echo "   median ratio of $pairs pairs: $(printf '%s\n' "${ratios[@]}" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')"

echo "== 3a. this machine's 1 kHz wake-up jitter floor: an empty loop, 10 s each"
echo "   sleeping to the deadline:          $("$build/tests/bench/tick_floor" 10000)"
echo "   sleeping to 300 us before, polling: $("$build/tests/bench/tick_floor" 10000 300)"

echo "== 3. real time 1 kHz for $duration s (domain 152)"
cat > "$out/rt.toml" <<TOML
[service]
loop = "realtime"
realtime_priority = 80
spin_margin = 0.0003
[modes]
start_engaged = true
[scenario]
metrics_start = 5.0
TOML
"$svc/stewart-launch/stewart-launch" --config "$out/rt.toml" --domain 152 --out "$out/rt" \
  --duration "$duration" --log-level warn > "$out/rt.txt"
echo "   plant: $(json "$out/rt/plant.json" "'jitter_us', d['jitter_us'], 'overruns', d['overruns'], 'missed DDS deadlines', d['dds_missed_deadlines'], 'faults', d['fault_bits']")"
echo "   loop:  $("$build/tests/bench/loop_report" "$out/rt/run.mcap")"

echo "== 4. real time 1 kHz for $duration s with a 1 kHz PoseDemand host: the recorder (domain 154)"
"$svc/stewart-launch/stewart-launch" --config "$out/rt.toml" --domain 154 --out "$out/rec" \
  --duration "$duration" --log-level warn > "$out/rec.txt" &
launch=$!
"$svc/stewart-host-demo/stewart-host-demo" --config "$out/rt.toml" --domain 154 --profile sine \
  --rate 1000 --jitter 0 --duration "$duration" --log-level warn > "$out/host1k.txt" 2>&1 &
wait $launch
echo "   plant: $(json "$out/rec/plant.json" "'jitter_us', d['jitter_us'], 'overruns', d['overruns']")"
echo "   recorder samples (lost) per topic:"
json "$out/rec/recorder.json" "'\n'.join('     %-28s %8d (%d)' % (k, v['samples'], v['lost']) for k, v in d['topics'].items())"

echo "== 5. host PoseDemand step -> first ActuatorCommand (domain 153)"
cat > "$out/host.toml" <<TOML
[service]
loop = "realtime"
realtime_priority = 80
spin_margin = 0.0003
[modes]
engage_duration = 0.5
[cueing]
source = "demand"
TOML
"$svc/stewart-launch/stewart-launch" --config "$out/host.toml" --domain 153 --out "$out/host" \
  --duration 14 --log-level warn > "$out/host.txt" &
launch=$!
"$svc/stewart-host-demo/stewart-host-demo" --config "$out/host.toml" --domain 153 --engage \
  --profile steps --rate 50 --jitter 0.005 --duration 11.5 --log-level warn > "$out/host50.txt" 2>&1
wait $launch
echo "   $("$build/tests/bench/loop_report" "$out/host/run.mcap")"
echo "outputs: $out"
