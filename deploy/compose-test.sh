#!/usr/bin/env bash
# The compose deployment (deploy/compose/compose.yaml), tested for real with podman and
# podman-compose from Debian, then with docker-compose 1.29 against podman's Docker API.
# Run as root on a Debian 12 machine; installs what is missing. docs/deploy.md.
#
#   bash deploy/compose-test.sh [--keep]     (--keep: leave the deployment's volumes)
#
# On this machine kind podman needs three adjustments, passed through a containers.conf of
# this script's own (CONTAINERS_CONF; nothing in /etc changes): runc instead of crun (crun:
# "cgroups in hybrid mode not supported"), ulimits capped to what the machine allows (podman's
# default 1048576 cannot be set), and netavark (name resolution on the compose network). No
# registry is reachable: the debian:12 base is made with debootstrap from the machine's own
# apt source and imported as localhost/debian:12 (cached), and the image's build stage reaches
# the apt mirror on the machine's network (--network host). Podman 4.3 runs health checks from
# systemd timers; without systemd this script runs them itself (`podman healthcheck run`).
#
# Checks: the paper scenario lockstep across containers equals stewart-sim to 1e-9; a
# real-time run records with 0 loss and is read by the host's stewart-telemetry; a crashed
# controller container (SIGKILL of its process) latches the fault and parks the platform, the
# restart policy brings it back idle, and an operator's RESET + ENGAGE (from a container)
# resumes; docker-compose 1.29 runs the lockstep paper scenario the same (with the unicast-peers
# Cyclone XML). Each service's PKI volume holds its own identity only.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
keep=0
for a in "$@"; do
  case "$a" in
    --keep) keep=1 ;;
    -h|--help) sed -n 2,20p "$0"; exit 0 ;;
    *) echo "compose-test: unknown argument $a" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" = 0 ] || { echo "compose-test: run as root (podman, debootstrap)" >&2; exit 2; }
t_start=$(date +%s)
log() { echo "compose-test [$(($(date +%s) - t_start)) s]: $*"; }
fails=0
check() {
  local name="$1"; shift
  if "$@"; then log "ok   $name"; else log "FAIL $name"; fails=$((fails + 1)); fi
}

# --- what is missing: the host's build (stewart-sim, stewart-telemetry for the checks) and
# the container tools.
bash "$root/deploy/install-deps.sh"
missing=()
for p in podman podman-compose runc catatonit netavark aardvark-dns iptables debootstrap docker-compose; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    > /dev/null
fi
build="${STEWART_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh" stewart-sim stewart-telemetry > /dev/null

# --- podman's settings, of this script's own.
state="${STEWART_CONTAINERS_STATE:-/var/tmp/stewart-containers}"
mkdir -p "$state"
nofile=$(ulimit -Hn)
[ "$nofile" = unlimited ] && nofile=1048576
nproc=$(ulimit -Hu)
{ [ "$nproc" = unlimited ] || [ "$nproc" -gt 32768 ]; } && nproc=32768
cat > "$state/containers.conf" << EOF
# deploy/compose-test.sh: podman on this machine kind (cgroup v1 with a hybrid cgroup2 mount)
[containers]
default_ulimits = ["nofile=$nofile:$nofile", "nproc=$nproc:$nproc"]
[engine]
runtime = "runc"
[network]
network_backend = "netavark"
EOF
export CONTAINERS_CONF="$state/containers.conf"

