#!/usr/bin/env bash
# The summary of a long recording in bounded memory (issue 17): writes SECONDS (default 2500,
# ~2.1 GB) of a 1 kHz platform as the recorder would, into a set of 512 MiB files
# (tests/bench/synthetic_recording), then times `stewart-telemetry summary` of the set and
# reports its peak RSS (GNU time). Usage: bench-summary.sh [SECONDS] [BUILD_DIR]
set -euo pipefail
seconds=${1:-2500}
build=${2:-"$(dirname "$0")/../build"}
work=$(mktemp -d "${TMPDIR:-/tmp}/bench-summary.XXXXXX")
trap 'rm -rf "$work"' EXIT
command -v /usr/bin/time > /dev/null || { echo "bench-summary: /usr/bin/time is needed (apt-get install time)" >&2; exit 1; }
"$build/tests/bench/synthetic_recording" "$work/run.mcap" "$seconds"
bytes=$(du -cb "$work"/*.mcap | tail -1 | cut -f1)
echo "set: $(ls "$work"/*.mcap | wc -l) files, $bytes bytes"
/usr/bin/time -f "%e s, peak RSS %M KiB" "$build/services/stewart-telemetry/stewart-telemetry" \
  summary "$work" > "$work/summary.txt" 2> "$work/time.txt"
grep -E "messages in|^stewart_platform_state|rms error|   x |   z " "$work/summary.txt" | head -8
tail -1 "$work/time.txt"
awk -v b="$bytes" '/ s, peak RSS/ { printf "%.2f s per GB\n", $1 / (b / 1e9) }' "$work/time.txt"
