#include "nuoffset/pipeline/compensate_tiles.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/errors.h"
#include "nuoffset/memory.h"
#include "nuoffset/pipeline/detail/tile_work.h"
#include "nuoffset/pipeline/memory_estimate.h"
#include "nuoffset/volume/compensation_field.h"
#include "nuoffset/volume/erode.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/probe.h"
#include "nuoffset/volume/renormalize.h"
#include "nuoffset/volume/voxelize_region.h"

namespace nuoffset {

namespace {

/// The ring of leaves around a tile that its erosion also computes: the mesher's cells and
/// the vertex projection read one voxel past the tile, and a whole leaf keeps the result
/// leaf-aligned.
constexpr int kRingVoxels = 8;

/// A streamed toolpath's bytes per byte of its tile's share of the mesh (estimateMeshBytes):
/// the mesher's output, the owned copy, the stream's window with its weld map and the
/// self-intersection grid over it.
constexpr double kStreamedMeshFactor = 4.0;

/// How far (voxels) a toolpath triangle's vertices may lie from the column of its centroid:
/// a cell's corners, the vertex projection and, with adaptivity, cells merged up to the
/// unmerged seam strip (seamVoxels) all stay within two voxels; the rest is slack.
constexpr double kOwnerReachVoxels = 4.0;

/// The world box (unbounded z) of @a tile's voxel columns, half-open as ownedTriangles
/// judges a centroid: column i holds x in [i h, (i + 1) h).
Box3 columnsOf(const openvdb::CoordBBox& tile, double voxelSize) {
  Box3 b;
  b.min = {tile.min().x() * voxelSize, tile.min().y() * voxelSize, -HUGE_VAL};
  b.max = {(tile.max().x() + 1) * voxelSize, (tile.max().y() + 1) * voxelSize, HUGE_VAL};
  return b;
}

/// XY boxes (world units, unbounded z) of the tiles of @a plan after tile (ix, iy) in the
/// loop's order (rows of x within y): the rest of the row and the rows above.
std::vector<Box3> pendingBoxes(const TilePlan& plan, int ix, int iy, double voxelSize) {
  std::vector<Box3> out;
  auto box = [&](const openvdb::CoordBBox& lo, const openvdb::CoordBBox& hi) {
    out.push_back(columnsOf({lo.min(), hi.max()}, voxelSize));
  };
  if (ix + 1 < plan.nx) box(plan.tile(ix + 1, iy), plan.tile(plan.nx - 1, iy));
  if (iy + 1 < plan.ny) box(plan.tile(0, iy + 1), plan.tile(plan.nx - 1, plan.ny - 1));
  return out;
}

openvdb::CoordBBox grownXY(const openvdb::CoordBBox& b, int by) {
  return {b.min().offsetBy(-by, -by, 0), b.max().offsetBy(by, by, 0)};
}

/// Voxels on both sides of a tile's four side faces, full height: cells there never merge,
/// so that the two tiles sharing a seam mesh it alike.
openvdb::BoolTree::Ptr seamVoxels(const openvdb::CoordBBox& tile, const openvdb::CoordBBox& ring) {
  auto seams = openvdb::BoolTree::Ptr(new openvdb::BoolTree(false));
  const int z0 = ring.min().z(), z1 = ring.max().z();
  for (int x : {tile.min().x(), tile.max().x() + 1})
    seams->fill({{x - 2, ring.min().y(), z0}, {x + 1, ring.max().y(), z1}}, true, true);
  for (int y : {tile.min().y(), tile.max().y() + 1})
    seams->fill({{ring.min().x(), y - 2, z0}, {ring.max().x(), y + 1, z1}}, true, true);
  return seams;
}

/// The triangles of @a mesh (world units, voxel @a voxelSize) whose centroid's voxel column
/// lies in @a tile, with their own vertices. Every triangle of a seam-consistent tiling is
/// owned by exactly one tile: the centroid is computed from the same bits on both sides.
TriangleMesh ownedTriangles(const TriangleMesh& mesh, const openvdb::CoordBBox& tile,
                            double voxelSize) {
  TriangleMesh out;
  std::vector<uint32_t> remap(mesh.vertices.size(), UINT32_MAX);
  for (const auto& t : mesh.triangles) {
    const Vec3 c = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    const double ix = std::floor(c.x / voxelSize), iy = std::floor(c.y / voxelSize);
    if (ix < tile.min().x() || ix > tile.max().x() || iy < tile.min().y() || iy > tile.max().y())
      continue;
    std::array<uint32_t, 3> tri;
    for (int k = 0; k < 3; ++k) {
      uint32_t& m = remap[t[k]];
      if (m == UINT32_MAX) {
        m = uint32_t(out.vertices.size());
        out.vertices.push_back(mesh.vertices[t[k]]);
      }
      tri[k] = m;
    }
    out.triangles.push_back(tri);
  }
  return out;
}

/// Append @a piece to @a mesh.
void append(TriangleMesh& mesh, const TriangleMesh& piece) {
  const uint32_t base = uint32_t(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), piece.vertices.begin(), piece.vertices.end());
  for (const auto& t : piece.triangles)
    mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

/// Active voxels of the leaves of @a grid whose origin lies in @a tile.
size_t activeVoxelsIn(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& tile) {
  size_t n = 0;
  for (auto it = grid.tree().cbeginLeaf(); it; ++it)
    if (tile.isInside(it->origin())) n += it->onVoxelCount();
  return n;
}

/// Copy @a tile's part of @a from into @a into (which holds other tiles' parts, or is null):
/// its leaves there, and its tiles clipped to @a tile, active or not, with their values, so
/// the deep interior's negative tiles come along (no flood fill needed).
/// \pre @a tile is leaf-aligned.
void mergeTile(openvdb::FloatGrid::Ptr& into, const openvdb::FloatGrid& from,
               const openvdb::CoordBBox& tile) {
  if (!into) {
    into = openvdb::FloatGrid::create(from.background());
    into->setTransform(from.transform().copy());
    into->setGridClass(from.getGridClass());
  }
  openvdb::FloatTree& out = into->tree();
  for (auto leaf = from.tree().cbeginLeaf(); leaf; ++leaf)
    if (tile.isInside(leaf->origin())) out.addLeaf(new openvdb::FloatTree::LeafNodeType(*leaf));
  auto it = from.tree().cbeginValueAll();
  it.setMaxDepth(it.getLeafDepth() - 1);  // tiles only: the leaves are copied above
  for (; it; ++it) {
    openvdb::CoordBBox b;
    it.getBoundingBox(b);
    b.intersect(tile);
    if (!b.empty()) out.fill(b, *it, it.isValueOn());
  }
}

/// A tile's simplification into the run's: counts summed, the most attempts, kept only if
/// every tile's was.
void addSimplification(SimplifyReport& total, const SimplifyReport& tile) {
  if (!tile.trianglesBefore) return;
  total.kept = total.trianglesBefore ? total.kept && tile.kept : tile.kept;
  total.trianglesBefore += tile.trianglesBefore;
  total.verticesRemoved += tile.verticesRemoved;
  total.attempts = std::max(total.attempts, tile.attempts);
}

/// Add a tile's deviation to @a total (whose rms is a sum of squares until the end).
void addDeviation(MeshDeviation& total, const MeshDeviation& tile) {
  total.max = std::max(total.max, tile.max);
  total.rms += tile.rms * tile.rms * double(tile.samples);
  total.samples += tile.samples;
  total.featureMax = std::max(total.featureMax, tile.featureMax);
  total.featureSamples += tile.featureSamples;
}

/// Sum per-stage timings into @a total.
void addTimings(std::map<std::string, double>& total, const std::vector<StageTiming>& t) {
  for (const StageTiming& s : t) total[s.stage] += s.seconds;
}

}  // namespace

openvdb::CoordBBox TilePlan::tile(int ix, int iy) const {
  const openvdb::Coord lo(box.min().x() + ix * side, box.min().y() + iy * side, box.min().z());
  const openvdb::Coord hi(std::min(lo.x() + side - 1, box.max().x()),
                          std::min(lo.y() + side - 1, box.max().y()), box.max().z());
  return {lo, hi};
}

double assembledBytesPerVoxel(const CompensateOptions& o) {
  // .vdb: the part, the compensation field, the eroded field and its renormalized copy.
  const double part = kPartGridBytesPerBandVoxel, field = kFieldBytesPerBandVoxel;
  if (o.keepGrids) return part + field + field + kRenormalizedBytesPerBandVoxel;
  // Layers sliced tile by tile need no whole field.
  const bool field0 = o.keepToolpathField && !(o.layersByTile > 0);
  return (o.keepPart ? part : 0) + (field0 ? field : 0);
}

TilePlan planTiles(const TriangleMesh& part, double voxelSize, const BandWidths& band,
                   double reachVoxels, size_t budget, double tileSize,
                   double assembledBytesPerVoxel, bool streamToolpath, size_t sectionBytes,
                   double tileExtraBytesPerBandVoxel) {
  TilePlan plan;
  plan.box = levelSetBox(part, voxelSize, band);
  // The erosion reads the part's level set within its reach of a voxel, plus the trilinear
  // stencil and the kink test's neighbours.
  plan.halo = (int(std::ceil(reachVoxels)) + 2 + 7) & ~7;
  budget = memoryBudgetOrDefault(budget);
  const size_t meshBytes = estimateMeshBytes(part, voxelSize);
  const double bandVoxels = estimateBandVoxels(part, voxelSize, band);
  const double perTile = bandVoxels * (kTiledPeakBytesPerBandVoxel + tileExtraBytesPerBandVoxel);
  const size_t assembled = size_t(bandVoxels * assembledBytesPerVoxel);
  const size_t heldWhole = (streamToolpath ? 0 : meshBytes) + assembled + sectionBytes;
  const int widest = std::max(plan.box.dim().x(), plan.box.dim().y());
  auto estimate = [&](int side) {
    // A tile's region (ring and halo included), as a share of the whole part's band.
    const int grow = kRingVoxels + plan.halo;
    const double share =
        std::min(1.0, double(side + 2 * grow) * double(side + 2 * grow) /
                          (double(plan.box.dim().x()) * double(plan.box.dim().y())));
    // A streamed mesh: the tile's triangles, the stream's window and its checks.
    const double window = streamToolpath ? kStreamedMeshFactor * double(meshBytes) * share : 0;
    return size_t(perTile * share + window + kProcessBytes) + heldWhole;
  };
  if (tileSize > 0) {
    plan.side = std::max(8, int(std::ceil(tileSize / voxelSize / 8)) * 8);
  } else {
    plan.side = 64;
    while (plan.side < widest && estimate(plan.side * 2) <= budget) plan.side *= 2;
    if (estimate(plan.side) > budget) {
      std::ostringstream os;
      os << "even a tile of " << plan.side << " voxels needs about "
         << double(estimate(plan.side)) / double(1 << 30) << " GiB at voxel " << voxelSize
         << " (held whole: the toolpath mesh "
         << (streamToolpath ? 0.0 : double(meshBytes) / double(1 << 30))
         << " GiB, the grids asked for " << double(assembled) / double(1 << 30)
         << " GiB and the layers' pieces " << double(sectionBytes) / double(1 << 30)
         << " GiB) but the memory budget is " << double(budget) / double(1 << 30)
         << " GiB; use a larger --voxel or raise --memory-budget";
      throw ResourceLimit(os.str());
    }
  }
  plan.nx = (plan.box.dim().x() + plan.side - 1) / plan.side;
  plan.ny = (plan.box.dim().y() + plan.side - 1) / plan.side;
  plan.estimatedPeakBytes = estimate(plan.side);
  return plan;
}

namespace {

/// A tiled run, a tile at a time: each tile is computed (here, or by another process of a
/// TileExchange), then taken into the result in tile order.
class TiledRun {
 public:
  TiledRun(const TriangleMesh& part, const CureShape& shape, const CompensateOptions& o,
           const TilePlan& plan, CompensateResult& r)
      : part_(part),
        shape_(shape),
        o_(o),
        plan_(plan),
        r_(r),
        count_(size_t(plan.nx) * size_t(plan.ny)) {}

