// Stress test of the toolpath and predicted meshes' validity (issue 15): every shared part x
// voxel sizes x platform positions x rotations, each toolpath written as a slicer reads it
// (writeValidStl: rounded to float, repaired, checked) and its predicted part (simulate) too.
// Prints one line per run with the defects before the repair and in the file, and a total.
//
//   build/bench/bench_mesh_validity [--models DIR] [--size IN] [--voxels V1,V2,...]
//       [--parts NAME,...] [--no-sharp-features] [--max-deviation VOXELS] [--no-predicted]
//       [--sample]
//
// The meshes are compensate's defaults: sharp features, and the bound a tenth of a voxel
// (kDefaultMaxDeviationVoxels); --no-sharp-features and --max-deviation 0 (adaptivity 0, no
// bound) give the mesher's plain mesh. --sharp-features is accepted (the default).
//
// Default: ../shared/models/parts, each part scaled to 2 in, voxels 0.004,0.005,0.006 in, at
// the platform centre, the +x+y corner, the -x edge and the -y edge of viper-pro-like, turned
// 0 and 30 degrees (24 runs a part). --sample (CTest's run) takes one of the 24 per part, the
// n-th part the (5 n mod 24)-th, so that 16 parts meet every voxel, position and rotation.
// Exit 1 if any written mesh has a defect (the writer refuses it) or a run fails; 77 (CTest's
// skip) when the models are absent.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/write_stl.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/pipeline/simulate.h"

using namespace nuoffset;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

/// Write @a mesh as a slicer gets it and count what is left. \return whether it is valid.
bool check(const TriangleMesh& mesh, const std::string& path, double voxel, const char* what,
           const std::string& label, size_t& selfIntersections) {
  try {
    const MeshRepair r = writeValidStl(mesh, path, 1.0, "bench", kSheetSeparationVoxels * voxel,
                                       /*countSelfIntersections=*/true);
    selfIntersections += r.after.selfIntersections;
    std::printf("%-60s %-9s %9zu triangles; before: %s; written: %s\n", label.c_str(), what,
                mesh.triangles.size(), r.before.describe().c_str(), r.after.describe().c_str());
    return !r.after.any();
  } catch (const std::exception& e) {
    std::printf("%-60s %-9s REFUSED: %s\n", label.c_str(), what, e.what());
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string models = "../shared/models/parts";
  if (!fs::is_directory(models)) models = "../../shared/models/parts";
  double size = 2.0, maxDeviationVoxels = kDefaultMaxDeviationVoxels;
  std::vector<std::string> voxels{"0.004", "0.005", "0.006"}, only;
  bool sharp = true, predicted = true, sample = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (a == "--models")
      models = next();
    else if (a == "--size")
      size = std::atof(next().c_str());
    else if (a == "--voxels")
      voxels = split(next());
    else if (a == "--parts")
      only = split(next());
    else if (a == "--sharp-features")
      sharp = true;
    else if (a == "--no-sharp-features")
      sharp = false;
    else if (a == "--max-deviation")
      maxDeviationVoxels = std::atof(next().c_str());
    else if (a == "--no-predicted")
      predicted = false;
    else if (a == "--sample")
      sample = true;
    else {
      std::fprintf(stderr, "bench_mesh_validity: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (!fs::is_directory(models)) {
    std::printf("bench_mesh_validity: %s is absent; skipped\n", models.c_str());
    return 77;
  }
  const MachineProfile machine = loadMachineProfile("viper-pro-like");
  auto shape = makeCureShape(machine, false);
  const fs::path scratch =
      fs::temp_directory_path() / ("bench_mesh_validity." + std::to_string(getpid()));
  fs::create_directories(scratch);
  struct Spot {
    const char* name;
    double x, y;
  };
  const Spot spots[] = {
      {"centre", 0, 0}, {"corner", 13, 10.5}, {"-x edge", -13, 0}, {"-y edge", 0, -10.5}};
  std::vector<fs::path> parts;
  for (const auto& e : fs::directory_iterator(models))
    if (e.path().extension() == ".stl") parts.push_back(e.path());
  std::sort(parts.begin(), parts.end());
  size_t runs = 0, invalid = 0, selfIntersections = 0;
  const auto start = std::chrono::steady_clock::now();
  const double rotations[] = {0.0, 30.0};
  const size_t combos = voxels.size() * std::size(spots) * std::size(rotations);
  for (size_t n = 0; n < parts.size(); ++n) {
    const fs::path& file = parts[n];
    if (!only.empty() && std::find(only.begin(), only.end(), file.stem().string()) == only.end())
      continue;
    TriangleMesh mesh = readMesh(file.string());
    const Vec3 ext = mesh.bounds().size();
    mesh.scale(size / std::max({ext.x, ext.y, ext.z}));
    for (size_t k = 0; k < combos; ++k) {
      if (sample && k != 5 * n % combos) continue;
      const std::string& v = voxels[k % voxels.size()];
      const Spot& s = spots[k / voxels.size() % std::size(spots)];
      const double rot = rotations[k / (voxels.size() * std::size(spots))];
      Placement p;
      p.rotateDegrees = rot;
      p.at = std::array<double, 2>{s.x, s.y};
      const TriangleMesh part = placeOnPlatform(mesh, Unit::Inch, p, machine, file.string());
      CompensateOptions o;
      o.voxelSize = std::atof(v.c_str());
      o.keepGrids = false;
      o.sharpFeatures = sharp;
      o.maxDeviation = maxDeviationVoxels * o.voxelSize;
      o.extraExteriorBand = 0;
      char label[256];
      std::snprintf(label, sizeof label, "%s voxel %s %s rot %g", file.stem().c_str(), v.c_str(),
                    s.name, rot);
      try {
        const CompensateResult r = compensate(part, *shape, o);
        ++runs;
        invalid += !check(r.toolpath, (scratch / "toolpath.stl").string(), o.voxelSize, "toolpath",
                          label, selfIntersections);
        if (predicted) {
          SimulateOptions so;
          so.voxelSize = o.voxelSize;
          so.sharpFeatures = sharp;
          const SimulateResult sim = simulate(r.toolpath, *shape, so);
          ++runs;
          invalid += !check(sim.predicted, (scratch / "predicted.stl").string(), o.voxelSize,
                            "predicted", label, selfIntersections);
        }
      } catch (const std::exception& e) {
        std::printf("%-60s FAILED: %s\n", label, e.what());
        ++runs, ++invalid;
      }
      std::fflush(stdout);
    }
  }
  fs::remove_all(scratch);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "bench_mesh_validity: %zu meshes, %zu refused or failed, %zu self-intersecting triangle "
      "pairs written in all; %.0f s\n",
      runs, invalid, selfIntersections, seconds);
  return invalid ? 1 : 0;
}
