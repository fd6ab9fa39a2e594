#!/usr/bin/env bash
# Configures and builds the project into build/ (Release, warnings as errors).
#   build.sh [TARGET...]   only these targets (e.g. the image's build stage: the services)
# STEWART_BUILD_DIR: the build directory; STEWART_CMAKE_ARGS: extra configure arguments.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
# shellcheck disable=SC2086  # STEWART_CMAKE_ARGS is a list of words
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSTEWART_WERROR=ON \
  ${STEWART_CMAKE_ARGS:-} >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j"$(nproc)" "${targets[@]}"