  void run() {
    const TileExchange* x = o_.tileExchange;
    const int processes = x ? std::max(1, x->processes) : 1, self = x ? x->self : 0;
    for (int iy = 0; iy < plan_.ny; ++iy)
      for (int ix = 0; ix < plan_.nx; ++ix) {
        const size_t k = size_t(iy) * size_t(plan_.nx) + size_t(ix);
        const int computer = int(k % size_t(processes));
        if (computer == self) {
          detail::TileWork work = computeTile(ix, iy, k);
          if (self == 0)
            takeTile(work, ix, iy);
          else
            x->send(k, detail::tileWorkBytes(work));
        } else if (self == 0) {
          detail::TileWork work = detail::tileWorkFromBytes(
              x->receive(k, computer),
              "tile " + std::to_string(k) + " from process " + std::to_string(computer));
          takeTile(work, ix, iy);
        }
      }
  }

  MeshDeviation deviation;  ///< rms holds the sum of squares until the end
  std::map<std::string, double> seconds;

 private:
  /// The grids a tile hands over: what onTile reads and what the result assembles.
  bool keepsPartTile() const { return bool(o_.onTile) || o_.keepGrids || o_.keepPart; }

  /// World boxes around the seams tile (ix, iy) shares with its neighbours, full height,
  /// kOwnerReachVoxels + 1 voxels on either side: a vertex there may belong to a triangle
  /// the neighbour owns, which places it from the same bits, so it stays at the mesher's
  /// point (no quadratic-error point, and untangling leaves it; ExtractOptions::pinned).
  std::vector<Box3> seamStrips(int ix, int iy) const {
    const openvdb::CoordBBox tile = plan_.tile(ix, iy);
    const double h = r_.voxelSize, reach = (kOwnerReachVoxels + 1) * h;
    std::vector<Box3> out;
    auto strip = [&](int axis, double at) {
      Box3 b;
      b.min = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
      b.max = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
      b.min[axis] = at - reach;
      b.max[axis] = at + reach;
      out.push_back(b);
    };
    // Column i holds x in [i h, (i + 1) h) (ownedTriangles), so a seam lies at a column's
    // lower edge.
    if (ix > 0) strip(0, tile.min().x() * h);
    if (ix + 1 < plan_.nx) strip(0, (tile.max().x() + 1) * h);
    if (iy > 0) strip(1, tile.min().y() * h);
    if (iy + 1 < plan_.ny) strip(1, (tile.max().y() + 1) * h);
    return out;
  }

