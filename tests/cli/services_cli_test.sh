#!/usr/bin/env bash
# Every service's command line: --help and --version work, wrong options and bad config exit
# non-zero with a message naming the problem (config: file:line). No DDS traffic is needed but
# for the health-file check, which is on loopback only (the inline Cyclone config below).
set -u
bin="$1"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
check() {
  local name="$1"; shift
  if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
printf '[service]\nloop = "fast"\n' > "$work/bad.toml"
printf '[controler]\nk = 1\n' > "$work/typo.toml"
for s in stewart-plant stewart-controller stewart-cueing stewart-recorder stewart-launch stewart-host-demo stewart-xplane-bridge; do
  exe="$bin/$s/$s"
  "$exe" --help > "$work/out" 2>&1; check "$s --help" test $? -eq 0
  check "$s --help names --config" grep -q -- "--config" "$work/out"
  "$exe" --version > "$work/out" 2>&1; check "$s --version" grep -q "$s 0\." "$work/out"
  "$exe" --bogus > "$work/out" 2>&1; check "$s --bogus exits 2" test $? -eq 2
  "$exe" --domain 999 > "$work/out" 2>&1; check "$s --domain 999 exits 2" test $? -eq 2
  "$exe" --platform-id 0.7 > "$work/out" 2>&1; check "$s --platform-id 0.7 exits 2" test $? -eq 2
  "$exe" --config "$work/bad.toml" > "$work/out" 2>&1; rc=$?
  check "$s bad config exits 2" test $rc -eq 2
  check "$s bad config names file:line" grep -q "bad.toml:2: service.loop" "$work/out"
  "$exe" --config "$work/typo.toml" > "$work/out" 2>&1
  check "$s unknown section names file:line" grep -q "typo.toml:1: controler: unknown section" "$work/out"
done
# Integer keys must be integers; the force limit is bounded by the actuators' rating; the command
# deadline by 0.1 s.
printf '[service]\nplatform_id = 0.7\n' > "$work/id.toml"
"$bin/stewart-plant/stewart-plant" --config "$work/id.toml" > "$work/out" 2>&1; rc=$?
check "platform_id = 0.7 exits 2" test $rc -eq 2
check "platform_id = 0.7 names file:line" grep -q "id.toml:2: service.platform_id: expected an integer" "$work/out"
printf '[limits]\nleg_force = 1e7\n' > "$work/force.toml"
"$bin/stewart-plant/stewart-plant" --config "$work/force.toml" > "$work/out" 2>&1; rc=$?
check "leg_force = 1e7 exits 2" test $rc -eq 2
check "leg_force = 1e7 names file:line and the rating" grep -q "force.toml:2: limits.leg_force: .*rated_force" "$work/out"
printf '[service]\ncommand_deadline = 10\n' > "$work/deadline.toml"
"$bin/stewart-plant/stewart-plant" --config "$work/deadline.toml" > "$work/out" 2>&1; rc=$?
check "command_deadline = 10 exits 2" test $rc -eq 2
check "command_deadline = 10 names file:line" grep -q "deadline.toml:2: service.command_deadline: value 10 is outside (0, 0.1\]" "$work/out"
# [washout] values are checked with file:line too.
printf '[washout]\nhp_break = [0.25, 0.0, 0.5]\n' > "$work/washout.toml"
"$bin/stewart-cueing/stewart-cueing" --config "$work/washout.toml" > "$work/out" 2>&1; rc=$?
check "washout bad break exits 2" test $rc -eq 2
check "washout bad break names file:line" grep -q "washout.toml:2: washout.hp_break" "$work/out"
# The X-Plane bridge refuses an address it cannot bind, with the reason.
"$bin/stewart-xplane-bridge/stewart-xplane-bridge" --address 300.1.1.1 > "$work/out" 2>&1; rc=$?
check "xplane bridge bad address fails" test $rc -ne 0
check "xplane bridge names the address" grep -q "300.1.1.1" "$work/out"
# stewart-telemetry: usage errors exit 2, a missing or non-MCAP file exits 1 with the reason.
tel="$bin/stewart-telemetry/stewart-telemetry"
"$tel" --version > "$work/out" 2>&1; check "telemetry --version" grep -q "stewart-telemetry 0\." "$work/out"
"$tel" > "$work/out" 2>&1; rc=$?; check "telemetry without a subcommand exits 2" test $rc -eq 2
"$tel" summary > "$work/out" 2>&1; rc=$?; check "telemetry summary without a file exits 2" test $rc -eq 2
"$tel" summary "$work/none.mcap" > "$work/out" 2>&1; rc=$?
check "telemetry missing file exits 1" test $rc -eq 1
check "telemetry missing file says so" grep -q "cannot open" "$work/out"
"$tel" plot "$work/bad.toml" --out "$work/p" > "$work/out" 2>&1; rc=$?
check "telemetry non-MCAP exits 1" test $rc -eq 1
check "telemetry non-MCAP says so" grep -q "not an MCAP file" "$work/out"
# A configured real-time priority the process may not have is an error, never silently dropped:
# as an unprivileged user (setpriv, when this runs as root) SCHED_FIFO is refused, exit 2.
printf '[service]\nloop = "realtime"\nrealtime_priority = 60\ndomain = 115\n' > "$work/rt.toml"
unpriv() { setpriv --reuid 65534 --regid 65534 --clear-groups --inh-caps=-all "$@"; }
chmod 755 "$work"; chmod 644 "$work/rt.toml"
if [ "$(id -u)" != 0 ] || ! command -v setpriv > /dev/null; then
  echo "skip refused SCHED_FIFO: needs root and setpriv to run a service unprivileged"
elif ! unpriv test -x "$bin/stewart-controller/stewart-controller" -a -r "$work/rt.toml"; then
  echo "skip refused SCHED_FIFO: the build tree is not readable by an unprivileged user"
else
  setpriv --reuid 65534 --regid 65534 --clear-groups --inh-caps=-all \
    "$bin/stewart-controller/stewart-controller" --config "$work/rt.toml" > "$work/out" 2>&1; rc=$?
  check "refused SCHED_FIFO exits 2" test $rc -eq 2
  check "refused SCHED_FIFO says what it takes" grep -q "SCHED_FIFO 60 refused.*realtime_priority = 0" "$work/out"
fi
# Container health files: a directory that cannot take the file is refused at start; a stale
# file (a restarted container's) is removed at start, and created again once the service is on
# the domain.
"$bin/stewart-controller/stewart-controller" --domain 115 --health-file /nonexistent/h > "$work/out" 2>&1; rc=$?
check "--health-file in a missing directory exits 2" test $rc -eq 2
check "--health-file in a missing directory names it" grep -q "health-file /nonexistent/h: directory /nonexistent" "$work/out"
echo stale > "$work/healthy"
CYCLONEDDS_URI='<General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General>' \
  "$bin/stewart-controller/stewart-controller" --domain 115 --health-file "$work/healthy" > "$work/hc.log" 2>&1 &
hc=$!
for _ in $(seq 100); do grep -q "^[0-9]" "$work/healthy" 2> /dev/null && break; sleep 0.05; done
check "--health-file: the stale file replaced by the service's pid once on the domain" grep -qx "$hc" "$work/healthy"
kill "$hc"; wait "$hc"
check "--health-file: removed once the service has ended" test ! -e "$work/healthy"
# The UDP drive backend: bad [drives] values name file:line; a plant without drives ends with
# exit 2 naming the address (nothing commanded); the drive simulator refuses a port in use.
printf '[drives]\nwatchdog_timeout = 0.0001\n' > "$work/drives.toml"
"$bin/stewart-drive-sim/stewart-drive-sim" --config "$work/drives.toml" > "$work/out" 2>&1; rc=$?
check "drive-sim watchdog below dt exits 2" test $rc -eq 2
check "drive-sim watchdog below dt names file:line" grep -q "drives.toml:2: drives.watchdog_timeout" "$work/out"
printf '[drives]\naddress = "localhost:7710"\n' > "$work/drives.toml"
"$bin/stewart-plant/stewart-plant" --config "$work/drives.toml" > "$work/out" 2>&1; rc=$?
check "drives.address not IPv4:PORT exits 2" test $rc -eq 2
check "drives.address names file:line" grep -q "drives.toml:2: drives.address" "$work/out"
printf '[service]\nstartup_timeout = 0.5\nloop = "realtime"\n' > "$work/nodrives.toml"
CYCLONEDDS_URI='<General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General>' \
  "$bin/stewart-plant/stewart-plant" --config "$work/nodrives.toml" --domain 115 --backend udp \
  --drives-address 127.0.0.1:47115 > "$work/out" 2>&1; rc=$?
check "plant without drives exits 2" test $rc -eq 2
check "plant without drives names the address" grep -q "no feedback from the drives at 127.0.0.1:47115" "$work/out"
"$bin/stewart-drive-sim/stewart-drive-sim" --drives-address 127.0.0.1:47115 --loop lockstep > "$work/ds.log" 2>&1 & ds=$!
for _ in $(seq 100); do grep -q "drives on udp" "$work/ds.log" 2> /dev/null && break; sleep 0.05; done
"$bin/stewart-drive-sim/stewart-drive-sim" --drives-address 127.0.0.1:47115 > "$work/out" 2>&1; rc=$?
check "a second drive-sim on the same port exits 2" test $rc -eq 2
check "a second drive-sim names the port" grep -q "cannot bind udp 127.0.0.1:47115" "$work/out"
kill "$ds"; wait "$ds"
# stewart-launch --netns: an unknown service or namespace is refused before anything starts.
"$bin/stewart-launch/stewart-launch" --domain 115 --out "$work/l1" --netns bogus=x > "$work/out" 2>&1; rc=$?
check "--netns bogus=x exits 2" test $rc -eq 2
check "--netns bogus=x names the services" grep -q "expected SERVICE=NETNS" "$work/out"
"$bin/stewart-launch/stewart-launch" --domain 115 --out "$work/l2" --netns plant=stewart-no-such-ns > "$work/out" 2>&1; rc=$?
check "--netns with a missing namespace exits 2" test $rc -eq 2
check "--netns with a missing namespace names it" grep -q "no network namespace stewart-no-such-ns" "$work/out"
check "--netns refused before the output directory is made" test ! -e "$work/l1" -a ! -e "$work/l2"
"$bin/stewart-launch/stewart-launch" --domain 115 --out "$work/l3" --netns plant=../.. > "$work/out" 2>&1; rc=$?
check "--netns plant=../.. exits 2" test $rc -eq 2
# DDS Security: a missing PKI is an error naming the file, before the service joins a domain.
"$bin/stewart-plant/stewart-plant" --domain 115 --secure "$work/no-pki" > "$work/out" 2>&1; rc=$?
check "--secure without a PKI exits 2" test $rc -eq 2
check "--secure without a PKI names the file" grep -q "identity CA $work/no-pki/identity_ca.pem: cannot read" "$work/out"
"$bin/stewart-plant/stewart-plant" --domain 115 --secure "$work" --identity ../x > "$work/out" 2>&1; rc=$?
check "--identity ../x exits 2" test $rc -eq 2
echo "$fails failed"
test $fails -eq 0
