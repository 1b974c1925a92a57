// compensate() in tiles (compensate_tiles.cpp) against one tile and the whole-part run: the
// same triangles and the same toolpath field bit for bit, a closed outward mesh, the same
// offsets; tiles chosen from the memory budget; a clear refusal when no tile fits.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "helpers/grid_checks.h"
#include "helpers/layer_checks.h"
#include "helpers/mesh_checks.h"
#include "helpers/oracle.h"
#include "helpers/toolpath_stats.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/slice_layers.h"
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

/// The tests' options: 0.004 in voxels, the toolpath field kept, tiles of @a tileSize.
CompensateOptions tileOptions(double tileSize, size_t budget = 0, bool tileWhenNeeded = false,
                              bool sharpFeatures = false, double maxDeviation = 0) {
  CompensateOptions o;
  o.sharpFeatures = sharpFeatures;
  o.maxDeviation = maxDeviation;
  o.measureDeviation = sharpFeatures;  // the sharp-feature samples are compared
  o.voxelSize = 0.004;
  o.keepGrids = false;
  o.keepToolpathField = true;
  o.tileSize = tileSize;
  o.memoryBudget = budget;
  o.tileWhenNeeded = tileWhenNeeded;
  return o;
}

CompensateResult run(const TriangleMesh& part, double tileSize, size_t budget = 0,
                     bool tileWhenNeeded = false, bool sharpFeatures = false,
                     double maxDeviation = 0) {
  return compensate(part, *makeCureShape(viperPro(), false),
                    tileOptions(tileSize, budget, tileWhenNeeded, sharpFeatures, maxDeviation));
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
  EXPECT_EQ(checks::differingVoxels(*tiled.toolpathField, *one.toolpathField), 0u);
  std::printf("%zu tiles of %d voxels (halo %d): %zu triangles, the same as one tile's\n",
              tiled.tiles, tiled.tileVoxels, tiled.tileHaloVoxels, tiled.toolpath.triangles.size());
}

