#!/usr/bin/env bash
# stewart-telemetry on a long recording, in bounded memory (issue 17): writes SECONDS (default
# 2500, ~2.2 GB) of a 1 kHz platform and its host as the recorder would, into a set of 512 MiB
# files (tests/bench/synthetic_recording), then times `stewart-telemetry summary`, `export
# --joined`, `fidelity` and `compare` (the set against itself) of the set and reports their peak
# RSS (GNU time). Usage: bench-summary.sh [SECONDS] [BUILD_DIR]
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
# The joined table of the same set in one pass (export --joined, StateJoiner): the whole set is
# read and joined, the rows of 100 s of it written.
/usr/bin/time -f "%e s, peak RSS %M KiB" "$build/services/stewart-telemetry/stewart-telemetry" \
  export "$work" --joined --start 1000 --end 1100 --out "$work/joined" > /dev/null 2> "$work/time.txt"
echo "export --joined (rows of 1000..1100 s: $(($(wc -l < "$work/joined/platform_0.csv") - 1))): $(tail -1 "$work/time.txt")"
# The cueing fidelity of the whole set in one pass (FidelitySink: 500 delays searched per axis).
/usr/bin/time -f "%e s, peak RSS %M KiB" "$build/services/stewart-telemetry/stewart-telemetry" \
  fidelity "$work" > "$work/fidelity.txt" 2> "$work/time.txt"
echo "fidelity ($(head -1 "$work/fidelity.txt")): $(tail -1 "$work/time.txt")"
# Two runs state by state (the set against itself: each read on its own thread, merged as they
# come): twice the data of the others.
/usr/bin/time -f "%e s, peak RSS %M KiB" "$build/services/stewart-telemetry/stewart-telemetry" \
  compare --expect-identical "$work" "$work" > "$work/compare.txt" 2> "$work/time.txt"
echo "compare ($(head -1 "$work/compare.txt")): $(tail -1 "$work/time.txt")"
