#!/usr/bin/env bash
# The README's run commands, as written (each must appear verbatim in README.md): the quick
# start's main job (lockstep), the same over the UDP drive protocol, the real-time run, with a hot standby, the in-process run, the
# soak example, the secured main job with its PKI (made in /tmp/stewart-pki, as written), the
# robustness sweep and the control-law table. Each must exit 0 with a fault-free result. (The quick start's test command
# is this suite itself.) Uses the build tree the suite runs in.
set -u
root="$1"
cd "$root"
fails=0
check() {
  local name="$1"; shift
  if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
commands=(
  "bash deploy/run-main.sh"
  "bash deploy/run-main.sh --backend udp"
  "bash deploy/run-main.sh --loop realtime --duration 20"
  "bash deploy/run-main.sh --loop realtime --duration 20 --standby-controllers 1"
  "bash deploy/run-sim.sh"
  "bash deploy/soak.sh 2 10"
  "bash deploy/security/make-pki.sh /tmp/stewart-pki"
  "bash deploy/run-main.sh --secure /tmp/stewart-pki"
  "build/services/stewart-sim/stewart-sim sweep --law paper,integral --grid mass_inertia_scale=0.5,1.5 --metrics-start 1 --markdown -"
  "bash deploy/control-table.sh"
)
i=0
for c in "${commands[@]}"; do
  i=$((i + 1))
  fails_before=$fails
  check "README shows: $c" grep -qF -- "$c" README.md
  timeout 600 bash -c "$c" > "$work/$i.txt" 2>&1
  rc=$?
  # A real-time run on this VM faults, and parks, when the machine freezes one of its
  # processes past the command deadline (docs/service.md, "Timing": up to 161 ms seen, against
  # 100 ms); such a run is shown, with its services' warnings, and run once more, which must
  # then be fault-free. A lockstep run, or a second fault, fails.
  case "$c" in
    *"--loop realtime"*)
      if [ $rc -eq 0 ] && ! grep -q "fault bits 0x0" "$work/$i.txt"; then
        echo "note $c faulted; its summary and warnings, then once more:"
        tail -n 30 "$work/$i.txt"
        grep -h -E '\[(warning|error|critical)\]' build/runs/paper/*.log | tail -n 20
        timeout 600 bash -c "$c" > "$work/$i.txt" 2>&1
        rc=$?
      fi ;;
  esac
  check "$c exits 0" test $rc -eq 0
  case "$c" in
    *run-main.sh*) check "$c: no fault" grep -q "fault bits 0x0" "$work/$i.txt" ;;
    *soak.sh*) check "$c: no fault" grep -q "total: 2 runs, 0 with a fault" "$work/$i.txt" ;;
    *run-sim.sh*) check "$c: a tracking summary" grep -q "rms" "$work/$i.txt" ;;
    *"stewart-sim sweep"*) check "$c: four rows" test "$(grep -c '^| [0-9]' "$work/$i.txt")" -eq 4 ;;
    *control-table.sh*) check "$c: the integral law with all effects" grep -q '^| + payload, all effects | integral | ' "$work/$i.txt" ;;
    *make-pki.sh*) check "$c: the plant's identity" build/services/stewart-security/stewart-security check --dir /tmp/stewart-pki --identity plant-0 ;;
  esac
  # Any failed check shows the command's last lines (the fault, the summary).
  [ $fails -eq "$fails_before" ] || tail -n 30 "$work/$i.txt"
done
echo "$fails failed"
[ $fails -eq 0 ]
