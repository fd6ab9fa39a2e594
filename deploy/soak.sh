#!/usr/bin/env bash
# Soak of the real-time loop (docs/service.md, "Soak"; not a test): RUNS real-time runs of the
# default deployment (what `bash deploy/run-main.sh --loop realtime` runs: config/paper-lockstep.toml
# with --loop realtime and one hot-standby controller; --standby N for another number), SECONDS
# each, on the loopback. With --load, a busy loop of its own
# keeps one core loaded beside each run (bounded: it ends with the run). Prints per run and in
# total: faults, ride-through ticks, tick jitter p50/p99/max, state -> command latency
# p50/p99/max, commands lost, states left without a command, recorder samples lost.
# With --trace, tests/bench/thread_trace watches every run (a heartbeat per CPU, every
# stewart-* thread's scheduler accounting) and each run's silences over 20 ms (loop_report) are
# printed with what the CPUs and the silent process's threads did meanwhile (run*/stalls.txt).
# With --pin SPEC (e.g. plant=0,controller=1,controller-standby-1=0,cueing=1,recorder=0) each
# service is pinned, all its threads, to its CPU once the deployment is up (taskset).
# Usage: bash deploy/soak.sh [RUNS] [SECONDS] [--load] [--standby N] [--config FILE] [--trace]
#        [--pin SPEC]   (default 10 60, --standby 1)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
runs=10 seconds=60 load=0 standby=1 config="$root/deploy/config/paper-lockstep.toml" trace=0 pin=""
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    --load) load=1 ;;
    --trace) trace=1 ;;
    --config|--standby|--pin)
      [ $# -ge 2 ] || { echo "soak: $1 needs a value" >&2; exit 2; }
      case "$1" in --config) config="$2" ;; --standby) standby="$2" ;; *) pin="$2" ;; esac
      shift ;;
    -h|--help) sed -n 2,17p "$0"; exit 0 ;;
    -*) echo "soak: unknown option $1" >&2; exit 2 ;;
    *) positional+=("$1") ;;
  esac
  shift