  /// Voxelize, erode, mesh and measure tile (ix, iy), the @a k-th.
  detail::TileWork computeTile(int ix, int iy, size_t k) const {
    const openvdb::CoordBBox tile = plan_.tile(ix, iy);
    const openvdb::CoordBBox ring = grownXY(tile, kRingVoxels);
    const openvdb::CoordBBox region = grownXY(ring, plan_.halo);
    // Each stage's progress as a share of this tile's.
    auto within = [&](double lo, double hi) -> ProgressFn {
      if (!o_.progress) return {};
      return [this, k, lo, hi](std::string_view, double f) {
        return o_.progress("tiles", (double(k) + lo + (hi - lo) * f) / double(count_));
      };
    };
    detail::TileWork w;
    detail::StageClock clock(w.timings);
    openvdb::FloatGrid::Ptr partTile =
        voxelizeRegion(part_, r_.voxelSize, r_.partBand, region, within(0.0, 0.45));
    clock.stop("voxelize");
    w.partVoxels = activeVoxelsIn(*partTile, tile);
    if (w.partVoxels == 0) return w;
    w.empty = false;

    MorphologyOptions eo;
    eo.halfWidth = r_.halfWidth;
    eo.interiorBand = r_.partBand.interior;
    eo.region = ring;
    eo.progress = within(0.45, 0.85);
    // The normals, like the values, are computed on the ring from the same part values on
    // both sides of a seam (the seam strips' vertices get no quadratic-error point, so the
    // vertices both tiles place are plain ones).
    openvdb::Vec3SGrid::Ptr normals;
    openvdb::FloatGrid::Ptr eroded =
        erodeByCureShape(*partTile, shape_, eo, &w.erode, o_.sharpFeatures ? &normals : nullptr);
    clock.stop("erode");

    ExtractOptions xo;
    xo.adaptivity = r_.adaptivity;
    xo.maxDeviation = r_.maxDeviation;
    xo.projectionSteps = o_.projectionSteps;
    xo.progress = within(0.85, 1.0);
    xo.normals = normals.get();
    openvdb::BoolTree::Ptr seams;
    if (r_.adaptivity > 0) {
      seams = seamVoxels(tile, ring);
      xo.unmerged = seams.get();
    }
    xo.untangle = untanglesToolpath(o_, r_.maxDeviation);
    xo.writtenScale = o_.writtenScale;
    if (xo.untangle) xo.pinned = seamStrips(ix, iy);
    xo.countedIn = columnsOf(tile, r_.voxelSize);
    ExtractStats xs;
    w.owned = ownedTriangles(extractSurface(*eroded, xo, &xs), tile, r_.voxelSize);
    w.meshings = xs.meshings;
    w.refinedCells = xs.refinedCells;
    w.crossingTriangles = xs.crossingTriangles;
    w.flippedQuads = xs.flippedQuads;
    w.splitEdges = xs.splitEdges;
    w.sharpVertices = xs.sharpVertices;
    w.untangledVertices = xs.untangledVertices;
    w.unprojectedVertices = xs.unprojectedVertices;
    w.foldTriangles = xs.foldTriangles;
    w.crossingPairsFound = xs.crossingPairsFound;
    w.crossingPairsLeft = xs.crossingPairsLeft;
    w.meshPhases = xs.phases;
    w.toolpathVoxels = activeVoxelsIn(*eroded, tile);
    if (o_.simplify && r_.maxDeviation > 0 && r_.adaptivity > 0) {
      // The owned triangles, open at the seams: a vertex the neighbour's triangles use has an
      // open fan here, so it stays, with the seam's edges. (Freezing the seam strips as well
      // kept 2.4 times the triangles on the 4 x 4 x 1 in block in 1 in tiles.) A crossing
      // with the neighbour's triangles is left to the STL stream's check, which refuses it.
      xo.pinned.clear();
      w.deviation = simplifyWithinBound(w.owned, *eroded, xo, w.simplification);
    }
    clock.stop("mesh");
    if (!w.deviation && (o_.measureDeviation || r_.maxDeviation > 0)) {
      w.deviation = measureMeshDeviation(w.owned, *eroded, normals.get());
      clock.stop("measure");
    }
    if (o_.keepGrids) w.compensation = compensationField(*partTile, shape_, r_.halfWidth);
    if (o_.keepGrids || o_.keepToolpathField || o_.layersByTile > 0) w.eroded = eroded;
    if (keepsPartTile()) w.part = partTile;
    clock.stop("grids");
    return w;
  }

