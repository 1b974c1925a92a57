#!/usr/bin/env bash
# Build the library, the CLI and the tests with AddressSanitizer and UndefinedBehaviorSanitizer
# (build-asan, GCC) and run the unit tests and a few small whole-pipeline tests under them.
# Any sanitizer report fails the run.
set -euo pipefail
cd "$(dirname "$0")/../.."
# -O1, as the sanitizers' documentation suggests: with their instrumentation GCC takes
# several times longer on the OpenVDB-heavy files at -O3, and the tests run nearly as fast
# at -O1 (figures: the commit that chose it, and the README).
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DNUOFFSET_SANITIZE=ON -DNUOFFSET_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tools/scripts/lsan.supp
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd build-asan/tests
./test_shape
./test_machine
./test_mesh
./test_layers --gtest_filter='CliFile*:Layers.Frame*:TiledSlicer.*'
./test_volume --gtest_filter='MeshDeviation.*:*DilateOracle*corner:DilateLayered*:CoverBalls*:VoxelizeMesh.EqualsMeshToVolumeForABoxWithATrimmedBand:ErodeBruteForce.*:Extract.AdaptivityOverride*:Extract.PredictedBox*:SplitBeyondBound.*:FeatureVoxels.*:SamplesOffZero.*'
./test_pipeline --gtest_filter='Evaluate.UniformErrorAtCornerIsSupportDifference:CompensateTiles.TilesGive*:CompensateTiles.TilesShared*:CompensateTiles.Refuses*:CompensateTiles.TilesWithSharp*:CompensateTiles.TilesSplit*'
./test_volume --gtest_filter='VoxelizeRegion.ACut*'
./test_cli --gtest_filter='Cli.BadInputs*:CliEvaluate.Bad*:Cli.HelpVersionAndUsage:CliJob.BadJob*:CliJob.APart*:Cli.BoundedAdaptive*'
./test_job
./test_pipeline --gtest_filter='CureModels.RefractionFollowsSnellThroughThePipeline'
./test_service
# The service under the sanitizers: the API tests against the instrumented server and workers.
NUOFFSET_CLI=$PWD/../vdb_nuoffset /usr/bin/python3 -u ../../tests/service/test_api.py
echo "sanitize: clean"
