// compensate() in tiles (compensate_tiles.cpp) against one tile and the whole-part run: the
// same triangles and the same toolpath field bit for bit, a closed outward mesh, the same
// offsets; tiles chosen from the memory budget; a clear refusal when no tile fits.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "helpers/toolpath_stats.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/pipeline/memory_estimate.h"

using namespace nuoffset;

namespace {

const MachineProfile& viperPro() {
  static const MachineProfile p = loadMachineProfile("viper-pro-like");
  return p;
}

/// A frame with a hole, near a platform corner (the beam is tilted most there).
TriangleMesh cornerFrame() {
  return makeFrame({-13.2, -10.6, 0.15}, {0.7, 0.55, 0.3}, 0.25);
}

CompensateResult run(const TriangleMesh& part, double tileSize, size_t budget = 0,
                     bool tileWhenNeeded = false) {
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.voxelSize = 0.004;
  o.keepGrids = false;
  o.keepToolpathField = true;
  o.tileSize = tileSize;
  o.memoryBudget = budget;
  o.tileWhenNeeded = tileWhenNeeded;
  return compensate(part, *shape, o);
}

/// The mesh's triangles as coordinate triples, each rotated to start at its smallest vertex
/// (orientation kept), sorted: equal for two meshes of the same triangles in any order.
std::vector<std::array<double, 9>> canonicalTriangles(const TriangleMesh& m) {
  auto less = [](const Vec3& a, const Vec3& b) {
    return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z < b.z;
  };
  std::vector<std::array<double, 9>> out;
  for (const auto& t : m.triangles) {
    std::array<Vec3, 3> v{m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]};
    while (less(v[1], v[0]) || less(v[2], v[0])) std::rotate(v.begin(), v.begin() + 1, v.end());
    out.push_back({v[0].x, v[0].y, v[0].z, v[1].x, v[1].y, v[1].z, v[2].x, v[2].y, v[2].z});
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Voxels (of either grid's leaves) whose value or state differ.
size_t differingVoxels(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
  size_t n = 0;
  auto check = [&](const openvdb::FloatGrid& x, const openvdb::FloatGrid& y) {
    auto acc = y.getConstAccessor();
    for (auto leaf = x.tree().cbeginLeaf(); leaf; ++leaf)
      for (openvdb::Index i = 0; i < openvdb::FloatTree::LeafNodeType::SIZE; ++i) {
        const openvdb::Coord c = leaf->offsetToGlobalCoord(i);
        if (leaf->getValue(i) != acc.getValue(c) || leaf->isValueOn(i) != acc.isValueOn(c)) ++n;
      }
  };
  check(a, b);
  check(b, a);
  return n;
}

}  // namespace

TEST(CompensateTiles, TilesGiveTheOneTileTrianglesAndField) {
  const TriangleMesh part = cornerFrame();
  const CompensateResult one = run(part, 100);
  const CompensateResult tiled = run(part, 0.2);  // 50 voxels, rounded up to 56
  EXPECT_EQ(one.tiles, 1u);
  EXPECT_GE(tiled.tiles, 9u);
  EXPECT_EQ(tiled.tileVoxels, 56);
  ASSERT_FALSE(tiled.toolpath.triangles.empty());
  EXPECT_EQ(tiled.toolpath.triangles.size(), one.toolpath.triangles.size());
  EXPECT_TRUE(canonicalTriangles(tiled.toolpath) == canonicalTriangles(one.toolpath))
      << "the tiles' triangles are not the one tile's";
  EXPECT_EQ(checks::watertightOutward(tiled.toolpath), "");
  EXPECT_EQ(tiled.partActiveVoxels, one.partActiveVoxels);
  EXPECT_EQ(tiled.toolpathActiveVoxels, one.toolpathActiveVoxels);
  ASSERT_TRUE(tiled.toolpathField && one.toolpathField);
  EXPECT_EQ(differingVoxels(*tiled.toolpathField, *one.toolpathField), 0u);
  std::printf("%zu tiles of %d voxels (halo %d): %zu triangles, the same as one tile's\n",
              tiled.tiles, tiled.tileVoxels, tiled.tileHaloVoxels, tiled.toolpath.triangles.size());
}

TEST(CompensateTiles, AsCloseToTheExactToolpathAsTheWholePartRun) {
  // The whole-part run voxelizes with meshToVolume, the tiles with voxelizeRegion (exact
  // distances): against the exact erosion of a rotated box at a corner, the tiles' toolpath
  // is as close as the whole run's, and the two volumes agree.
  const oracle::Box box{{-13.1, -10.4, 0.2}, {0.5, 0.4, 0.4}, 17};
  const TriangleMesh part = makeBox(box.centre, box.size, box.rotateDegrees);
  const CompensateResult whole = run(part, 0);
  const CompensateResult tiled = run(part, 0.2);
  EXPECT_EQ(whole.tiles, 0u);
  EXPECT_GE(tiled.tiles, 9u);
  EXPECT_EQ(checks::watertightOutward(tiled.toolpath), "");
  auto errors = [&](const TriangleMesh& m) {
    return checks::toolpathErrors(
        m, 0.004, [&](const Vec3& v) { return oracle::boxToolpath(oracle::viperPro(), box, v); },
        [](const Vec3&) { return true; });
  };
  const checks::ErrorStats ew = errors(whole.toolpath), et = errors(tiled.toolpath);
  const double vw = whole.toolpath.signedVolume(), vt = tiled.toolpath.signedVolume();
  std::printf(
      "against the exact erosion (voxels): whole rms %.4f max %.4f, tiles rms %.4f max "
      "%.4f; volume %.2e relative apart\n",
      ew.faceRms, ew.allMax, et.faceRms, et.allMax, std::fabs(vt - vw) / vw);
  EXPECT_LE(et.faceRms, ew.faceRms + 0.005);
  // Vertices at edges: the plain mesher bevels them by up to about 0.42 voxel (issue 15).
  EXPECT_LE(et.allMax, 0.45);
  EXPECT_LT(std::fabs(vt - vw) / vw, 1e-4);
}

TEST(CompensateTiles, TilesItselfWhenThePartDoesNotFitTheBudget) {
  const TriangleMesh part = cornerFrame();
  CompensateOptions wholeRun;
  wholeRun.voxelSize = 0.004;
  const size_t whole = estimateCompensateBytes(part, *makeCureShape(viperPro(), false), wholeRun);
  // The mesh (held whole) and 80% of the rest: the whole part does not fit, a tile does.
  const size_t mesh = estimateMeshBytes(part, 0.004);
  const size_t budget = mesh + (whole - mesh) / 10 * 8;
  // Refused without tiling, tiled with it.
  EXPECT_THROW(run(part, 0, budget, false), ResourceLimit);
  const CompensateResult tiled = run(part, 0, budget, true);
  EXPECT_GT(tiled.tiles, 1u);
  EXPECT_LE(tiled.estimatedPeakBytes, budget);
  EXPECT_TRUE(canonicalTriangles(tiled.toolpath) == canonicalTriangles(run(part, 100).toolpath));
}

TEST(CompensateTiles, RefusesWhenNotEvenOneTileFits) {
  try {
    run(cornerFrame(), 0, 1 << 20, true);
    FAIL() << "a 1 MiB budget was accepted";
  } catch (const ResourceLimit& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("tile of 64 voxels"), std::string::npos) << m;
    EXPECT_NE(m.find("held whole: the toolpath mesh"), std::string::npos) << m;
    EXPECT_NE(m.find("--memory-budget"), std::string::npos) << m;
  }
}