TEST(CompensateTiles, TilesWithSharpFeaturesMeshTheirSeamStripsPlain) {
  // A seam's vertices must be bit-identical in both tiles and stay where they are, so the
  // strips around seams (the owner's reach and a voxel) get no quadratic-error vertices:
  // there the mesh is the plain one, the same vertices as without sharp features. Away from
  // the seams it is the one tile's, triangle for triangle. With a bound, cells near seams
  // stay unmerged, so the tiled mesh has more triangles than the one tile's, but the same
  // solid and the same bound.
  const double h = 0.004;
  const TriangleMesh parts[] = {cornerFrame(), makeBox({13.1, 10.4, 0.2}, {0.6, 0.5, 0.4}, 17)};
  for (const TriangleMesh& part : parts) {
    const CompensateResult one = run(part, 100, 0, false, true);
    // The tiled run, and where its seams are (world x and y of every tile's lower edge but
    // the first).
    auto shape = makeCureShape(viperPro(), false);
    CompensateOptions o = tileOptions(0.2, 0, false, true);
    std::set<double> xs, ys;
    o.onTile = [&](const TileOutput& t) {
      xs.insert(t.cells.min().x() * h);
      ys.insert(t.cells.min().y() * h);
    };
    const CompensateResult tiled = compensate(part, *shape, o);
    o.sharpFeatures = false;
    const CompensateResult plain = compensate(part, *shape, o);
    xs.erase(xs.begin());
    ys.erase(ys.begin());
    ASSERT_FALSE(xs.empty() || ys.empty());
    auto seamDistance = [&](const Vec3& v) {  // voxels
      double d = HUGE_VAL;
      for (double x : xs) d = std::min(d, std::fabs(v.x - x) / h);
      for (double y : ys) d = std::min(d, std::fabs(v.y - y) / h);
      return d;
    };
    EXPECT_EQ(one.tiles, 1u);
    EXPECT_GE(tiled.tiles, 9u);
    EXPECT_EQ(checks::watertightOutward(tiled.toolpath), "");
    EXPECT_EQ(tiled.mesh.crossingPairsLeft, 0u);
    EXPECT_EQ(tiled.toolpath.triangles.size(), one.toolpath.triangles.size());
    EXPECT_GT(one.mesh.sharpVertices, 1000u);
    EXPECT_LT(tiled.mesh.sharpVertices, one.mesh.sharpVertices);
    EXPECT_GT(tiled.mesh.sharpVertices, one.mesh.sharpVertices / 3);
    // Within 3.5 voxels of a seam (the strip is 5; a vertex moves at most within its cell):
    // the plain run's vertices.
    std::set<std::array<double, 3>> plainVertices;
    for (const Vec3& v : plain.toolpath.vertices) plainVertices.insert({v.x, v.y, v.z});
    size_t inStrips = 0, notPlain = 0;
    for (const Vec3& v : tiled.toolpath.vertices) {
      if (seamDistance(v) > 3.5) continue;
      ++inStrips;
      notPlain += !plainVertices.count({v.x, v.y, v.z});
    }
    EXPECT_GT(inStrips, 1000u);
    EXPECT_EQ(notPlain, 0u) << "of " << inStrips << " vertices near seams";
    // Farther than 8 voxels from every seam (the strip, a cell and the untangling's two
    // rings): the one tile's triangles.
    const auto oneTriangles = canonicalTriangles(one.toolpath);
    TriangleMesh far;
    far.vertices = tiled.toolpath.vertices;
    for (const auto& t : tiled.toolpath.triangles)
      if (std::min({seamDistance(tiled.toolpath.vertices[t[0]]),
                    seamDistance(tiled.toolpath.vertices[t[1]]),
                    seamDistance(tiled.toolpath.vertices[t[2]])}) > 8)
        far.triangles.push_back(t);
    size_t missing = 0;
    for (const auto& t : canonicalTriangles(far))
      missing += !std::binary_search(oneTriangles.begin(), oneTriangles.end(), t);
    EXPECT_GT(far.triangles.size(), tiled.toolpath.triangles.size() / 4);
    EXPECT_EQ(missing, 0u) << "of " << far.triangles.size() << " triangles away from seams";
    // The strips' bevels cost a little volume (toolpath volume is positive).
    EXPECT_NEAR(tiled.toolpath.signedVolume(), one.toolpath.signedVolume(),
                5e-4 * one.toolpath.signedVolume());

    const double bound = 0.1 * h;
    const CompensateResult oneBounded = run(part, 100, 0, false, true, bound);
    const CompensateResult tiledBounded = run(part, 0.2, 0, false, true, bound);
    EXPECT_EQ(checks::watertightOutward(tiledBounded.toolpath), "");
    EXPECT_EQ(tiledBounded.mesh.crossingPairsLeft, 0u);
    EXPECT_LT(tiledBounded.toolpath.triangles.size(), tiled.toolpath.triangles.size() / 3);
    // The bound keeps the solid: the tiles' with their plain strips, and the one tile's.
    // (The simplification cuts convex vertices a little: 4 to 5e-5 of the volume here,
    // a mean of under 0.001 voxel over the surface.)
    EXPECT_NEAR(tiledBounded.toolpath.signedVolume(), tiled.toolpath.signedVolume(),
                1e-4 * tiled.toolpath.signedVolume());
    EXPECT_NEAR(oneBounded.toolpath.signedVolume(), one.toolpath.signedVolume(),
                1e-4 * one.toolpath.signedVolume());
    // Each tile simplified its owned triangles, seams kept (the mesh is closed above).
    EXPECT_TRUE(tiledBounded.mesh.simplification.kept);
    EXPECT_TRUE(oneBounded.mesh.simplification.kept);
    EXPECT_LT(tiledBounded.toolpath.triangles.size(),
              tiledBounded.mesh.simplification.trianglesBefore / 4);
    ASSERT_TRUE(tiledBounded.deviation && oneBounded.deviation);
    EXPECT_LE(tiledBounded.deviation->max, std::max(oneBounded.deviation->max, bound) * 1.01);
    std::printf(
        "%zu tiles, %zu triangles (the one tile's count), %zu sharp vertices (one tile %zu), "
        "%zu vertices near seams all plain, %zu triangles away from seams all the one tile's, "
        "volume %.3g relative to the one tile's; with the bound %zu triangles (one tile %zu), "
        "measured max %.3f voxel (one tile %.3f)\n",
        tiled.tiles, tiled.toolpath.triangles.size(), tiled.mesh.sharpVertices,
        one.mesh.sharpVertices, inStrips, far.triangles.size(),
        tiled.toolpath.signedVolume() / one.toolpath.signedVolume() - 1,
        tiledBounded.toolpath.triangles.size(), oneBounded.toolpath.triangles.size(),
        tiledBounded.deviation->max / h, oneBounded.deviation->max / h);
  }
}

