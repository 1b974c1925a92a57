#!/usr/bin/env bash
# The seed paper's four-cube test (its Figure 10) on the viper-pro-like platform: a
# 4 x 4 x 1 in block in the top-right corner and three 1 in cubes elsewhere, each compensated
# uniformly and location-dependently, both simulated with the true beam.
# Usage: tools/scripts/four_cubes.sh [VOXEL]      (default 0.002 in; 0.004 runs 8x faster)
# Writes out/four_cubes.json and out/four_cubes.png and prints the per-cube table.
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -x build/vdb_nuoffset ] || tools/scripts/setup.sh
VOXEL="${1:-0.002}"
mkdir -p out
build/vdb_nuoffset evaluate \
  assets/demo/cube_4x4x1in.stl assets/demo/cube_1in.stl assets/demo/cube_1in.stl \
  assets/demo/cube_1in.stl \
  --machine viper-pro-like --voxel "$VOXEL" \
  --at 13,10.5 --at 0,0 --at -14,0 --at -14,-11.5 \
  --report out/four_cubes.json --png out/four_cubes.png
