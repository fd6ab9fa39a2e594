#!/usr/bin/env bash
# A flight-sim host of another DDS vendor drives the platform: rti_host.js (RTI Connext through
# npm's rticonnextdds-connector, types and QoS in rti_host.xml) against the four Cyclone DDS
# services of the real-time loopback deployment. The host waits for PlatformState, engages,
# demands a 1 Hz heave sine at 50 Hz for ~8 s, parks, and reports what it read; this script
# checks that and what the platform side saw (the recording's writers, the plant's faults, the
# cueing's demands).
#
# Usage: rti_host_test.sh BUILD_DIR SOURCE_DIR DOMAIN
# The npm package goes into ${STEWART_NPM_CACHE:-/var/tmp/stewart-npm}/rti (outside the source
# and build trees; installed once, reused). No node/npm, a failed install or a Connector whose
# native library does not load: "SKIP: <reason>", exit 77 (ctest SKIP_RETURN_CODE).
set -uo pipefail
if [ $# -ne 3 ]; then
  echo "usage: $0 BUILD_DIR SOURCE_DIR DOMAIN" >&2
  exit 2
fi
build=$1 src=$2 domain=$3
skip() {
  echo "SKIP: $*"
  exit 77
}
command -v node > /dev/null || skip "node is not installed"
command -v npm > /dev/null || skip "npm is not installed"

# --- the RTI Connector, once per machine -------------------------------------------------------
cache="${STEWART_NPM_CACHE:-/var/tmp/stewart-npm}/rti"
connector="$cache/node_modules/rticonnextdds-connector"
mkdir -p "$cache" || skip "cannot create $cache"
(
  # One installer at a time (parallel ctest runs, other checkouts sharing the cache).
  flock -w 200 9 || exit 1
  if ! grep -qs '"version": *"1.5.0"' "$connector/package.json"; then
    cd "$cache" && echo '{"private":true}' > package.json &&
      timeout 180 npm install --no-audit --no-fund --loglevel=error \
        rticonnextdds-connector@1.5.0 > npm-install.log 2>&1
  fi
) 9> "$cache/.lock" ||
  skip "npm install rticonnextdds-connector@1.5.0 failed (see $cache/npm-install.log)"
# Loading the module loads RTI's native libraries (through koffi): a platform without a build,
# or a missing system library, fails here.
if ! load_err=$(timeout 60 node -e \
  'const c = require(process.argv[1]); if (typeof c.Connector !== "function") throw new Error("no Connector")' \
  "$connector" 2>&1); then
  skip "rticonnextdds-connector does not load: $(printf '%s' "$load_err" | grep -m1 -E '^[A-Za-z]*Error' || echo "$load_err" | head -n1)"
fi

# --- the deployment ----------------------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/rti-host-test.XXXXXX")
out="$work/run"
launch_pid="" host_pid=""
cleanup() {
  trap - EXIT INT TERM
  if [ -n "$host_pid" ] && kill -0 "$host_pid" 2> /dev/null; then
    kill -TERM "$host_pid" 2> /dev/null
    sleep 1
    kill -KILL "$host_pid" 2> /dev/null
  fi
  if [ -n "$launch_pid" ] && kill -0 "$launch_pid" 2> /dev/null; then
    # The launcher stops its services cleanly on SIGTERM (the plant parks first).
    kill -TERM "$launch_pid" 2> /dev/null
    for _ in $(seq 1 200); do
      kill -0 "$launch_pid" 2> /dev/null || break
      sleep 0.1
    done
    kill -KILL "$launch_pid" 2> /dev/null
  fi
  # Services the launcher started and could not stop (it was killed): its pids.txt, each only
  # if it is still a stewart-* process of this run's domain.
  if [ -f "$out/pids.txt" ]; then
    while read -r name pid; do
      if [ -r "/proc/$pid/cmdline" ] &&
        tr '\0' ' ' < "/proc/$pid/cmdline" | grep -q -- "$name.*--domain $domain "; then
        kill -KILL "$pid" 2> /dev/null
      fi
    done < "$out/pids.txt"
  fi
  wait 2> /dev/null
  if [ "${failures:-1}" -eq 0 ] && [ -z "${STEWART_KEEP_TEST_DIR:-}" ]; then
    rm -rf "$work"
  else
    echo "outputs kept in $work"
  fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

export CYCLONEDDS_URI="file://$src/deploy/cyclonedds-loopback.xml"
cat > "$work/run.toml" << 'TOML'
# The real-time loopback deployment driven by a host's pose demands (deploy/config/paper.toml
# has every key). It starts braked in IDLE; the host's ENGAGE is taken once the controller and
# the cueing answer the plant's states (service.engage_answers).
[service]
loop = "realtime"
realtime_priority = 0   # below: SCHED_FIFO 60 as shipped when root, normal scheduling otherwise
[cueing]
source = "demand"
# The demand follower's natural frequency (default 6 rad/s, critically damped) passes a 1 Hz
# demand at 48 % amplitude with a 0.26 s lag; at 25 rad/s it passes 94 % with 0.08 s, so that
# the platform's heave shows the host's demand, not the follower's filtering.
bandwidth = 25.0
TOML
# As shipped (SCHED_FIFO 60) when this runs as root (CI): the loop is not this test's variable.
[ "$(id -u)" = 0 ] && sed -i 's/^realtime_priority = 0 .*/realtime_priority = 60/' "$work/run.toml"

failures=0
ok() { echo "ok   $*"; }
bad() {
  echo "FAIL $*"
  failures=$((failures + 1))
}

launcher="$build/services/stewart-launch/stewart-launch"
[ -x "$launcher" ] || { echo "FAIL no $launcher (build first)"; exit 1; }

# The host first: loading Connext and creating its participant is its costly part, done before
# the services' loops start (on two cores it delayed the controller's first answers). It then
# waits (bounded) for the plant's first state. Niced: the services' loops run under normal
# scheduling here (realtime_priority 0), and the host's 50 Hz is the one that can wait.
timeout -k 5 70 nice -n 5 node "$src/tests/interop/rti_host.js" --domain "$domain" --platform-id 0 \
  --xml "$src/tests/interop/rti_host.xml" --connector "$connector" --timeout 60 \
  > "$work/host.json" 2> "$work/host.err" &
host_pid=$!
for _ in $(seq 1 300); do
  grep -qs "participant up" "$work/host.err" || ! kill -0 "$host_pid" 2> /dev/null && break
  sleep 0.1
done
"$launcher" --config "$work/run.toml" --domain "$domain" --out "$out" --duration 25 \
  --log-level info > "$work/launch.txt" 2>&1 &
launch_pid=$!
wait "$host_pid"
host_rc=$?
host_pid=""
host_line=$(tail -n 1 "$work/host.json")
echo "host: $host_line"
if [ "$host_rc" -eq 0 ]; then
  ok "RTI host ran to the end (exit 0)"
else
  bad "RTI host exit $host_rc: $(tr '\n' ' ' < "$work/host.err" | cut -c1-600)"
fi

# The deployment runs its 25 s and stops by itself; bounded.
for _ in $(seq 1 600); do
  kill -0 "$launch_pid" 2> /dev/null || break
  sleep 0.1
done
if kill -0 "$launch_pid" 2> /dev/null; then
  bad "stewart-launch still running 60 s after the host ended"
  kill -TERM "$launch_pid"
fi
wait "$launch_pid"
launch_rc=$?
launch_pid=""
if [ "$launch_rc" -eq 0 ]; then
  ok "stewart-launch exit 0"
else
  bad "stewart-launch exit $launch_rc (see $work/launch.txt)"
  tail -n 20 "$work/launch.txt"
fi

# --- checks --------------------------------------------------------------------------------------
# check NAME JS-EXPRESSION: the expression over `h` (host JSON), `s` (telemetry summary),
# `p` (plant.json), `c` (cueing.json) must be true; JS prints what it compared.
tool="$build/services/stewart-telemetry/stewart-telemetry"
"$tool" summary --json "$out/run.mcap" > "$work/summary.json" 2> "$work/summary.err" ||
  bad "stewart-telemetry summary $out/run.mcap: $(head -c 300 "$work/summary.err")"
"$tool" summary "$out/run.mcap" > "$work/summary.txt" 2>&1
check() {
  local name=$1 expr=$2 res
  res=$(HOST="$work/host.json" SUMMARY="$work/summary.json" PLANT="$out/plant.json" \
    CUEING="$out/cueing.json" node -e '
const fs = require("fs")
const load = (f) => { try { const t = fs.readFileSync(f, "utf8").trim().split("\n").pop(); return JSON.parse(t) } catch (e) { return null } }
const h = load(process.env.HOST), s = load(process.env.SUMMARY)
const p = load(process.env.PLANT), c = load(process.env.CUEING)
// The writers of the RTI host: those whose participant USER_DATA (rti_host.xml) the recorder saw.
const rti = (topic) => ((s && s.writers) || []).filter((w) => w.topic === topic && /^rti-connext/.test(w.participant || ""))
let v
try { v = eval(process.argv[1]) } catch (e) { console.log("false " + e.message); process.exit(0) }
console.log((Array.isArray(v) ? v[0] : v) ? "true" : "false", Array.isArray(v) ? v.slice(1).join(" ") : "")
' "$expr" 2>&1)
  case "$res" in
    true*) ok "$name ${res#true }" ;;
    *) bad "$name ${res#false }" ;;
  esac
}

# What the host read.
check "host read >= 1000 PlatformStates" '[h.states >= 1000, "(" + h.states + ")"]'
check "host saw ENGAGED, then PARKING or IDLE" \
  '(() => { const m = h.modes, e = m.indexOf("ENGAGED"); return [e >= 0 && m.slice(e + 1).some((x) => x === "PARKING" || x === "IDLE"), "(" + m.join(" > ") + ")"] })()'
check "heave amplitude within 20 % of 0.05 m" \
  '[Math.abs(h.amplitude - 0.05) <= 0.01, "(" + h.amplitude + " m, fit over " + h.fit.window_s.join("..") + " s, " + h.fit.samples + " states)"]'
check "heave lag behind the demand < 0.3 s" '[h.lag_s >= 0 && h.lag_s < 0.3, "(" + h.lag_s + " s)"]'
check "heave range while engaged" \
  '[h.heave_min > 0.45 && h.heave_max < 0.65 && h.heave_max - h.heave_min > 0.08, "(" + h.heave_min + " .. " + h.heave_max + " m)"]'

# What the platform side saw.
check "recording: PoseDemand written by the RTI participant" \
  '(() => { const w = rti("stewart_pose_demand"); const n = w.reduce((a, x) => a + x.messages, 0); return [w.length === 1 && w[0].type_name === "stewart::msg::PoseDemand" && n >= 0.95 * h.demands_sent, "(" + n + " of " + h.demands_sent + " sent, writer " + (w[0] ? w[0].writer_guid + " of \"" + w[0].participant + "\"" : "none; writers: " + ((s && s.writers) || []).filter((x) => x.topic === "stewart_pose_demand").map((x) => x.writer_guid + " \"" + x.participant + "\"").join(", ")) + ")"] })()'
check "recording: ModeRequests written by the RTI participant" \
  '(() => { const w = rti("stewart_mode_request"); const n = w.reduce((a, x) => a + x.messages, 0); return [n >= 2, "(" + n + " of " + (h.requests_sent.engage + h.requests_sent.park) + " sent)"] })()'
check "cueing followed the RTI host's demands" \
  '[c.demands >= 0.9 * h.demands_sent && c.rejected_demands === 0, "(" + c.demands + " taken of " + h.demands_sent + " sent, " + c.rejected_demands + " rejected, " + c.demand_timeouts + " timeouts)"]'
check "plant: no fault" \
  '[p.fault_bits === 0 && p.fk_failures === 0, "(fault_bits " + p.fault_bits + ", final mode " + p.final_mode + ", engage refused " + p.engage_refused + ", ride-through ticks " + p.ride_through_ticks + ")"]'

if [ "$failures" -eq 0 ]; then
  echo "rti_host_test: all checks passed"
  exit 0
fi
echo "rti_host_test: $failures check(s) failed"
exit 1
