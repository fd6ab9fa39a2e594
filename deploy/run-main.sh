#!/usr/bin/env bash
# The main job: install what is missing, build, and run the paper scenario through the four
# processes of the loopback deployment (lockstep: deterministic, and identical to stewart-sim);
# prints the run's summary. Extra arguments go to stewart-launch, e.g.
#   bash deploy/run-main.sh --loop realtime --duration 20
# (real time adds --standby-controllers 1 unless the arguments set it).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/deploy/install-deps.sh"
bash "$root/deploy/build.sh" >/dev/null
build="${STEWART_BUILD_DIR:-$root/build}"
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$root/deploy/cyclonedds-loopback.xml}"
# Real time runs one hot-standby controller beside the primary unless told otherwise (this
# VM freezes a single process for up to ~160 ms at times: docs/service.md, "Timing"; the
# standby takes over within its 10 ms lease). Lockstep needs none.
args=("$@")
realtime=0 standby_given=0
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[$i]}" in
    --loop=realtime) realtime=1 ;;
    --loop) [ "${args[$((i + 1))]:-}" = realtime ] && realtime=1 ;;
    --standby-controllers|--standby-controllers=*) standby_given=1 ;;
  esac
done
[ $realtime = 1 ] && [ $standby_given = 0 ] && args+=(--standby-controllers 1)
exec "$build/services/stewart-launch/stewart-launch" \
  --config "$root/deploy/config/paper-lockstep.toml" --out "$build/runs/paper" "${args[@]}"
