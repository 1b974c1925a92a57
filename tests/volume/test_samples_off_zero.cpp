// SamplesOffZero: the predicted part's mesher never sees a sample within its floor of zero.
#include "nuoffset/volume/samples_off_zero.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "helpers/grid_checks.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/volume/extract.h"

using namespace nuoffset;

TEST(SamplesOffZero, PushesSamplesNearerThanTheFloorOutBySignAndPutsThemBack) {
  initializeOpenVdb();
  const double voxel = 0.01, floor = kSampleFloorVoxels * voxel;
  auto grid = openvdb::FloatGrid::create(float(3 * voxel));
  auto acc = grid->getAccessor();
  const float f = float(floor);
  // (value before, value while it lives) for active samples 0..8 along x.
  const float before[] = {
      -0.5f * float(voxel),   -f, std::nextafter(-f, 0.f), -1e-9f, -0.0f, 0.0f, 1e-9f,
      std::nextafter(f, 0.f), f};
  const float during[] = {-0.5f * float(voxel), -f, -f, -f, f, f, f, f, f};
  for (int i = 0; i < 9; ++i) acc.setValue(openvdb::Coord(i, 0, 0), before[i]);
  acc.setValueOff(openvdb::Coord(0, 1, 0), 0.0f);  // inactive: untouched
  const openvdb::FloatGrid::Ptr copy = grid->deepCopy();
  ASSERT_GT(copy->tree().leafCount(), 0u);  // the comparisons below are not vacuous
  {
    const SamplesOffZero offZero(*grid, floor);
    EXPECT_EQ(offZero.count(), 6u);
    for (int i = 0; i < 9; ++i)
      EXPECT_EQ(checks::floatBits(acc.getValue(openvdb::Coord(i, 0, 0))),
                checks::floatBits(during[i]))
          << i;
    EXPECT_EQ(checks::floatBits(acc.getValue(openvdb::Coord(0, 1, 0))), checks::floatBits(0.0f));
    EXPECT_FALSE(acc.isValueOn(openvdb::Coord(0, 1, 0)));
  }
  acc.clear();
  EXPECT_EQ(grid->tree().leafCount(), copy->tree().leafCount());
  EXPECT_EQ(checks::differingVoxels(*grid, *copy), 0u);
  {
    const SamplesOffZero none(*grid, 0.0);
    EXPECT_EQ(none.count(), 0u);
  }
  EXPECT_EQ(grid->tree().leafCount(), copy->tree().leafCount());
  EXPECT_EQ(checks::differingVoxels(*grid, *copy), 0u);
}

TEST(SamplesOffZero, AThinnerThanVoxelPlateMeshesAsSheetsAFloatFileKeepsApart) {
  // A plate 2e-5 voxel thick on the sample plane y = 0, 10.6 x 10.6 voxels in x and z, at
  // x = 12 in (float ulp there ~1e-6 in): the samples on y = 0 are -1e-5 voxel, their
  // neighbours +1 voxel. As the predicted part of a wall thinner than the voxels.
  initializeOpenVdb();
  const double voxel = 0.006, half = 1e-5 * voxel, a = 5.3 * voxel;
  const double cx = 2000 * voxel, cz = 83 * voxel;  // 12 and 0.498 in, on samples
  auto grid = openvdb::FloatGrid::create(float(3 * voxel));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto acc = grid->getAccessor();
  const int ci = int(std::lround(cx / voxel)), ck = int(std::lround(cz / voxel));
  for (int i = ci - 10; i <= ci + 10; ++i)
    for (int j = -4; j <= 4; ++j)
      for (int k = ck - 10; k <= ck + 10; ++k) {
        const double d = std::max({std::fabs(j * voxel) - half, std::fabs(i * voxel - cx) - a,
                                   std::fabs(k * voxel - cz) - a});
        if (std::fabs(d) < 3 * voxel) acc.setValue(openvdb::Coord(i, j, k), float(d));
      }
  const openvdb::FloatGrid::Ptr copy = grid->deepCopy();
  ASSERT_GT(copy->tree().leafCount(), 0u);  // the comparisons below are not vacuous

  // Without the floor, the two faces of the plate are a float apart: as written they cross.
  const TriangleMesh plain = extractSurface(*grid);
  const MeshDefects asWritten = findDefects(roundedAsWritten(plain, 1.0), true);
  EXPECT_GT(asWritten.selfIntersections, 0u) << asWritten.describe();

  TriangleMesh mesh;
  {
    const SamplesOffZero offZero(*grid, kSampleFloorVoxels * voxel);
    EXPECT_EQ(offZero.count(), 11u * 11u);  // the plate's samples on y = 0, no other
    mesh = extractSurface(*grid);
  }
  EXPECT_EQ(grid->tree().leafCount(), copy->tree().leafCount());
  EXPECT_EQ(checks::differingVoxels(*grid, *copy), 0u);
  const MeshDefects d = findDefects(roundedAsWritten(mesh, 1.0), true);
  EXPECT_FALSE(d.any()) << d.describe();
  // Each face moved out to the floor, no farther: about 0.01 voxel from y = 0.
  size_t onFaces = 0;
  for (const Vec3& v : mesh.vertices) {
    if (std::fabs(v.x - cx) > a - voxel || std::fabs(v.z - cz) > a - voxel) continue;
    ++onFaces;
    EXPECT_GT(std::fabs(v.y), 0.009 * voxel);
    EXPECT_LT(std::fabs(v.y), 0.0101 * voxel);
  }
  EXPECT_GT(onFaces, 100u);
}
