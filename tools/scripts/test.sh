#!/usr/bin/env bash
# Set up (installs packages if missing), build and run the whole test suite through CTest.
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/setup.sh
ctest --test-dir build --output-on-failure -j2 --timeout 1200 "$@"
