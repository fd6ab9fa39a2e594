#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs, only those missing. Run as root.
#   install-deps.sh            everything: build, tests, benchmarks, tools
#   install-deps.sh --build    only what building the services takes (the image's build stage)
#   install-deps.sh --runtime  only what the stewart-* executables need at run time (the image's
#                              runtime stage; openssl for the site PKI script)
set -euo pipefail
mode="${1:-all}"
build_packages=(
  g++ cmake make
  libeigen3-dev libtomlplusplus-dev libcli11-dev libspdlog-dev libgtest-dev libgmock-dev
  cyclonedds-dev cyclonedds-tools libprotobuf-dev protobuf-compiler zlib1g-dev
  nlohmann-json3-dev
  libssl-dev             # DDS Security: identity checks
)
runtime_packages=(
  libddsc0debian libprotobuf32 libspdlog1.10 libfmt9 libtomlplusplus3 libssl3 zlib1g
  openssl                # deploy/security/make-pki.sh
)
case "$mode" in
  all)
    packages=("${build_packages[@]}"
      git clang-format libbenchmark-dev openssl
      gnuplot-nox        # stewart-telemetry plot
      python3)           # the benchmark scripts' arithmetic
    ;;
  --build) packages=("${build_packages[@]}") ;;
  --runtime) packages=("${runtime_packages[@]}") ;;
  *) echo "install-deps: unknown argument $mode (--build, --runtime or nothing)" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm for the @mcap/core interoperability test: Debian's packages unless a node
# and an npm are already on the PATH (e.g. a NodeSource build, whose nodejs bundles npm and
# conflicts with Debian's npm package).
if [ "$mode" = all ]; then
  command -v node > /dev/null || missing+=(nodejs)
  command -v npm > /dev/null || missing+=(npm)
fi
# Fast DDS 2.9 and fastddsgen for the foreign-vendor host test: optional (the test skips,
# saying so, when they cannot be installed), and tried only along with missing required
# packages, so that a machine with everything required needs no apt mirror.
optional=()
if [ "$mode" = all ] && [ ${#missing[@]} -gt 0 ]; then
  for p in libfastrtps-dev fastddsgen; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || optional+=("$p")
  done
fi
if [ ${#missing[@]} -eq 0 ] && [ ${#optional[@]} -eq 0 ]; then
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}" >&2
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if [ ${#optional[@]} -gt 0 ]; then
  echo "install-deps: installing ${optional[*]} (optional)" >&2
  apt-get install -y -qq --no-install-recommends "${optional[@]}" >/dev/null ||
    echo "install-deps: ${optional[*]} not installed: the Fast DDS host test will be skipped" >&2
fi
