#!/usr/bin/env bash
# Install every Debian package the build, the tests and the benchmark need, then build.
# Usage: tools/scripts/setup.sh [--no-build]     (run as root, or with sudo available)
set -euo pipefail
cd "$(dirname "$0")/../.."
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
PACKAGES=(
  build-essential cmake ninja-build pkg-config python3
  libopenvdb-dev libopenvdb-tools libboost-iostreams-dev libtbb-dev libblosc-dev
  libopenmesh-dev libgtest-dev googletest libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libpng-dev libpolyclipping-dev lib3mf-dev libzip-dev
  prusa-slicer
  libcpp-httplib-dev libsqlite3-dev libssl-dev chromium chromium-driver python3-selenium procps
  libopenmpi-dev openmpi-bin
  clang libclang-rt-14-dev
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
if [ "${1:-}" != "--no-build" ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j"$(nproc)"
fi
