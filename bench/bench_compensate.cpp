// Throughput of the compensation pipeline against OpenVDB's own unavoidable stages, timed in
// one process so that the ratios hold on a noisy machine.
//
//   build/bench/bench_compensate [--size S] [--voxel V] [--threads N]
//
// Default: the 4 x 4 x 1 in cube at the viper-pro-like corner at 0.002 in voxels (the paper's
// case). Prints active voxels, stage times, voxels per second, peak memory and the ratios.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/layers/slice_layers.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/pipeline/simulate.h"
#include "nuoffset/volume/erode.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/voxelize.h"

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

int main(int argc, char** argv) {
  double size = 4, voxel = 0.002;
  int threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--size"))
      size = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--voxel"))
      voxel = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--threads"))
      threads = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: %s [--size S] [--voxel V] [--threads N]\n", argv[0]);
      return 2;
    }
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  threads);
  const MachineProfile machine = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(machine, false);
  // Cube of S x S x 1 in with its far corner at the platform corner (15, 12.5).
  const TriangleMesh part = makeBox({15 - size / 2, 12.5 - size / 2, 0.5}, {size, size, 1});
  const BandWidths band = partBandFor(*shape, part, voxel, 3.0);
  std::printf(
      "case: %.3g x %.3g x 1 in cube at the viper-pro-like corner, voxel %.4g in, band %.1f/%.1f "
      "voxels, %s threads\n",
      size, size, voxel, band.exterior, band.interior,
      threads ? std::to_string(threads).c_str() : "all");

  auto t = Clock::now();
  auto grid = voxelizeMesh(part, voxel, band);
  const double tVox = since(t);
  const double active = double(grid->activeVoxelCount());
  t = Clock::now();
  ErodeOptions eo;
  eo.interiorBand = band.interior;
  ErodeStats st;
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

  // Laser layers: 250 layers over the part's height, cut from the eroded field.
  SliceOptions so;
  so.layerThickness = 1.0 / 250;
  t = Clock::now();
  const std::vector<Layer> layers = sliceLayers(*r.toolpathField, so);
  const double tSlice = since(t);
  size_t points = 0;
  for (const Layer& L : layers)
    for (const Contour& c : L.contours) points += c.points.size();
  r.toolpathField.reset();
  r.part.reset();

  // Forward simulation of the toolpath mesh with the true shape (voxelize + dilate).
  SimulateOptions sim;
  sim.voxelSize = voxel;
  sim.halfWidth = 3;
  sim.extractMesh = false;
  t = Clock::now();
  const SimulateResult p = simulate(r.toolpath, *shape, sim);
  const double tSim = since(t);
  double tSimVox = 0, tDilate = 0;
  for (const auto& st2 : p.timings)
    (st2.stage == "voxelize" ? tSimVox : tDilate) += st2.seconds;

  const double baseline = tVox + tMesh;
  std::printf("active voxels          %.4g\n", active);
  std::printf("meshToLevelSet         %7.2f s  (%.3g voxels/s)\n", tVox, active / tVox);
  std::printf(
      "erosion                %7.2f s  (%.3g voxels/s; %zu exact, %.2f samples each, %zu/%zu "
      "leaves kink-free)\n",
      tErode, active / tErode, st.exact, st.exact ? double(st.samples) / double(st.exact) : 0.0,
      st.smoothLeaves, st.leaves);
  std::printf("volumeToMesh (part)    %7.2f s\n", tMesh);
  std::printf("volumeToMesh (toolpath)%7.2f s  (%zu triangles)\n", tMeshH,
              toolpath.triangles.size());
  std::printf("compensate end to end  %7.2f s\n", tEnd);
  std::printf("slice 250 layers       %7.2f s  (%zu layers, %zu contour points)\n", tSlice,
              layers.size(), points);
  std::printf("simulate (no mesh)     %7.2f s  (voxelize %.2f s with %.0f-voxel exterior band, "
              "dilate %.2f s, %.3g active voxels)\n",
              tSim, tSimVox, p.toolpathBand.exterior, tDilate,
              double(p.toolpathGrid->activeVoxelCount()));
  std::printf("peak memory            %7.2f GiB\n", peakGiB());
  std::printf("ratio erosion / meshToLevelSet                   %.3f  (goal <= 0.5)\n",
              tErode / tVox);
  std::printf("ratio end-to-end / (meshToLevelSet+volumeToMesh) %.3f  (goal <= 1.5)\n",
              tEnd / baseline);
  std::printf("ratio slicing / compensate                       %.3f\n", tSlice / tEnd);
  std::printf("ratio dilation / erosion                         %.3f\n", tDilate / tErode);
  std::printf("ratio simulate / compensate                      %.3f\n", tSim / tEnd);
  (void)r;
  (void)partMesh;
  return 0;
}
