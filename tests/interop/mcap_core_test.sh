#!/usr/bin/env bash
# An independent MCAP implementation reads our recordings: installs the MCAP reference library
# for TypeScript (@mcap/core) from the npm registry (once, into BUILD/npm), records a short
# lockstep run of the four processes, and checks with mcap_core_check.mjs that schemas,
# channels, message counts, metadata and a decoded PlatformState agree with what
# stewart-telemetry reports.
# Usage: mcap_core_test.sh BUILD_DIR SOURCE_DIR DOMAIN
set -euo pipefail
build=$1 src=$2 domain=$3
command -v node > /dev/null && command -v npm > /dev/null ||
  { echo "mcap_core_test: node and npm are needed (deploy/install-deps.sh installs them)" >&2; exit 1; }
npm_dir="$build/npm"
if [ ! -f "$npm_dir/node_modules/@mcap/core/package.json" ]; then
  mkdir -p "$npm_dir"
  (cd "$npm_dir" && echo '{"private":true,"type":"module"}' > package.json &&
    npm install --no-audit --no-fund --loglevel=error @mcap/core@2 > npm-install.log 2>&1) ||
    { echo "mcap_core_test: npm install @mcap/core failed:" >&2; cat "$npm_dir/npm-install.log" >&2; exit 1; }
fi
cp "$src/tests/interop/mcap_core_check.mjs" "$npm_dir/"
work=$(mktemp -d "${TMPDIR:-/tmp}/mcap-core-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
export CYCLONEDDS_URI="file://$src/deploy/cyclonedds-loopback.xml"
cat > "$work/run.toml" <<TOML
[scenario]
duration = 2.0
metrics_start = 0.5
[service]
loop = "lockstep"
[modes]
start_engaged = true
TOML
"$build/services/stewart-launch/stewart-launch" --config "$work/run.toml" --domain "$domain" \
  --out "$work/run" --log-level warn > "$work/launch.txt"
tool="$build/services/stewart-telemetry/stewart-telemetry"
"$tool" summary --json "$work/run/run.mcap" > "$work/summary.json"
"$tool" export "$work/run/run.mcap" --out "$work/csv" --topic stewart_platform_state > /dev/null
node "$npm_dir/mcap_core_check.mjs" "$work/run/run.mcap" "$work/summary.json" \
  "$work/csv/stewart_platform_state_p0.csv"

# A recording cut short by a full disk (a 2 MB file-size limit on the deployment): the recorder
# ends the file after its last complete chunk (with its summary when there is room, else with
# DataEnd and a bare footer: unindexed-ok), and @mcap/core reads that file too.
cat > "$work/full.toml" <<TOML
[service]
loop = "realtime"
[modes]
start_engaged = true
[scenario]
metrics_start = 1.0
TOML
(ulimit -f 2000 && exec "$build/services/stewart-launch/stewart-launch" --config "$work/full.toml" \
  --domain "$domain" --out "$work/full" --duration 6 --log-level warn > "$work/full-launch.txt" 2>&1) || true
grep -q "recording stopped: .*File too large" "$work/full/recorder.log" ||
  { echo "mcap_core_test: the recorder did not stop on the file-size limit:" >&2; cat "$work/full/recorder.log" >&2; exit 1; }
"$tool" summary --json "$work/full/run.mcap" > "$work/full-summary.json"
"$tool" export "$work/full/run.mcap" --out "$work/full-csv" --topic stewart_platform_state > /dev/null
node "$npm_dir/mcap_core_check.mjs" "$work/full/run.mcap" "$work/full-summary.json" \
  "$work/full-csv/stewart_platform_state_p0.csv" unindexed-ok
echo "mcap_core_test: @mcap/core reads the full-disk recording ($(stat -c %s "$work/full/run.mcap") bytes)"
