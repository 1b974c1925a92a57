// Where the Hermite normals turn sharply (volume/kernel/feature_voxels): a normals grid of
// flat leaves stored as tiles (as NormalRecorder stores them) beside leaves of their own,
// against a brute-force scan of every voxel pair in a copy with the tiles made voxels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "nuoffset/volume/kernel/feature_voxels.h"
#include "nuoffset/volume/kernel/hermite_cell.h"
#include "nuoffset/volume/level_set.h"

using namespace nuoffset;

namespace {

openvdb::Vec3f unit(double x, double y, double z) {
  const double l = std::sqrt(x * x + y * y + z * z);
  return openvdb::Vec3f(float(x / l), float(y / l), float(z / l));
}

/// Tiles and leaves around the tile at the origin, each kind of contact on either side of
/// it (the leaf scans pair a voxel with the neighbours ahead of it only).
openvdb::Vec3SGrid::Ptr tiledNormals() {
  initializeOpenVdb();
  auto g = openvdb::Vec3SGrid::create(openvdb::Vec3f(0.f));
  auto& tree = g->tree();
  const openvdb::Vec3f a = unit(0, 0, 1);
  const openvdb::Vec3f b = unit(0, std::sin(0.33), std::cos(0.33));  // 19 degrees from a
  tree.addTile(1, openvdb::Coord(0, 0, 0), a, true);
  tree.addTile(1, openvdb::Coord(8, 0, 0), b, true);   // ahead: a tile 19 degrees off
  tree.addTile(1, openvdb::Coord(-8, 0, 0), a, true);  // behind: the same normal
  tree.addTile(1, openvdb::Coord(0, -8, 0), b, true);  // behind: a tile 19 degrees off
  // Ahead in z, a leaf whose voxels turn from a towards b along x; ahead in y, a leaf of a's
  // normal but for one column along y, 12 degrees off.
  auto* up = tree.touchLeaf(openvdb::Coord(0, 0, 8));
  for (openvdb::Index i = 0; i < 512; ++i) {
    const openvdb::Coord c = up->offsetToGlobalCoord(i);
    const double t = 0.05 * c.x();  // up to 0.35 rad
    up->setValueOn(i, unit(0, std::sin(t), std::cos(t)));
  }
  auto* side = tree.touchLeaf(openvdb::Coord(0, 8, 0));
  for (openvdb::Index i = 0; i < 512; ++i) {
    const openvdb::Coord c = side->offsetToGlobalCoord(i);
    side->setValueOn(i, c.x() == 3 && c.z() == 5 ? unit(0.21, 0, 1) : a);
  }
  return g;
}

/// Both voxels of every pair of active voxels @a offsets apart (and the reverse) whose
/// normals' dot product is below kFeatureCos, by visiting every voxel of a copy of
/// @a normals with its tiles made voxels.
openvdb::BoolTree::Ptr bruteKinks(const openvdb::Vec3SGrid& normals,
                                  const std::vector<openvdb::Coord>& offsets) {
  openvdb::Vec3STree dense(normals.tree());
  dense.voxelizeActiveTiles();
  openvdb::BoolTree::Ptr mask(new openvdb::BoolTree(false));
  openvdb::tree::ValueAccessor<const openvdb::Vec3STree> acc(dense);
  for (auto v = dense.cbeginValueOn(); v; ++v)
    for (const openvdb::Coord& d : offsets)
      for (const openvdb::Coord& nb : {v.getCoord() + d, v.getCoord() - d}) {
        openvdb::Vec3f m;
        if (acc.probeValue(nb, m) &&
            openvdb::Vec3d(*v).dot(openvdb::Vec3d(m)) < kernel::kFeatureCos) {
          mask->setValueOn(v.getCoord());
          mask->setValueOn(nb);
        }
      }
  return mask;
}

std::vector<openvdb::Coord> sortedOn(const openvdb::BoolTree& t) {
  std::vector<openvdb::Coord> out;
  for (auto v = t.cbeginValueOn(); v; ++v) {
    if (v.isVoxelValue()) {
      out.push_back(v.getCoord());
      continue;
    }
    openvdb::CoordBBox box;
    v.getBoundingBox(box);
    for (auto c = box.begin(); c; ++c) out.push_back(*c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(FeatureVoxels, TilesMeetTheirNeighboursOnEverySide) {
  const openvdb::Vec3SGrid::Ptr normals = tiledNormals();
  const std::vector<openvdb::Coord> faces{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<openvdb::Coord> found = sortedOn(*kernel::featureVoxels(*normals));
  const std::vector<openvdb::Coord> truth = sortedOn(*bruteKinks(*normals, faces));
  // The tile-to-tile faces ahead (x = 7 | 8) and behind (y = -1 | 0), 128 voxels each, the
  // tile's top layer under the leaf that turns (z = 7 | 8 where x >= 3, beyond 8 degrees)
  // and the column beside the tile (y = 7 | 8).
  ASSERT_GT(truth.size(), 2u * 128 + 80);
  EXPECT_EQ(found, truth);
}

TEST(FeatureVoxels, KinkedVoxelsHoldACornerOfEverySharpFeatureCell) {
  const openvdb::Vec3SGrid::Ptr normals = tiledNormals();
  std::vector<openvdb::Coord> all;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k)
        if (i || j || k) all.emplace_back(i, j, k);
  const openvdb::BoolTree::Ptr kinks = kernel::kinkedVoxels(*normals);
  EXPECT_EQ(sortedOn(*kinks), sortedOn(*bruteKinks(*normals, all)));
  // cellMayBeFeature's contract, cell by cell, against HermiteCell::feature() on a field
  // active wherever there are normals.
  auto phi = openvdb::FloatGrid::create(1.f);
  phi->tree().topologyUnion(normals->tree());
  phi->tree().voxelizeActiveTiles();
  const openvdb::FloatGrid::ConstAccessor pa = phi->getConstAccessor();
  const openvdb::Vec3SGrid::ConstAccessor na = normals->getConstAccessor();
  openvdb::tree::ValueAccessor<const openvdb::BoolTree> ka(*kinks);
  size_t featureCells = 0;
  for (auto c = openvdb::CoordBBox(openvdb::Coord(-9), openvdb::Coord(16)).begin(); c; ++c) {
    kernel::HermiteCell cell;
    if (!cell.gather(pa, na, *c, 1.0) || !cell.feature()) continue;
    ++featureCells;
    EXPECT_TRUE(kernel::cellMayBeFeature(ka, *c)) << "cell " << *c;
  }
  EXPECT_GT(featureCells, 2u * 64);  // across both tile-to-tile faces at least
}
