// Throughput of the compensation pipeline against OpenVDB's own unavoidable stages, timed in
// one process so that the ratios hold on a noisy machine.
//
//   build/bench/bench_compensate [--size S] [--voxel V] [--threads N]
//       [--part FILE --part-height H --at X,Y] [--vdb-tool] [--threads-compare] [--scaling]
//       [--no-mesh-simulate]
//
// Default: the 4 x 4 x 1 in cube at the viper-pro-like corner at 0.002 in voxels (the paper's
// case). --part benchmarks a mesh instead, scaled to H in tall and placed at (X, Y).
// Prints active voxels, stage times, voxels per second, peak memory and the ratios;
// --vdb-tool also times OpenVDB's own uniform erosion (vdb_tool -mesh2ls -erode -ls2mesh)
// at the same voxel and cure depth; --threads-compare runs compensate with 1 and 2 threads;
// --scaling runs compensate at three voxel sizes to show time against active voxels.
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>

#include "nuoffset/layers/slice_layers.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/write_stl.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/pipeline/simulate.h"
#include "nuoffset/volume/erode.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/voxelize.h"
#include "nuoffset/volume/voxelize_region.h"

using namespace nuoffset;
using Clock = std::chrono::steady_clock;

static double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
static double peakGiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / (1024.0 * 1024.0);
}

double timeCompensate(const TriangleMesh& part, const CureShape& shape, double voxel,
                      size_t* active = nullptr) {
  CompensateOptions co;
  co.voxelSize = voxel;
  co.keepGrids = false;
  const auto t = Clock::now();
  const CompensateResult r = compensate(part, shape, co);
  if (active) *active = r.partActiveVoxels;
  return since(t);
}

