#!/usr/bin/env bash
# Set up, build, and compensate the bundled demo part at the viper-pro-like corner.
set -euo pipefail
cd "$(dirname "$0")/../.."
tools/scripts/setup.sh
mkdir -p out
build/vdb_nuoffset compensate assets/demo/frame.stl --machine viper-pro-like --at 13,10.5 \
  --voxel 0.002 -o out/frame_toolpath.stl --vdb out/frame.vdb --report out/frame_report.json
echo "quickstart: wrote out/frame_toolpath.stl, out/frame.vdb and out/frame_report.json"
