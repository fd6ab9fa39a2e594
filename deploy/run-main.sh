#!/usr/bin/env bash
# The main job: install what is missing, build, and run the paper scenario through the four
# processes of the loopback deployment (lockstep: deterministic, and identical to stewart-sim);
# prints the run's summary. Extra arguments go to stewart-launch, e.g.
#   bash deploy/run-main.sh --loop realtime --duration 20
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/install-deps.sh"
bash "$root/deploy/build.sh" >/dev/null
build="${STEWART_BUILD_DIR:-$root/build}"
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$root/deploy/cyclonedds-loopback.xml}"
exec "$build/services/stewart-launch/stewart-launch" \
  --config "$root/deploy/config/paper-lockstep.toml" --out "$build/runs/paper" "$@"
