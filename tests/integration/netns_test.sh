#!/usr/bin/env bash
# Several hosts on a real network, on one machine: network namespaces made here, one per host
# role (plant, controller, cueing + recorder, flight-sim host), each with a veth link to a
# bridge in a "switch" namespace; addresses (10.77.0.0/24) exist only inside them. Cyclone with
# deploy/cyclonedds-lan.xml (multicast discovery) and cyclonedds-lan-peers.xml (unicast).
#   1. the lockstep paper run across the namespaces equals stewart-sim (1e-9, every state);
#   2. the controller's link taken down: the plant faults within command_deadline (+1 period)
#      and parks; link up + RESET + ENGAGE from the host namespace: it resumes;
#   3. the host's link taken down (unicast peers): the cueing fades to neutral, no fault.
# Needs root (ip netns); skipped (exit 77) otherwise. Everything it made is removed at exit.
# Usage: netns_test.sh BUILD_DIR SOURCE_DIR DOMAIN   (uses DOMAIN, DOMAIN+1, DOMAIN+2)
set -u
build="$1" root="$2" domain="$3"
svc="$build/services"
if [ "$(id -u)" != 0 ] || ! ip netns list > /dev/null 2>&1; then
  echo "SKIP: network namespaces need root and iproute2"; exit 77
fi
tag="s$$"  # namespace and interface names of this run
work=$(mktemp -d /tmp/stewart-netns.XXXXXX)
roles=(plant ctrl cue host)
pids=()
# shellcheck source=../../deploy/netns-lib.sh
. "$root/deploy/netns-lib.sh"
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2> /dev/null; done
  netns_remove "$tag" "${roles[@]}"
  if [ "${STEWART_KEEP_OUTPUT:-0}" = 1 ]; then echo "outputs kept in $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT
fails=0
check() {
  local name="$1"; shift
  if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
checks() { python3 "$root/deploy/run_checks.py" "$@"; }

# The network: a bridge in $tag-sw, a veth "lan0" in each role's namespace (10.77.0.2-5).
netns_make "$tag" "${roles[@]}" || { echo "cannot build the namespace network"; exit 1; }
export STEWART_DDS_INTERFACE=lan0
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-lan.xml"
netns=(--netns "plant=$tag-plant" --netns "controller=$tag-ctrl" --netns "cueing=$tag-cue"
       --netns "recorder=$tag-cue")
export_topic() { checks export "$svc/stewart-telemetry/stewart-telemetry" "$@"; }  # MCAP TOPIC DIR
wait_running() {  # PLANT_LOG: the loop has started
  for ((j = 0; j < 600; j++)); do
    grep -q "running" "$1" 2> /dev/null && return 0
    sleep 0.05
  done
  return 1
}
operator() {  # REQUEST DOMAIN CONFIG: a mode request from the host namespace
  ip netns exec "$tag-host" "$svc/stewart-host-demo/stewart-host-demo" --config "$3" \
    --domain "$2" --request "$1" > "$work/operator-$1.log" 2>&1
}

# 1. Lockstep across namespaces.
"$svc/stewart-sim/stewart-sim" --quiet --config "$root/deploy/config/paper.toml" --json "$work/sim.json"
timeout -k 5 120 "$svc/stewart-launch/stewart-launch" --config "$root/deploy/config/paper-lockstep.toml" \
  --domain "$domain" --out "$work/lockstep" "${netns[@]}" > "$work/lockstep.log" 2>&1
check "lockstep across namespaces: the launch exits 0" test $? -eq 0
check "lockstep across namespaces == stewart-sim (1e-9)" \
  checks near "$work/sim.json" "$work/lockstep/controller.json"
check "lockstep across namespaces: 20000 states" checks steps "$work/lockstep/controller.json" 20000
check "lockstep across namespaces: nothing lost" checks no-loss "$work/lockstep/recorder.json"

# 2. The controller's link down, then up; RESET + ENGAGE resumes.
# Real time engaged at SCHED_FIFO 60, as shipped (root): the loop is not the test's variable.
realtime_config() {  # FILE EXTRA_TOML (more [modes] keys, then other sections)
  printf '[service]\nloop = "realtime"\nrealtime_priority = 60\n[modes]\nstart_engaged = true\n%s\n' \
    "$2" > "$1"
}
cfg="$work/link.toml"
realtime_config "$cfg" $'fallback_duration = 2.0\n[scenario]\nmetrics_start = 1.0'
timeout -k 5 90 "$svc/stewart-launch/stewart-launch" --config "$cfg" --domain $((domain + 1)) \
  --out "$work/link" --duration 24 --keep-going "${netns[@]}" > "$work/link.log" 2>&1 &
launch=$!
pids+=("$launch")
check "link: the loop runs" wait_running "$work/link/plant.log"
sleep 4
ip -n "$tag-sw" link set p-ctrl down
echo "controller link down"
sleep 4
ip -n "$tag-sw" link set p-ctrl up
echo "controller link up"
sleep 3  # the link back: the peers heard again (within their 5 s lease)
check "link: RESET sent" operator reset $((domain + 1)) "$cfg"
sleep 0.5
check "link: ENGAGE sent" operator engage $((domain + 1)) "$cfg"
wait "$launch"
rc=$?
pids=()
check "link: the launch exits 0" test $rc -eq 0
pj="$work/link/plant.json"
check "link: the command-timeout fault was latched (cleared by the RESET after)" \
  grep -q "engaged -> fault (faults 0x1)" "$work/link/plant.log"
# Detected at the first tick past the deadline (0.1 s): the tick before, the newest command
# was within it; ticks are a period apart.
check "link: detected within command_deadline + 1 period" python3 -c "
import json, sys
p = json.load(open('$pj'))
print('fault_detect_latency', p['fault_detect_latency'], 'previous tick age', p['fault_previous_tick_age'])
sys.exit(not (p['fault_detect_latency'] > 0.1 and 0 <= p['fault_previous_tick_age'] <= 0.1))"
check "link: no NaN force, none over the limit" python3 -c "
import json, sys
p = json.load(open('$pj'))
sys.exit(not (p['nonfinite_forces'] == 0 and p['peak_applied_force'] <= 5000.0))"
states=$(export_topic "$work/link/run.mcap" stewart_platform_state "$work/link/csv")
check "link: engaged, fault, engaged again" checks modes "$states" "ENGAGED.*FAULT.*ENGAGED"
check "link: parked before the RESET" checks parked "$states"

# 3. The host's link down (unicast peers): the cueing fades to neutral, no fault.
cfg="$work/host.toml"
realtime_config "$cfg" $'[cueing]\nsource = "host"'
export CYCLONEDDS_URI="file://$root/deploy/cyclonedds-lan-peers.xml"
export STEWART_DDS_PEERS="10.77.0.2,10.77.0.3,10.77.0.4,10.77.0.5"
timeout -k 5 90 "$svc/stewart-launch/stewart-launch" --config "$cfg" --domain $((domain + 2)) \
  --out "$work/host" --duration 16 --keep-going "${netns[@]}" > "$work/host.log" 2>&1 &
launch=$!
pids+=("$launch")
check "host: the loop runs" wait_running "$work/host/plant.log"
ip netns exec "$tag-host" "$svc/stewart-host-demo/stewart-host-demo" --config "$cfg" \
  --domain $((domain + 2)) --profile sine --rate 50 --duration 30 > "$work/host-demo.log" 2>&1 &
pids+=("$!")
sleep 6
ip -n "$tag-sw" link set p-host down
echo "host link down"
wait "$launch"
rc=$?
pids=("${pids[@]/$launch/}")
check "host: the launch exits 0" test $rc -eq 0
check "host: no fault" python3 -c "
import json, sys
p = json.load(open('$work/host/plant.json')); print('fault_bits', p['fault_bits'])
sys.exit(int(p['fault_bits']) != 0)"
check "host: the cueing saw the demands stop" grep -q "fading to neutral" "$work/host/cueing.log"
states=$(export_topic "$work/host/run.mcap" stewart_platform_state "$work/host/csv")
check "host: engaged throughout" checks modes "$states" "^ENGAGED( PARKING)?( IDLE)?$"
refs=$(export_topic "$work/host/run.mcap" stewart_reference "$work/host/csv")
check "host: the demands moved it; once they stopped, the reference went to neutral" \
  checks neutral "$refs" "$states"

if [ $fails -ne 0 ]; then
  for f in "$work"/*.log "$work"/*/plant.log "$work"/*/cueing.log; do echo "== $f"; tail -15 "$f"; done
fi
echo "$fails failed"
[ $fails -eq 0 ]