/// Process 0's mailbox of a TileExchange between threads: what the others sent, by tile.
class Mailbox {
 public:
  void put(size_t k, const std::string& bytes) {
    std::lock_guard<std::mutex> lock(m_);
    box_[k] = bytes;
    cv_.notify_all();
  }
  std::string take(size_t k) {
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [&] { return box_.count(k) != 0; });
    std::string b = std::move(box_[k]);
    box_.erase(k);
    return b;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::map<size_t, std::string> box_;
};

TEST(CompensateTiles, TilesSharedByThreeProcessesGiveTheOneProcessResult) {
  // Three callers of compensate() on threads, joined by a TileExchange: process 0's result
  // (mesh, counters, every assembled grid, the onTile calls) is the one-process run's.
  const TriangleMesh part = cornerFrame();
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.voxelSize = 0.004;
  o.keepGrids = true;
  o.keepToolpathField = true;
  o.measureDeviation = true;
  o.tileSize = 0.2;
  std::vector<size_t> seen;  // onTile calls: owned triangles of each
  CompensateOptions alone = o;
  alone.onTile = [&](const TileOutput& t) { seen.push_back(t.owned.triangles.size()); };
  const CompensateResult want = compensate(part, *shape, alone);
  const std::vector<size_t> wantSeen = seen;
  seen.clear();

  Mailbox mail;
  std::vector<TileExchange> x(3);
  std::vector<CompensateResult> got(3);
  std::vector<size_t> sent(3, 0);
  std::vector<std::thread> threads;
  for (int p = 0; p < 3; ++p) {
    x[size_t(p)].processes = 3;
    x[size_t(p)].self = p;
    x[size_t(p)].send = [&, p](size_t k, const std::string& bytes) {
      EXPECT_EQ(int(k % 3), p);
      ++sent[size_t(p)];
      mail.put(k, bytes);
    };
    x[size_t(p)].receive = [&](size_t k, int from) {
      EXPECT_EQ(size_t(from), k % 3);
      return mail.take(k);
    };
  }
  for (int p = 0; p < 3; ++p)
    threads.emplace_back([&, p] {
      CompensateOptions mine = alone;
      mine.tileExchange = &x[size_t(p)];
      got[size_t(p)] = compensate(part, *shape, mine);
    });
  for (auto& t : threads) t.join();
  const CompensateResult& r = got[0];
  EXPECT_GT(sent[1], 2u);
  EXPECT_GT(sent[2], 2u);
  EXPECT_EQ(sent[0], 0u);
  EXPECT_EQ(seen, wantSeen) << "onTile is called on process 0 only, once per tile, in order";
  EXPECT_EQ(r.tiles, want.tiles);
  EXPECT_EQ(got[1].tiles, 0u);
  EXPECT_TRUE(got[1].toolpath.triangles.empty());
  EXPECT_EQ(r.toolpath.triangles, want.toolpath.triangles);
  ASSERT_EQ(r.toolpath.vertices.size(), want.toolpath.vertices.size());
  size_t moved = 0;
  for (size_t i = 0; i < r.toolpath.vertices.size(); ++i) {
    const Vec3 &a = r.toolpath.vertices[i], &b = want.toolpath.vertices[i];
    moved += a.x != b.x || a.y != b.y || a.z != b.z;
  }
  EXPECT_EQ(moved, 0u);
  EXPECT_EQ(r.partActiveVoxels, want.partActiveVoxels);
  EXPECT_EQ(r.toolpathActiveVoxels, want.toolpathActiveVoxels);
  EXPECT_EQ(r.erode.exact, want.erode.exact);
  ASSERT_TRUE(r.deviation && want.deviation);
  EXPECT_EQ(r.deviation->max, want.deviation->max);
  EXPECT_EQ(r.deviation->rms, want.deviation->rms);
  for (const auto& [a, b] :
       {std::pair{r.part, want.part}, std::pair{r.compensation, want.compensation},
        std::pair{r.toolpathField, want.toolpathField},
        std::pair{r.toolpathGrid, want.toolpathGrid}}) {
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->getName(), b->getName());
    EXPECT_EQ(a->tree().leafCount(), b->tree().leafCount()) << a->getName();
    EXPECT_EQ(checks::differingVoxels(*a, *b), 0u) << a->getName();
  }
}