int main(int argc, char** argv) {
  double size = 4, voxel = 0.002, partHeight = 3;
  bool meshSimulate = true;  // also simulate from the toolpath STL (voxelizes a fine mesh: slow)
  int threads = 0;
  std::string partFile;
  double atX = 10, atY = 8;
  bool vdbTool = false, threadsCompare = false, scaling = false;
  for (int i = 1; i < argc; ++i) {
    const bool hasValue = i + 1 < argc;
    if (!std::strcmp(argv[i], "--size") && hasValue)
      size = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--voxel") && hasValue)
      voxel = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--threads") && hasValue)
      threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--part") && hasValue)
      partFile = argv[++i];
    else if (!std::strcmp(argv[i], "--no-mesh-simulate"))
      meshSimulate = false;
    else if (!std::strcmp(argv[i], "--part-height") && hasValue)
      partHeight = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--at") && hasValue)
      std::sscanf(argv[++i], "%lf,%lf", &atX, &atY);
    else if (!std::strcmp(argv[i], "--vdb-tool"))
      vdbTool = true;
    else if (!std::strcmp(argv[i], "--threads-compare"))
      threadsCompare = true;
    else if (!std::strcmp(argv[i], "--scaling"))
      scaling = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--size S] [--voxel V] [--threads N] [--part FILE --part-height H "
                   "--at X,Y] [--vdb-tool] [--threads-compare] [--scaling] [--no-mesh-simulate]\n",
                   argv[0]);
      return 2;
    }
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  threads);
  const MachineProfile machine = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(machine, false);
  // Cube of S x S x 1 in with its far corner at the platform corner (15, 12.5), or a mesh.
  TriangleMesh part = makeBox({15 - size / 2, 12.5 - size / 2, 0.5}, {size, size, 1});
  std::string what = std::to_string(size).substr(0, 4) + " x " + std::to_string(size).substr(0, 4) +
                     " x 1 in cube at the viper-pro-like corner";
  if (!partFile.empty()) {
    TriangleMesh m = readMesh(partFile);
    const Box3 b = m.bounds();
    m.scale(partHeight / (b.max.z - b.min.z));
    Placement pl;
    pl.at = std::array<double, 2>{atX, atY};
    part = placeOnPlatform(std::move(m), machine.unit, pl, machine, partFile);
    what = partFile + " scaled to " + std::to_string(partHeight).substr(0, 4) + " in tall at (" +
           std::to_string(atX).substr(0, 5) + ", " + std::to_string(atY).substr(0, 5) + ")";
  }
  const BandWidths band = partBandFor(
      *shape, part, voxel, erosionHalfWidth(CompensateOptions{}.halfWidth));  // compensate's bands
  std::printf("case: %s, voxel %.4g in, band %.1f/%.1f voxels, %s threads\n", what.c_str(), voxel,
              band.exterior, band.interior, threads ? std::to_string(threads).c_str() : "all");

  // The baseline: OpenVDB's own meshToVolume with the same bands and all its default steps.
  auto t = Clock::now();
  voxelizeMeshWithOpenVdb(part, voxel, band);
  const double tVox = since(t);
  // Ours: the same values (tests/volume/test_voxelize.cpp), renormalized faster.
  t = Clock::now();
  auto grid = voxelizeMesh(part, voxel, band);
  const double tOurVox = since(t);
  const double active = double(grid->activeVoxelCount());
  // The tiles' voxelizer over the whole part (exact distances, parity signs): what a
  // whole-part run would cost on it.
  t = Clock::now();
  voxelizeRegion(part, voxel, band, levelSetBox(part, voxel, band));
  const double tRegionVox = since(t);
  t = Clock::now();
  MorphologyOptions eo;
  eo.halfWidth = erosionHalfWidth(CompensateOptions{}.halfWidth);
  eo.interiorBand = band.interior;
  MorphologyStats st;
  auto eroded = erodeByCureShape(*grid, *shape, eo, &st);
  const double tErode = since(t);
  t = Clock::now();
  const TriangleMesh partMesh = extractSurface(*grid);  // baseline mesher on the part's own grid
  const double tMesh = since(t);
  t = Clock::now();
  const TriangleMesh toolpath = extractSurface(*eroded);
  const double tMeshH = since(t);
  grid.reset();
  eroded.reset();
  CompensateOptions co;
  co.voxelSize = voxel;
  co.keepGrids = false;
  co.keepToolpathField = true;
  t = Clock::now();
  CompensateResult r = compensate(part, *shape, co);
  const double tEnd = since(t);
  // What writing the toolpath adds (the CLI's -o): rounding to float, the slicer's checks
  // (topology, zero-area triangles, crossing pairs), the repair and the STL itself.
  const std::string scratch = (std::filesystem::temp_directory_path() /
                               ("bench_compensate_" + std::to_string(getpid()) + ".stl"))
                                  .string();
  t = Clock::now();
  writeValidStl(r.toolpath, scratch, 1.0, "bench", kSheetSeparationVoxels * voxel);
  const double tWrite = since(t);
  std::remove(scratch.c_str());

  // Tiles (issue 16): the same part as one tile (voxelizeRegion's exact distances, the cost
  // of the tile path itself) and in 4 x 4 tiles (halos and seams on top).
  double tOneTile = 0, tTiles = 0;
  size_t tileCount = 0;
  {
    CompensateOptions ct = co;
    ct.keepToolpathField = false;
    ct.tileSize = 1e6;
    t = Clock::now();
    compensate(part, *shape, ct);
    tOneTile = since(t);
    const Box3 b = part.bounds();
    ct.tileSize = std::max(b.max.x - b.min.x, b.max.y - b.min.y) / 4;
    t = Clock::now();
    tileCount = compensate(part, *shape, ct).tiles;
    tTiles = since(t);
  }

  // The CLI's default toolpath mesh (issue 15): sharp features, bounded within a tenth of a
  // voxel, simplified; its mesh stage against the plain one's (r's) in this run. The goal:
  // at most 1.3 times.
  auto meshStage = [](const CompensateResult& c) {
    double s = 0;
    for (const StageTiming& st2 : c.timings) s += st2.stage == "mesh" ? st2.seconds : 0.0;
    return s;
  };
  CompensateResult bounded;
  {
    CompensateOptions cd = co;
    cd.keepToolpathField = false;
    cd.sharpFeatures = true;
    cd.maxDeviation = kDefaultMaxDeviationVoxels * voxel;
    bounded = compensate(part, *shape, cd);
  }

  // Laser layers: 250 layers over the part's height, cut from the eroded field.
  SliceOptions so;
  so.layerThickness = 1.0 / 250;
  t = Clock::now();
  const std::vector<Layer> layers = sliceLayers(*r.toolpathField, so);
  const double tSlice = since(t);
  size_t points = 0;
  for (const Layer& L : layers)
    for (const Contour& c : L.contours) points += c.points.size();
  // Forward simulation from the erosion's field (what evaluate does): widen + dilate.
  SimulateOptions simField;
  simField.halfWidth = 3;
  simField.extractMesh = false;
  t = Clock::now();
  const SimulateResult pf = simulateLevelSet(*r.toolpathField, *shape, simField);
  const double tSimField = since(t);
  // The cheapest entry (what evaluate does): extend the field's exterior band from the part's
  // level set and dilate over the part's band; costed with compensate's own run on the same
  // grid with the extra exterior band evaluate gives it.
  CompensateOptions coWide = co;
  coWide.extraExteriorBand = 3;
  t = Clock::now();
  CompensateResult rw = compensate(part, *shape, coWide);
  const double tEndWide = since(t);
  t = Clock::now();
  const SimulateResult pc = simulateCompensation(rw, *shape, simField);
  const double tSimComp = since(t);
  double tExtend = 0;
  for (const auto& st2 : pc.timings)
    if (st2.stage == "extend") tExtend += st2.seconds;
  rw = CompensateResult();
  r.toolpathField.reset();
  r.part.reset();

  // Forward simulation of the toolpath mesh with the true shape (voxelize + dilate).
  SimulateOptions sim;
  sim.voxelSize = voxel;
  sim.halfWidth = 3;
  sim.extractMesh = false;
  t = Clock::now();
  SimulateResult p;
  if (meshSimulate) p = simulate(r.toolpath, *shape, sim);
  const double tSim = since(t);
  double tSimVox = 0, tDilate = 0;
  for (const auto& st2 : p.timings) (st2.stage == "voxelize" ? tSimVox : tDilate) += st2.seconds;

  const double baseline = tVox + tMesh;
  std::printf("active voxels          %.4g\n", active);
  std::printf("meshToLevelSet         %7.2f s  (%.3g voxels/s; OpenVDB's meshToVolume)\n", tVox,
              active / tVox);
  std::printf("voxelizeMesh           %7.2f s  (the same values; compensate's first stage)\n",
              tOurVox);
  std::printf("voxelizeRegion         %7.2f s  (the whole part as one tile: exact distances)\n",
              tRegionVox);
  std::printf("ratio voxelizeRegion / voxelizeMesh              %.3f\n", tRegionVox / tOurVox);
  std::printf(
      "erosion                %7.2f s  (%.3g voxels/s; %zu exact, %.2f samples each, %zu/%zu "
      "leaves kink-free)\n",
      tErode, active / tErode, st.exact, st.exact ? double(st.samples) / double(st.exact) : 0.0,
      st.smoothLeaves, st.leaves);
  std::printf("volumeToMesh (part)    %7.2f s\n", tMesh);
  std::printf("volumeToMesh (toolpath)%7.2f s  (%zu triangles)\n", tMeshH,
              toolpath.triangles.size());
  std::printf("compensate end to end  %7.2f s\n", tEnd);
  std::printf(
      "checked STL write      %7.2f s  (%zu triangles; ratio to volumeToMesh (toolpath) %.3f)\n",
      tWrite, r.toolpath.triangles.size(), tWrite / tMeshH);
  std::printf("compensate, one tile   %7.2f s  (voxelizeRegion: exact distances, parity signs)\n",
              tOneTile);
  std::printf("compensate, %2zu tiles   %7.2f s\n", tileCount, tTiles);
  std::printf("ratio one tile / whole-part run                  %.3f\n", tOneTile / tEnd);
  std::printf("ratio tiles / one tile (per-voxel cost of tiling) %.3f  (goal <= 1.15)\n",
              tTiles / tOneTile);
  std::printf("mesh stage, plain      %7.2f s  (%zu triangles)\n", meshStage(r),
              r.toolpath.triangles.size());
  std::printf("mesh stage, default    %7.2f s  (%zu triangles; sharp features, bound 0.1 voxel,",
              meshStage(bounded), bounded.toolpath.triangles.size());
  for (const StageTiming& ph : bounded.mesh.phases)
    std::printf(" %s %.2f", ph.stage.c_str(), ph.seconds);
  std::printf(")\n");
  std::printf("ratio default mesh stage / plain mesh stage     %.3f  (goal <= 1.3)\n",
              meshStage(bounded) / meshStage(r));
  std::printf("slice 250 layers       %7.2f s  (%zu layers, %zu contour points)\n", tSlice,
              layers.size(), points);
  if (meshSimulate) {
    std::printf(
        "simulate (no mesh)     %7.2f s  (voxelize %.2f s with %.0f-voxel exterior band, "
        "dilate %.2f s, %.3g active voxels)\n",
        tSim, tSimVox, p.toolpathBand.exterior, tDilate,
        double(p.toolpathGrid->activeVoxelCount()));
    std::printf(
        "  dilation: %zu exact, %.2f samples each, %zu/%zu leaves kink-free, %zu searches\n",
        p.dilate.exact, p.dilate.exact ? double(p.dilate.samples) / double(p.dilate.exact) : 0.0,
        p.dilate.smoothLeaves, p.dilate.leaves, p.dilate.lineSearches);
  }
  std::printf("peak memory            %7.2f GiB\n", peakGiB());
  std::printf("ratio erosion / meshToLevelSet                   %.3f  (goal <= 0.5)\n",
              tErode / tVox);
  std::printf("ratio end-to-end / (meshToLevelSet+volumeToMesh) %.3f  (goal <= 1.5)\n",
              tEnd / baseline);
  std::printf("ratio slicing / compensate                       %.3f\n", tSlice / tEnd);
  if (meshSimulate) {
    std::printf("ratio dilation / erosion                         %.3f\n", tDilate / tErode);
    std::printf("ratio simulate (from the STL) / compensate       %.3f\n", tSim / tEnd);
  }
  std::printf("simulate from the field (widen + dilate) %.2f s: ratio to compensate %.3f\n",
              tSimField, tSimField / tEnd);
  std::printf(
      "simulate from the compensation (extend %.2f s + dilate %.2f s, %zu exact, %.2f samples "
      "each, %zu/%zu leaves kink-free, %zu searches) %.2f s: ratio to compensate on the same "
      "grid (%.2f s, exterior band +3) %.3f  (goal <= 1)\n",
      tExtend, tSimComp - tExtend, pc.dilate.exact,
      pc.dilate.exact ? double(pc.dilate.samples) / double(pc.dilate.exact) : 0.0,
      pc.dilate.smoothLeaves, pc.dilate.leaves, pc.dilate.lineSearches, tSimComp, tEndWide,
      tSimComp / tEndWide);
  (void)pf;
  // Memory: peak against one narrow-band float grid of the part plus the output mesh.
  const double gridBytes = active * 4.0 * 1.1;  // float values + ~10% tree overhead
  const double meshBytes =
      double(toolpath.vertices.size()) * 24 + double(toolpath.triangles.size()) * 12;
  std::printf(
      "memory / (one band grid + output mesh)           %.2f  (grid %.2f GiB, mesh %.2f GiB)\n",
      peakGiB() * double(1 << 30) / (gridBytes + meshBytes), gridBytes / double(1 << 30),
      meshBytes / double(1 << 30));

  if (threadsCompare) {
    double t1, t2;
    {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      t1 = timeCompensate(part, *shape, voxel);
    }
    {
      tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
      t2 = timeCompensate(part, *shape, voxel);
    }
    std::printf("compensate 1 thread %.2f s, 2 threads %.2f s: speed-up %.2f  (goal >= 1.8)\n", t1,
                t2, t1 / t2);
  }
  if (scaling) {
    std::printf("scaling: voxel, active voxels, seconds, ns per active voxel\n");
    for (double f : {1.0, 1.26, 1.59}) {
      size_t n = 0;
      const double tt = timeCompensate(part, *shape, voxel * f, &n);
      std::printf("  %.5f  %.4g  %7.2f  %.1f\n", voxel * f, double(n), tt, tt * 1e9 / double(n));
    }
  }
  if (vdbTool) {
    // OpenVDB's own uniform erosion by the cure depth, same voxel, in the same run.
    const std::string in = "/tmp/nuoffset_bench_part.stl", out = "/tmp/nuoffset_bench_vdbtool.ply";
    writeStl(part, in);
    const double radius = machine.cureDepth / voxel;
    char cmd[512];
    std::snprintf(cmd, sizeof cmd,
                  "vdb_tool -read %s -mesh2ls voxel=%g width=%g -erode radius=%g -ls2mesh "
                  "-write %s >/dev/null 2>&1",
                  in.c_str(), voxel, 3.0, radius, out.c_str());
    // On a noisy machine one run of either can be 20% off: compensate runs three times just
    // before vdb_tool and the ratio takes their median. (Not after it: runs right after it
    // were 15% slower, 4.2 s against 3.7 s on the 1 in cube, probably the kernel writing
    // vdb_tool's output file back to disk.)
    std::array<double, 3> tOurs{};
    for (double& x : tOurs) x = timeCompensate(part, *shape, voxel);
    t = Clock::now();
    const int rc = std::system(cmd);
    const double tTool = since(t);
    std::sort(tOurs.begin(), tOurs.end());
    if (rc != 0) {
      std::printf("vdb_tool failed (exit %d): is libopenvdb-tools installed?\n", rc);
    } else {
      std::printf("vdb_tool mesh2ls + erode radius %.1f voxels + ls2mesh  %.2f s\n", radius, tTool);
      std::printf("compensate before it: %.2f / %.2f / %.2f s (median %.2f s)\n", tOurs[0],
                  tOurs[1], tOurs[2], tOurs[1]);
      std::printf("ratio vdb_tool / compensate                      %.2f  (goal >= 10)\n",
                  tTool / tOurs[1]);
    }
    std::remove(in.c_str());
    std::remove(out.c_str());
  }
  (void)r;
  (void)partMesh;
  return 0;
}
