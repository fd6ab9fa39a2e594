#!/usr/bin/env bash
# Configures and builds the project into build/ (Release, warnings as errors).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSTEWART_WERROR=ON >/dev/null
cmake --build "$build" -j"$(nproc)"