TEST(CompensateTiles, TilesSplitTrianglesBeyondTheBoundAwayFromTheirSeams) {
  // A faceted sphere: after a tile's second meshing some triangles are still beyond the
  // bound, and the tile splits them where they are, but only where every triangle on the
  // edge lies in its own columns a voxel in from the seams (the neighbour writes the others):
  // the tiled mesh stays closed across the seams and within the bound. (Here the bound holds
  // either way, 0.099987 voxel; fandisk at its size at 0.002 in, in 8 tiles, measured 0.162
  // voxel without the split and 0.0999 with it.)
  const double h = 0.004, bound = 0.1 * h;
  const TriangleMesh part = makeSphere({12.9, 10.3, 0.35}, 0.3, 3);
  const CompensateResult tiled = run(part, 0.5, 0, false, true, bound);
  EXPECT_EQ(tiled.tiles, 4u);
  EXPECT_EQ(checks::watertightOutward(tiled.toolpath), "");
  EXPECT_EQ(tiled.mesh.crossingPairsLeft, 0u);
  EXPECT_GT(tiled.mesh.splitEdges, 0u);
  ASSERT_TRUE(tiled.deviation);
  std::printf(
      "faceted sphere of 0.3 in at the corner, %zu tiles: %zu edges split, %zu "
      "triangles, max %.6f voxel\n",
      tiled.tiles, tiled.mesh.splitEdges, tiled.toolpath.triangles.size(),
      tiled.deviation->max / h);
  EXPECT_LE(tiled.deviation->max, bound * 1.0001);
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
  // Large enough that tiles (each with its halo, and the process) cost less than the whole.
  const TriangleMesh part = makeFrame({-12.4, -9.8, 0.1}, {2.2, 1.8, 0.2}, 0.8);
  CompensateOptions wholeRun;  // as run() runs it
  wholeRun.voxelSize = 0.004;
  wholeRun.keepGrids = false;
  wholeRun.keepToolpathField = true;
  const size_t whole = estimateCompensateBytes(part, *makeCureShape(viperPro(), false), wholeRun);
  // Just below the whole part's estimate: it does not fit, smaller tiles do.
  const size_t budget = whole - 1;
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

TEST(CompensateTiles, LayersSlicedTileByTileAreTheAssembledFieldsLayers) {
  // layersByTile: each tile's own eroded field goes to onTile and a TiledSlicer, and no
  // field is assembled; its layers must be those of the assembled field (the run without
  // it), every point bit for bit, with the part's sections as the reference.
  const TriangleMesh part = cornerFrame();
  auto shape = makeCureShape(viperPro(), false);
  CompensateOptions o;
  o.voxelSize = 0.004;
  o.keepGrids = false;
  o.keepToolpathField = true;
  o.keepPart = true;
  o.tileSize = 0.2;
  SliceOptions so;
  so.layerThickness = 0.004;
  const CompensateResult assembled = compensate(part, *shape, o);
  ASSERT_TRUE(assembled.toolpathField && assembled.part);
  so.reference = assembled.part.get();
  const std::vector<Layer> expected = sliceLayers(*assembled.toolpathField, so);
  ASSERT_GT(expected.size(), 50u);

  so.reference = nullptr;
  TiledSlicer slicer(so);
  o.keepPart = false;
  o.layersByTile = so.layerThickness;
  o.layersWithReference = true;
  size_t tiles = 0;
  o.onTile = [&](const TileOutput& t) {
    ASSERT_NE(t.toolpathField, nullptr);
    slicer.addTile(*t.toolpathField, t.cells, &t.part);
    ++tiles;
  };
  const CompensateResult byTile = compensate(part, *shape, o);
  EXPECT_FALSE(byTile.toolpathField) << "a field was assembled";
  EXPECT_FALSE(byTile.part);
  EXPECT_EQ(tiles, byTile.tiles);
  EXPECT_GE(tiles, 9u);
  LayerCollector got;
  slicer.finish(got);
  EXPECT_EQ(checks::firstLayerDifference(expected, got.layers), "");
  size_t points = 0;
  for (const Layer& l : expected)
    for (const auto* cs : {&l.contours, &l.reference})
      for (const Contour& c : *cs) points += c.points.size();
  // The plan counts the pieces instead of the whole field.
  EXPECT_LT(byTile.estimatedPeakBytes, assembled.estimatedPeakBytes);
  std::printf(
      "%zu tiles: %zu layers, %zu points equal to the assembled field's; pieces held "
      "%zu bytes (estimated %zu)\n",
      tiles, expected.size(), points, slicer.heldBytes(),
      estimateSectionBytes(part, 0.004, 0.004) * 2);
}
