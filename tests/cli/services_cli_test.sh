#!/usr/bin/env bash
# Every service's command line: --help and --version work, wrong options and bad config exit
# non-zero with a message naming the problem (config: file:line). No DDS traffic is needed.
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
for s in stewart-plant stewart-controller stewart-cueing stewart-recorder stewart-launch stewart-host-demo; do
  exe="$bin/$s/$s"
  "$exe" --help > "$work/out" 2>&1; check "$s --help" test $? -eq 0
  check "$s --help names --config" grep -q -- "--config" "$work/out"
  "$exe" --version > "$work/out" 2>&1; check "$s --version" grep -q "$s 0\." "$work/out"
  "$exe" --bogus > "$work/out" 2>&1; check "$s --bogus fails" test $? -ne 0
  "$exe" --domain 999 > "$work/out" 2>&1; check "$s --domain 999 fails" test $? -ne 0
  "$exe" --config "$work/bad.toml" > "$work/out" 2>&1; rc=$?
  check "$s bad config exits 2" test $rc -eq 2
  check "$s bad config names file:line" grep -q "bad.toml:2: service.loop" "$work/out"
  "$exe" --config "$work/typo.toml" > "$work/out" 2>&1
  check "$s unknown section names file:line" grep -q "typo.toml:1: controler: unknown section" "$work/out"
done
echo "$fails failed"
test $fails -eq 0
