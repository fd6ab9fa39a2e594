#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs, only those missing. Run as root.
set -euo pipefail
packages=(
  g++ cmake make git clang-format
  libeigen3-dev libtomlplusplus-dev libcli11-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  cyclonedds-dev cyclonedds-tools libprotobuf-dev protobuf-compiler
  libssl-dev openssl     # DDS Security: identity checks, deploy/security/make-pki.sh
  gnuplot-nox            # stewart-telemetry plot
  python3                # the benchmark scripts' arithmetic
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node.js and npm for the @mcap/core interoperability test: Debian's packages unless a node
# and an npm are already on the PATH (e.g. a NodeSource build, whose nodejs bundles npm and
# conflicts with Debian's npm package).
command -v node > /dev/null || missing+=(nodejs)
command -v npm > /dev/null || missing+=(npm)
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
