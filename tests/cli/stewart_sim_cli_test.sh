#!/usr/bin/env bash
# stewart-sim as a user runs it: outputs, overrides, and clear failures with non-zero exits.
set -u
sim="$1"
src="$2"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
check() {  # check NAME CONDITION...
  local name="$1"; shift
  if "$@"; then echo "ok   $name"; else echo "FAIL $name"; fails=$((fails + 1)); fi
}

# A short run with every output.
"$sim" --quiet --config "$src/deploy/config/paper.toml" --duration 6 --csv "$work/run.csv" \
  --json "$work/run.json" > "$work/stdout" 2> "$work/stderr"
check "short run exits 0" test $? -eq 0
check "csv has header + 6000 rows" test "$(wc -l < "$work/run.csv")" -eq 6001
check "csv header names columns" grep -q '^t,ref_x,ref_y,ref_z,ref_roll' "$work/run.csv"
for key in rms_error max_error peak_leg_force leg_length_min leg_length_max steps; do
  check "json has $key" grep -q "\"$key\":" "$work/run.json"
done
check "json steps = 6000" grep -q '"steps":6000' "$work/run.json"
check "stdout has summary" grep -q 'rms error' "$work/stdout"

# Overrides reach the run.
"$sim" --quiet --duration 6 --mass-scale 1.5 --inertia-scale 0.5 --switching sign --omega 0.5 \
  --json - > "$work/over.json" 2>&1
check "override run exits 0" test $? -eq 0
check "mass scale in json" grep -q '"mass_scale":1.5' "$work/over.json"
check "inertia scale in json" grep -q '"inertia_scale":0.5' "$work/over.json"
check "switching in json" grep -q '"switching":"sign"' "$work/over.json"
check "omega in json" grep -q '"omega":0.5' "$work/over.json"

# Wrong options and config: non-zero exit and a message naming the problem.
expect_fail() {  # expect_fail NAME PATTERN ARGS...
  local name="$1" pattern="$2"; shift 2
  "$sim" "$@" > "$work/out" 2>&1
  local rc=$?
  check "$name exits non-zero" test $rc -ne 0
  check "$name message" grep -q -- "$pattern" "$work/out"
}
expect_fail "unknown option" "--bogus" --bogus
expect_fail "bad switching" "switching" --switching bang
expect_fail "negative duration" "duration" --duration -1
expect_fail "missing config" "nonexistent.toml" --config "$work/nonexistent.toml"
printf '[controller]\nphi = 0\n' > "$work/bad.toml"
expect_fail "bad config value" "bad.toml:2: controller.phi" --config "$work/bad.toml"
printf '[plant]\nmas_scale = 2\n' > "$work/typo.toml"
expect_fail "unknown config key" "typo.toml:2: plant.mas_scale: unknown key" --config "$work/typo.toml"
expect_fail "unwritable csv" "cannot open" --duration 6 --csv /nonexistent-dir/x.csv
expect_fail "metrics window after the end" "metrics_start = 5 s must be in" --duration 2

# The law selection reaches the run and its summary.
"$sim" --quiet --duration 3 --metrics-start 1 --law integral --mass-scale 1.5 --json - \
  > "$work/law.json" 2>&1
check "law run exits 0" test $? -eq 0
check "law in json" grep -q '"law":"integral"' "$work/law.json"
expect_fail "bad law" "law" --law pid

# sweep: one row per case, in case order whatever the thread count; tables and figures.
"$sim" sweep --quiet --law paper,integral --grid mass_inertia_scale=0.5,1.5 \
  --random encoder_noise=0:1e-6 --samples 2 --seed 3 --duration 2 --metrics-start 1 \
  --threads 1 --jsonl "$work/sweep1.jsonl" --csv "$work/sweep1.csv" --markdown "$work/sweep1.md" \
  --plot "$work/plots" 2> "$work/sweep.err"
check "sweep exits 0" test $? -eq 0
check "sweep: 8 JSON rows" test "$(wc -l < "$work/sweep1.jsonl")" -eq 8
check "sweep: CSV header + 8 rows" test "$(wc -l < "$work/sweep1.csv")" -eq 9
check "sweep: markdown header + 8 rows" test "$(grep -c '^|' "$work/sweep1.md")" -eq 10
check "sweep: rows name their law" grep -q '"law":"integral"' "$work/sweep1.jsonl"
check "sweep: figures" test -s "$work/plots/sweep-mass_inertia_scale-rms-z.png" \
  -a -s "$work/plots/sweep-distribution.png"
"$sim" sweep --quiet --law paper,integral --grid mass_inertia_scale=0.5,1.5 \
  --random encoder_noise=0:1e-6 --samples 2 --seed 3 --duration 2 --metrics-start 1 \
  --threads 2 --jsonl "$work/sweep2.jsonl"
check "sweep: same rows on two threads" cmp -s "$work/sweep1.jsonl" "$work/sweep2.jsonl"
check "sweep --list names the parameters" sh -c "'$sim' sweep --list | grep -q friction_coulomb"
expect_fail "sweep: unknown parameter" "unknown parameter 'bogus'" sweep --grid bogus=1
expect_fail "sweep: bad range" "lo:hi:n" sweep --grid k=1:2:1
expect_fail "sweep: bad case value" "sweep case 0" sweep --grid mass_scale=-1
expect_fail "sweep: unwritable output" "cannot open" sweep --grid k=10 --csv /nonexistent-dir/x.csv
expect_fail "sweep: full disk" "write failed" sweep --grid k=10 --jsonl /dev/full

echo "$fails failed"
test $fails -eq 0