# --- the base: localhost/debian:12 from debootstrap and the machine's apt source.
base=localhost/debian:12
if ! podman image exists "$base"; then
  mirror=""
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -r "$f" ] || continue
    mirror=$(awk '/^URIs:/ { u = $2 } /^Suites:/ && / bookworm( |$)/ && u != "" { print u; exit }' "$f")
    [ -n "$mirror" ] && break
  done
  if [ -z "$mirror" ] && [ -r /etc/apt/sources.list ]; then
    mirror=$(awk '$1 == "deb" && $3 == "bookworm" { print $2; exit }' /etc/apt/sources.list)
  fi
  [ -n "$mirror" ] || { echo "compose-test: no bookworm apt source on this machine" >&2; exit 2; }
  log "making $base with debootstrap from the machine's apt source"
  t0=$(date +%s)
  rootfs="$state/rootfs.$$"
  rm -rf "$rootfs"
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" > "$state/debootstrap.log" 2>&1 ||
    { tail -20 "$state/debootstrap.log" >&2; exit 1; }
  # The machine's apt sources (with its updates and security suites), as an official image has.
  if compgen -G "/etc/apt/sources.list.d/*.sources" > /dev/null; then
    cp /etc/apt/sources.list.d/*.sources "$rootfs/etc/apt/sources.list.d/"
    rm -f "$rootfs/etc/apt/sources.list"
  fi
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
  tar -C "$rootfs" -c . | podman import --change 'CMD ["bash"]' - "$base" > /dev/null
  rm -rf "$rootfs"
  log "base made in $(($(date +%s) - t0)) s"
fi

# --- the image.
image=localhost/stewart:compose-test
t0=$(date +%s)
# The build stage's apt traffic on the machine's own network: this machine kind does not route
# a container's bridge network out (its resolver is unreachable from there).
podman build --network host --pull=never --build-arg BASE="$base" -t "$image" \
  -f "$root/deploy/compose/Containerfile" "$root" > "$state/build.log" 2>&1 ||
  { tail -30 "$state/build.log" >&2; exit 1; }
log "image $image built in $(($(date +%s) - t0)) s ($(podman image inspect -f '{{.Size}}' "$image") bytes)"

# --- the deployment.
compose_dir="$root/deploy/compose"
project=stewartct
out="$state/out"
rm -rf "$out" && mkdir -p "$out"
export STEWART_IMAGE="$image" STEWART_DOMAIN=7
run_id=$(date +%s)  # the runs' file names on the recordings volume: this run's only
pc() { (cd "$compose_dir" && podman-compose -p "$project" -f compose.yaml "$@"); }
health_pid=""
stop_health() { [ -n "$health_pid" ] && kill "$health_pid" 2> /dev/null; health_pid=""; }
cleanup() {
  stop_health
  [ -n "${service_pid:-}" ] && kill "$service_pid" 2> /dev/null
  (cd "$compose_dir" && podman-compose -p "$project" -f compose.yaml down > /dev/null 2>&1) || true
  podman ps -a --filter "label=io.podman.compose.project=$project" -q | xargs -r podman rm -f > /dev/null 2>&1 || true
  podman ps -a --filter "label=com.docker.compose.project=$project" -q | xargs -r podman rm -f > /dev/null 2>&1 || true
  podman network rm -f "${project}_dds" > /dev/null 2>&1 || true
  [ $keep = 1 ] || podman volume ls -q | grep "^${project}_" | xargs -r podman volume rm -f > /dev/null 2>&1 || true
}
trap cleanup EXIT
cleanup
# Health checks without systemd's timers: every container of the project, once a second.
run_health() {
  while true; do
    for c in $(podman ps --filter "label=io.podman.compose.project=$project" --format '{{.Names}}'
               podman ps --filter "label=com.docker.compose.project=$project" --format '{{.Names}}'); do
      podman healthcheck run "$c" > /dev/null 2>&1 || true
    done
    sleep 1
  done
}
container() { podman ps -a --filter "label=io.podman.compose.project=$project" --format '{{.Names}}' | grep "_$1_" | head -1; }
wait_healthy() {  # SERVICE SECONDS
  local c
  for ((i = 0; i < $2 * 2; i++)); do
    c=$(container "$1")
    [ -n "$c" ] && podman exec "$c" test -f /tmp/stewart.healthy 2> /dev/null && return 0
    sleep 0.5
  done
  return 1
}
volume_dir() { podman volume inspect -f '{{.Mountpoint}}' "${project}_recordings"; }
checks() { python3 "$root/deploy/run_checks.py" "$@"; }
export_topic() {  # MCAP TOPIC DIR: the topic's CSV (its path printed)
  checks export "$build/services/stewart-telemetry/stewart-telemetry" "$@"
}
operator() {  # REQUEST: one ModeRequest as identity operator-0, from a one-off container
  pc run --rm --no-deps operator --request "$1" > "$out/operator-$1.log" 2>&1
}

"$build/services/stewart-sim/stewart-sim" --quiet --config "$root/deploy/config/paper.toml" \
  --json "$out/sim.json" > /dev/null

# 1. The PKI (once, on its volume), then the paper scenario lockstep across containers.
run_health & health_pid=$!
log "podman-compose: the site PKI"
pc up -d pki > "$out/up-pki.log" 2>&1
timeout 120 podman wait "$(container pki)" > "$out/pki.rc" || true
check "the pki service made the site PKI" test "$(cat "$out/pki.rc")" = 0
# Each service's volume holds its own identity and no CA key; only pki-ca holds those.
key_isolation() {
  local v d ids
  for v in plant controller cueing recorder host operator; do
    d=$(podman volume inspect -f '{{.Mountpoint}}' "${project}_pki-$v") || return 1
    ids=$(ls "$d/site/identities")
    [ "$(echo "$ids" | wc -l)" = 1 ] && [ ! -e "$d/site/private" ] || { echo "pki-$v: $ids"; return 1; }
    find "$d" -name 'key.pem' | grep -q . || return 1
  done
  d=$(podman volume inspect -f '{{.Mountpoint}}' "${project}_pki-ca")
  ls "$d/site/private" | grep -q key  # the CA keys: here only
}
check "each service's PKI volume holds one identity and no CA key" key_isolation
t0=$(date +%s)
log "podman-compose: lockstep paper run"
STEWART_CONFIG=./config/lockstep.toml STEWART_RUN=lockstep-$run_id pc up -d plant > "$out/up-lockstep.log" 2>&1
plant_rc=$(timeout 300 podman wait "$(container plant)" || echo timeout)
check "lockstep: the plant ran the scenario to its end (exit $plant_rc)" test "$plant_rc" = 0
STEWART_CONFIG=./config/lockstep.toml STEWART_RUN=lockstep-$run_id pc stop > /dev/null 2>&1
log "lockstep run and stop took $(($(date +%s) - t0)) s"
for s in plant controller cueing recorder; do podman logs "$(container $s)" > "$out/lockstep-$s.log" 2>&1 || true; done
vol=$(volume_dir)
check "lockstep across containers == stewart-sim to 1e-9" checks near "$out/sim.json" "$vol/lockstep-$run_id.controller.json"
check "lockstep: 20000 steps" checks steps "$vol/lockstep-$run_id.controller.json" 20000
"$build/services/stewart-telemetry/stewart-telemetry" summary --json "$vol/lockstep-$run_id.mcap" > "$out/lockstep-summary.json"
check "lockstep: the host reads the recording, 20000 states, none without a command" python3 -c "
import json, sys
p = json.load(open('$out/lockstep-summary.json'))['platforms'][0]
sys.exit(not (p['states'] == 20000 and p['commands'] == 20000 and p['states_without_command'] == 0))"
check "lockstep: the recording names the writers' identities (secured)" \
  grep -q "CN=plant-0" "$out/lockstep-summary.json"
pc down > /dev/null 2>&1

# 2. Real time: engage, crash the controller, the fault parks, restart, RESET + ENGAGE resumes.
log "podman-compose: real-time run"
STEWART_RUN=realtime-$run_id pc up -d plant > "$out/up-realtime.log" 2>&1
check "real time: the plant is healthy (publishing states)" wait_healthy plant 60
check "real time: the operator's ENGAGE is sent" operator engage
sleep 8
controller=$(container controller)
pid=$(podman inspect -f '{{.State.Pid}}' "$controller")
log "SIGKILL of the controller container's process ($controller, pid $pid)"
kill -9 "$pid"
restarts=0
for _ in $(seq 60); do
  restarts=$(podman inspect -f '{{.RestartCount}}' "$controller")
  [ "$restarts" -ge 1 ] && break
  sleep 0.5
done
check "real time: the restart policy brought the controller back ($restarts restarts)" test "$restarts" -ge 1
check "real time: the controller is healthy again" wait_healthy controller 30
check "real time: the operator's RESET is sent" operator reset
sleep 1
check "real time: the operator's ENGAGE is sent again" operator engage
sleep 8
STEWART_RUN=realtime-$run_id pc stop > /dev/null 2>&1
for s in plant controller cueing recorder; do podman logs "$(container $s)" > "$out/realtime-$s.log" 2>&1 || true; done
stop_health
check "real time: the plant latched the command-timeout fault" grep -q "engaged -> fault (faults 0x1)" "$out/realtime-plant.log"
check "real time: resumed after RESET + ENGAGE" \
  bash -c "grep -A1000 'engaged -> fault' '$out/realtime-plant.log' | grep -q 'engaging -> engaged'"
states=$(export_topic "$vol/realtime-$run_id.mcap" stewart_platform_state "$out/export-$run_id")
check "real time: the recording shows engaged, fault, and engaged again" \
  checks modes "$states" "ENGAGED.*FAULT.*ENGAGED"
check "real time: parked (the park pose, at rest) before the RESET" \
  checks parked "$states"
check "real time: recorded with 0 loss" checks no-loss "$vol/realtime-$run_id.recorder.json"
summary_reads() { "$build/services/stewart-telemetry/stewart-telemetry" summary "$1" > "$2"; }
check "real time: the host's stewart-telemetry summary reads it" \
  summary_reads "$vol/realtime-$run_id.mcap" "$out/realtime-summary.txt"
pc down > /dev/null 2>&1

# 3. docker-compose 1.29 (the Docker API) against podman system service.
log "docker-compose $(docker-compose version --short 2> /dev/null) against podman system service"
sock="$state/podman.sock"
rm -f "$sock"
podman system service --time=0 "unix://$sock" > "$out/podman-service.log" 2>&1 & service_pid=$!
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.2; done
dc() { (cd "$compose_dir" && DOCKER_HOST="unix://$sock" docker-compose -p "$project" -f compose.yaml "$@"); }
run_health & health_pid=$!
t0=$(date +%s)
# This phase's DDS: unicast discovery to the services by name (cyclonedds-compose-peers.xml).
STEWART_DDS_XML=cyclonedds-compose-peers.xml STEWART_CONFIG=./config/lockstep.toml \
  STEWART_RUN=dc-lockstep-$run_id dc up -d plant > "$out/dc-up.log" 2>&1 ||
  { log "docker-compose up failed"; tail -20 "$out/dc-up.log"; }
dcplant=$(podman ps -a --filter "label=com.docker.compose.project=$project" \
            --filter "label=com.docker.compose.service=plant" --format '{{.Names}}' | head -1)
dc_rc=$( [ -n "$dcplant" ] && timeout 300 podman wait "$dcplant" || echo none)
check "docker-compose: the plant ran the scenario to its end (exit $dc_rc)" test "$dc_rc" = 0
STEWART_CONFIG=./config/lockstep.toml STEWART_RUN=dc-lockstep-$run_id dc stop > /dev/null 2>&1 || true
log "docker-compose lockstep run took $(($(date +%s) - t0)) s"
check "docker-compose (unicast peers): lockstep == stewart-sim to 1e-9" checks near "$out/sim.json" "$vol/dc-lockstep-$run_id.controller.json"
dc down > /dev/null 2>&1 || true
stop_health

log "$fails failed; outputs in $out; total $(($(date +%s) - t_start)) s"
[ $fails -eq 0 ]
