#!/usr/bin/env bash
# Set up (installs packages if missing), check the module graph (README, Architecture), build
# and run the whole test suite through CTest, then the unit tests under ASan/UBSan and a short
# run of every fuzz target.
# Extra arguments go to ctest. NUOFFSET_SKIP_SANITIZE=1 / NUOFFSET_SKIP_FUZZ=1 skip the last two.
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/setup.sh --no-build
python3 tools/scripts/check_architecture.py
tools/scripts/setup.sh
ctest --test-dir build --output-on-failure -j2 --timeout 1200 "$@"
# A short throughput run: figures and ratios printed, no time asserted.
build/bench/bench_compensate --size 0.5 --voxel 0.004
if [ "${NUOFFSET_SKIP_SANITIZE:-0}" != 1 ]; then tools/scripts/sanitize.sh; fi
if [ "${NUOFFSET_SKIP_FUZZ:-0}" != 1 ]; then tools/scripts/fuzz.sh 20000; fi