  /// Take computed tile (ix, iy) into the result, in tile order.
  void takeTile(const detail::TileWork& w, int ix, int iy) {
    if (!w.empty) {
      const openvdb::CoordBBox tile = plan_.tile(ix, iy);
      std::vector<StageTiming> timings;
      detail::StageClock clock(timings);
      r_.partActiveVoxels += w.partVoxels;
      ++r_.tiles;
      r_.erode.merge(w.erode);
      r_.mesh.meshings = std::max(r_.mesh.meshings, w.meshings);
      r_.mesh.refinedCells += w.refinedCells;
      r_.mesh.crossingTriangles += w.crossingTriangles;
      r_.mesh.flippedQuads += w.flippedQuads;
      r_.mesh.splitEdges += w.splitEdges;
      r_.mesh.sharpVertices += w.sharpVertices;
      r_.mesh.untangledVertices += w.untangledVertices;
      r_.mesh.unprojectedVertices += w.unprojectedVertices;
      r_.mesh.foldTriangles += w.foldTriangles;
      r_.mesh.crossingPairsFound += w.crossingPairsFound;
      r_.mesh.crossingPairsLeft += w.crossingPairsLeft;
      addPhases(r_.mesh.phases, w.meshPhases);
      addSimplification(r_.mesh.simplification, w.simplification);
      if (!o_.streamToolpath) append(r_.toolpath, w.owned);
      r_.toolpathActiveVoxels += w.toolpathVoxels;
      if (w.deviation) addDeviation(deviation, *w.deviation);
      const bool byTile = o_.layersByTile > 0;
      if (o_.onTile)
        o_.onTile({w.owned, *w.part, pendingBoxes(plan_, ix, iy, r_.voxelSize),
                   kOwnerReachVoxels * r_.voxelSize, byTile ? w.eroded.get() : nullptr, tile});
      if (o_.keepGrids || o_.keepPart) mergeTile(r_.part, *w.part, tile);
      if (o_.keepGrids) mergeTile(r_.compensation, *w.compensation, tile);
      if (o_.keepGrids || (o_.keepToolpathField && !byTile))
        mergeTile(r_.toolpathField, *w.eroded, tile);
      clock.stop("grids");
      addTimings(seconds, timings);
    }
    addTimings(seconds, w.timings);
  }

