#!/usr/bin/env bash
# The paper scenario in one process (stewart-sim), with its CSV time series and JSON summary.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/install-deps.sh"
bash "$root/deploy/build.sh" >/dev/null
build="${STEWART_BUILD_DIR:-$root/build}"
mkdir -p "$build/runs"
"$build/services/stewart-sim/stewart-sim" --config "$root/deploy/config/paper.toml" \
  --csv "$build/runs/paper.csv" --json "$build/runs/paper.json" "$@"
echo "time series: $build/runs/paper.csv   summary: $build/runs/paper.json"