done
[ ${#positional[@]} -ge 1 ] && runs="${positional[0]}"
[ ${#positional[@]} -ge 2 ] && seconds="${positional[1]}"
[[ "$runs" =~ ^[0-9]+$ && "$runs" -ge 1 ]] || { echo "soak: RUNS must be a positive integer, got '$runs'" >&2; exit 2; }
[[ "$seconds" =~ ^[0-9]+$ && "$seconds" -ge 5 ]] || { echo "soak: SECONDS must be an integer >= 5, got '$seconds'" >&2; exit 2; }
[[ "$standby" =~ ^[0-3]$ ]] || { echo "soak: --standby must be 0..3, got '$standby'" >&2; exit 2; }
[ -r "$config" ] || { echo "soak: cannot read config $config" >&2; exit 2; }
ncpu=$(nproc)
if [ -n "$pin" ]; then
  for kv in ${pin//,/ }; do
    [[ "$kv" =~ ^[a-z0-9-]+=[0-9]+$ && "${kv#*=}" -lt "$ncpu" ]] ||
      { echo "soak: --pin wants NAME=CPU,... with CPU < $ncpu, got '$kv'" >&2; exit 2; }
  done
  command -v taskset > /dev/null || { echo "soak: --pin needs taskset (util-linux)" >&2; exit 2; }
fi
needed="services/stewart-launch/stewart-launch tests/bench/loop_report"
[ "$trace" = 1 ] && needed="$needed tests/bench/thread_trace"
for exe in $needed; do
  [ -x "$build/$exe" ] || { echo "soak: $build/$exe missing: run bash deploy/build.sh first" >&2; exit 2; }
done
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$root/deploy/cyclonedds-loopback.xml}"
out=$(mktemp -d /tmp/stewart-soak.XXXXXX)
busy="" tracer="" launcher=""
cleanup() {
  [ -n "$busy" ] && kill "$busy" 2> /dev/null || true
  [ -n "$tracer" ] && kill "$tracer" 2> /dev/null || true
}
# On an interruption (or an error) the run's launcher goes too; it stops its services.
trap 'cleanup; [ -n "$launcher" ] && kill "$launcher" 2> /dev/null || true' EXIT
echo "soak: $runs runs of $seconds s, load $load, standby controllers $standby, trace $trace, pin '${pin:--}', config $config, outputs $out"
printf '%4s %6s %6s %8s %8s %9s %8s %8s %9s %6s %7s %6s\n' run faults ride jit_p50 jit_p99 jit_max \
  s2c_p50 s2c_p99 s2c_max lost no_cmd rec_lost
for i in $(seq "$runs"); do
  d="$out/run$i"
  if [ "$load" = 1 ]; then
    timeout $((seconds + 15)) sh -c 'while :; do :; done' &
    busy=$!
  fi
  mkdir -p "$d"
  if [ "$trace" = 1 ]; then
    "$build/tests/bench/thread_trace" $((seconds + 8)) > "$d/trace.json" 2> "$d/trace.err" &
    tracer=$!
  fi
  rc=0
  "$build/services/stewart-launch/stewart-launch" --config "$config" --loop realtime \
    --domain $((160 + i % 20)) --out "$d" --duration "$seconds" --standby-controllers "$standby" \
    --log-level warn > "$d.txt" 2>&1 &
  launcher=$!
  if [ -n "$pin" ]; then
    for _ in $(seq 100); do [ -s "$d/pids.txt" ] && break; sleep 0.1; done
    for kv in ${pin//,/ }; do
      p=$(awk -v n="stewart-${kv%%=*}" '$1 == n { print $2 }' "$d/pids.txt" 2> /dev/null || true)
      [ -n "$p" ] && taskset -a -p -c "${kv#*=}" "$p" > /dev/null 2>&1 || echo "soak: run $i: could not pin $kv" >&2
    done
  fi
  wait "$launcher" || rc=$?
  launcher=""
  if [ -n "$tracer" ]; then wait "$tracer" || true; fi
  tracer=""
  cleanup
  busy=""
  "$build/tests/bench/loop_report" "$d/run.mcap" > "$d/loop.json" 2> /dev/null || echo '{}' > "$d/loop.json"
  if [ "$trace" = 1 ]; then
    python3 "$root/deploy/stall_report.py" "$d/loop.json" "$d/trace.json" "$d/pids.txt" > "$d/stalls.txt" 2>&1 || true
  fi
  python3 - "$d" "$i" "$rc" <<'PY'
import json, sys
d, i, rc = sys.argv[1], sys.argv[2], int(sys.argv[3])
def load(n):
    try:
        return json.load(open(f"{d}/{n}.json"))
    except Exception:
        return {}
p, l, r = load("plant"), load("loop"), load("recorder")
j = p.get("jitter_us", {}); s = l.get("state_to_command_us", {})
rec_lost = sum(t.get("lost", 0) for t in r.get("topics", {}).values()) if r else -1
faults = 1 if p.get("fault_bits", 1) != 0 or rc != 0 else 0
row = dict(run=int(i), faults=faults, fault_bits=p.get("fault_bits", -1), rc=rc,
           ride=p.get("ride_through_ticks", -1), jit=[j.get("p50", 0), j.get("p99", 0), j.get("max", 0)],
           s2c=[s.get("p50", 0), s.get("p99", 0), s.get("max", 0)], lost=l.get("commands_lost", -1),
           no_cmd=l.get("states_without_command", -1), rec_lost=rec_lost)
json.dump(row, open(f"{d}/soak.json", "w"))
print("%4d %6d %6d %8.0f %8.0f %9.0f %8.0f %8.0f %9.0f %6d %7d %6d" % (
    row["run"], faults, row["ride"], *row["jit"], *row["s2c"], row["lost"], row["no_cmd"], rec_lost))
PY
  if [ "$trace" = 1 ]; then sed 's/^/       /' "$d/stalls.txt"; fi
done
python3 - "$out" "$runs" <<'PY'
import json, sys
out, runs = sys.argv[1], int(sys.argv[2])
rows = [json.load(open(f"{out}/run{i}/soak.json")) for i in range(1, runs + 1)]
mx = lambda k, n: max(r[k][n] for r in rows)
med = lambda k, n: sorted(r[k][n] for r in rows)[len(rows) // 2]
print("total: %d runs, %d with a fault (fault bits %s), ride-through ticks %d (max %d in a run), "
      "jitter p50 median %.0f us, p99 max %.0f us, max %.0f us; state->command p50 median %.0f us, "
      "p99 max %.0f us, max %.0f us; commands lost %d, states without a command %d, recorder lost %d"
      % (len(rows), sum(r["faults"] for r in rows),
         sorted({r["fault_bits"] for r in rows if r["faults"]}) or "-",
         sum(r["ride"] for r in rows), max(r["ride"] for r in rows),
         med("jit", 0), mx("jit", 1), mx("jit", 2), med("s2c", 0), mx("s2c", 1), mx("s2c", 2),
         sum(max(r["lost"], 0) for r in rows), sum(max(r["no_cmd"], 0) for r in rows),
         sum(max(r["rec_lost"], 0) for r in rows)))
PY