  const TriangleMesh& part_;
  const CureShape& shape_;
  const CompensateOptions& o_;
  const TilePlan& plan_;
  CompensateResult& r_;
  const size_t count_;
};

}  // namespace

bool untanglesToolpath(const CompensateOptions& options, double maxDeviation) {
  return options.untangle || options.sharpFeatures || maxDeviation > 0;
}

void compensateInTiles(const TriangleMesh& part, const CureShape& shape, const CompensateOptions& o,
                       const TilePlan& plan, CompensateResult& r) {
  if (o.tileExchange &&
      (o.tileExchange->self < 0 || o.tileExchange->self >= o.tileExchange->processes))
    throw std::invalid_argument("TileExchange: self must lie in [0, processes)");
  r.tileVoxels = plan.side;
  r.tileHaloVoxels = plan.halo;
  TiledRun run(part, shape, o, plan, r);
  run.run();
  MeshDeviation& deviation = run.deviation;
  std::map<std::string, double>& seconds = run.seconds;
  weldExactDuplicates(r.toolpath);
  if (deviation.samples) {
    deviation.rms = std::sqrt(deviation.rms / double(deviation.samples));
    r.deviation = deviation;
  }
  if (r.toolpathField) {
    // The merged tiles' inactive values already carry their sign (each tile's own).
    r.toolpathField->setName("toolpath");
    r.toolpathField->setGridClass(openvdb::GRID_LEVEL_SET);
  }
  if (o.keepGrids && r.toolpathField) {
    r.toolpathGrid = renormalizeLevelSet(*r.toolpathField, o.halfWidth, {});
    r.toolpathGrid->setName("toolpath");
    if (!o.keepToolpathField) r.toolpathField.reset();
  }
  if (r.part) r.part->setName("part");
  if (r.compensation) r.compensation->setName("compensation");
  for (const auto& [stage, s] : seconds) r.timings.push_back({stage, s});
}

}  // namespace nuoffset
