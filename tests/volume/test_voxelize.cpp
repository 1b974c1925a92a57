// voxelizeMesh against OpenVDB's own meshToVolume: it runs meshToVolume without its
// renormalization and trimming and does those two steps itself (faster), so every active
// voxel, every value and every tile must be the same, bit for bit.
#include <gtest/gtest.h>

#include <openvdb/tools/MeshToVolume.h>

#include <cstdio>
#include <string>

#include "helpers/mesh_checks.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/read_mesh.h"
#include "nuoffset/volume/voxelize.h"

using namespace nuoffset;

namespace {

/// Compare voxelizeMesh with meshToVolume (all default steps); "" when identical.
std::string compareWithMeshToVolume(const TriangleMesh& mesh, double dx, const BandWidths& band) {
  initializeOpenVdb();
  const auto xform = openvdb::math::Transform::createLinearTransform(dx);
  openvdb::util::NullInterrupter none;
  const IndexSpaceMesh adapter{mesh, 1.0 / dx};
  const openvdb::FloatGrid::Ptr ref = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
      none, adapter, *xform, float(band.exterior), float(band.interior), 0);
  const openvdb::FloatGrid::Ptr ours = voxelizeMesh(mesh, dx, band);
  if (ref->activeVoxelCount() != ours->activeVoxelCount())
    return "active voxels " + std::to_string(ours->activeVoxelCount()) + " against " +
           std::to_string(ref->activeVoxelCount());
  if (ref->background() != ours->background()) return "backgrounds differ";
  auto acc = ours->getConstAccessor();
  size_t differ = 0;
  for (auto it = ref->cbeginValueAll(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    if (acc.isValueOn(c) != it.isValueOn() || acc.getValue(c) != *it) ++differ;
  }
  std::printf("%zu active voxels, %zu values or states differ\n", size_t(ref->activeVoxelCount()),
              differ);
  return differ ? std::to_string(differ) + " voxels or tiles differ" : "";
}

}  // namespace

TEST(VoxelizeMesh, EqualsMeshToVolumeForABoxWithATrimmedBand) {
  // An exterior band under 4 voxels: meshToVolume trims the band after renormalizing.
  EXPECT_EQ(
      compareWithMeshToVolume(makeBox({14.3, 11.8, 0.4}, {0.6, 0.5, 0.4}, 17), 0.004, {3, 10}), "");
}

TEST(VoxelizeMesh, EqualsMeshToVolumeForAFrameAndASphere) {
  EXPECT_EQ(compareWithMeshToVolume(makeFrame({2, -3, 0.3}, {0.8, 0.6, 0.3}, 0.3), 0.004, {4, 12}),
            "");
  EXPECT_EQ(compareWithMeshToVolume(makeSphere({-5, 4, 0.5}, 0.4, 4), 0.004, {3, 9}), "");
}

TEST(VoxelizeMesh, EqualsMeshToVolumeForTheArmadillo) {
  // Organic: here renormalization mends distances the band expansion took from a wrong
  // triangle (up to 1.3 voxels), so the step is really exercised.
  const std::string models = checks::sharedModels();
  if (models.empty()) GTEST_SKIP() << "../shared/models is absent; the armadillo is not tested";
  TriangleMesh m = readMesh(models + "/parts/armadillo_100k.stl");
  const Box3 b = m.bounds();
  m.scale(1.5 / (b.max.z - b.min.z));
  const MachineProfile machine = loadMachineProfile("viper-pro-like");
  Placement pl;
  pl.at = std::array<double, 2>{10, 8};
  m = placeOnPlatform(std::move(m), machine.unit, pl, machine, "armadillo");
  EXPECT_EQ(compareWithMeshToVolume(m, 0.006, {3, 10}), "");
}
