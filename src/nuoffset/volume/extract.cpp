// volumeToMesh lives here and only here.
#include "nuoffset/volume/extract.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <vector>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/volume/kernel/feature_voxels.h"
#include "nuoffset/volume/kernel/hermite_cell.h"
#include "nuoffset/volume/kernel/mesh_crossings.h"
#include "nuoffset/volume/kernel/split_beyond_bound.h"
#include "nuoffset/volume/kernel/trilinear_field.h"

namespace nuoffset {

namespace {

/// volumeToMesh's output: world-space points, triangles and quads (OpenVDB's winding).
struct RawMesh {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
};

/// Mesh @a grid with @a adaptivity, never merging the cells in @a keep.
RawMesh meshPolygons(const openvdb::FloatGrid& grid, double adaptivity,
                     const openvdb::BoolTree::Ptr& keep) {
  openvdb::tools::VolumeToMesh mesher(0.0, std::clamp(adaptivity, 0.0, 1.0),
                                      /*relaxDisorientedTriangles=*/true);
  if (keep) mesher.setAdaptivityMask(keep);
  mesher(grid);
  RawMesh m;
  m.points.resize(mesher.pointListSize());
  std::copy(mesher.pointList().get(), mesher.pointList().get() + m.points.size(), m.points.begin());
  mesher.pointList().reset(nullptr);
  openvdb::tools::PolygonPoolList& pools = mesher.polygonPoolList();
  size_t nq = 0, nt = 0;
  for (size_t n = 0; n < mesher.polygonPoolListSize(); ++n)
    nq += pools[n].numQuads(), nt += pools[n].numTriangles();
  m.quads.reserve(nq);
  m.tris.reserve(nt);
  for (size_t n = 0; n < mesher.polygonPoolListSize(); ++n) {
    for (size_t i = 0; i < pools[n].numQuads(); ++i) m.quads.push_back(pools[n].quad(i));
    for (size_t i = 0; i < pools[n].numTriangles(); ++i) m.tris.push_back(pools[n].triangle(i));
  }
  return m;
}

/// The cell of a mesher point (world space).
openvdb::Coord cellOf(const openvdb::Vec3s& world, const openvdb::math::Transform& xform) {
  return kernel::cellOf(xform.worldToIndex(openvdb::Vec3d(world)));
}

/// Cells that hold more than one mesher point (several sheets: no single quadratic-error
/// point serves them), as a sorted list.
std::vector<openvdb::Coord> sharedCells(const std::vector<openvdb::Vec3s>& points,
                                        const openvdb::math::Transform& xform) {
  std::vector<openvdb::Coord> cells(points.size());
  tbb::parallel_for(size_t(0), points.size(),
                    [&](size_t i) { cells[i] = cellOf(points[i], xform); });
  tbb::parallel_sort(cells.begin(), cells.end());
  std::vector<openvdb::Coord> shared;
  for (size_t i = 0; i + 1 < cells.size(); ++i)
    if (cells[i] == cells[i + 1] && (shared.empty() || shared.back() != cells[i]))
      shared.push_back(cells[i]);
  return shared;
}

/// Placement::sharp: at the quadratic-error point, or moved halfway back to the projection.
constexpr uint8_t kAtSharpPoint = 1, kHalfwayBack = 2;

/// Where each vertex went: out[i] (world units); for vertices at or near a quadratic-error
/// point (sharp[i]), smooth[i] is where the projection would have put it.
struct Placement {
  std::vector<Vec3> smooth;
  std::vector<uint8_t> sharp;
  /// Whether each vertex is counted (ExtractOptions::countedIn); empty: all are.
  std::vector<uint8_t> counted;
  bool isCounted(size_t v) const { return counted.empty() || counted[v]; }
  size_t sharpCount() const {
    size_t n = 0;
    for (size_t v = 0; v < sharp.size(); ++v) n += sharp[v] && isCounted(v);
    return n;
  }
};

/// Where the vertex of a sharp-feature cell goes (index space, from the mesher's point
/// @a p0): the quadratic-error point when it lies in the cell; otherwise, next to a corner,
/// the cell's own constrained minimum (HermiteCell::solveInCell), and next to an edge, the
/// nearest plane's projection. \return false when the point found lies outside the cell.
bool sharpPoint(const kernel::HermiteCell& cell, const openvdb::Vec3d& p0, openvdb::Vec3d& x) {
  if (cell.solve(p0, x)) return true;
  return cell.rank() == 3 ? cell.solveInCell(x) : cell.projectOntoNearestPlane(p0, x);
}

/// Place every vertex (world units): at its cell's quadratic-error point in sharp-feature
/// cells (with normals), else the mesher's point moved onto the trilinear zero crossing.
void placeVertices(const openvdb::FloatGrid& grid, const RawMesh& raw,
                   const ExtractOptions& options, std::vector<Vec3>& out, Placement& placed) {
  const openvdb::math::Transform& xform = grid.transform();
  const double invVoxel = 1.0 / grid.voxelSize()[0];
  const std::vector<openvdb::Coord> shared =
      options.normals ? sharedCells(raw.points, xform) : std::vector<openvdb::Coord>{};
  out.resize(raw.points.size());
  placed.sharp.assign(options.normals ? raw.points.size() : 0, 0);
  placed.smooth.resize(options.normals ? raw.points.size() : 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, raw.points.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      kernel::TrilinearField field{grid.getConstAccessor()};
                      std::optional<openvdb::Vec3SGrid::ConstAccessor> normals;
                      if (options.normals) normals.emplace(options.normals->getConstAccessor());
                      kernel::HermiteCell cell;
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        const openvdb::Vec3d p0 = xform.worldToIndex(openvdb::Vec3d(raw.points[i]));
                        const openvdb::Vec3d p =
                            kernel::projectOntoZero(field, p0, options.projectionSteps);
                        const openvdb::Coord c = kernel::cellOf(p0);
                        const openvdb::Vec3d w = xform.indexToWorld(p);
                        out[i] = {w.x(), w.y(), w.z()};
                        openvdb::Vec3d x;
                        const openvdb::Vec3s& m = raw.points[i];  // the mesher's point
                        if (normals && !std::binary_search(shared.begin(), shared.end(), c) &&
                            !insideAny({m.x(), m.y(), m.z()}, options.pinned) &&
                            cell.gather(field.acc, *normals, c, invVoxel) && cell.feature() &&
                            sharpPoint(cell, p0, x)) {
                          placed.smooth[i] = out[i];
                          placed.sharp[i] = kAtSharpPoint;
                          const openvdb::Vec3d ws = xform.indexToWorld(x);
                          out[i] = {ws.x(), ws.y(), ws.z()};
                        }
                      }
                    });
  // Projection may pull two vertices onto one point at a sharp crease; STL stores float32 and
  // readers weld equal coordinates, which would make the mesh non-manifold. Such vertices go
  // back to the mesher's own (distinct) positions.
  for (int pass = 0; pass < 3; ++pass) {
    struct Key {
      float x, y, z;
      uint32_t id;
    };
    std::vector<Key> keys(out.size());
    for (uint32_t i = 0; i < keys.size(); ++i) {
      const Vec3& v = out[i];
      keys[i] = {float(v.x), float(v.y), float(v.z), i};
    }
    tbb::parallel_sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
      return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z != b.z ? a.z < b.z : a.id < b.id;
    });
    size_t restored = 0;
    for (size_t i = 0; i + 1 < keys.size(); ++i) {
      const Key &a = keys[i], &b = keys[i + 1];
      if (a.x != b.x || a.y != b.y || a.z != b.z) continue;
      for (uint32_t id : {a.id, b.id}) {
        out[id] = {raw.points[id].x(), raw.points[id].y(), raw.points[id].z()};
        if (!placed.sharp.empty()) placed.sharp[id] = 0;
        ++restored;
      }
    }
    if (!restored) break;
  }
}

/// What untangleVertices did.
struct Untangled {
  size_t undone = 0;       ///< moved back from a sharp position
  size_t unprojected = 0;  ///< moved back to the mesher's point
  size_t checked = 0;      ///< triangles checked first (near large moves)
  size_t found = 0;        ///< crossing pairs among them
  size_t left = 0;         ///< crossing pairs left among those rechecked
};

/// Untangle folds: the vertices of triangles that cross another step back, a sharp vertex
/// halfway to its projected position and then to it (the halfway point may already undo the
/// fold, and it stays nearer the edge), a projected one to the mesher's own point
/// (volumeToMesh's polygons around its own points do not cross within a cell), and the
/// triangles around the moved vertices are checked again, up to kUntanglePasses times. The
/// first check covers the triangles near a vertex placed far from the mesher's point (a fold
/// needs one); later ones every triangle whose box meets a moved triangle's, and the pairs no
/// vertex of which could move (at the mesher's point already, or in @a pinned: world boxes).
/// The crossing test reads the points as a writer stores them: scaled by @a writtenScale
/// (world to file unit) and rounded to float. Rounding moves a point by up to half an ulp and
/// tilts a small triangle's plane, so a pair that only touches in double can cross in the file
/// (the Menger sponge at 0.006 in with sharp features: 0 pairs in double, 2 in the file).
/// @a firstCheck, when given, replaces the first check's triangles (crossings found
/// elsewhere, among single cells, where no move was large).
constexpr int kUntanglePasses = 8;
constexpr double kFoldMoveVoxels = 0.1;
constexpr int kFoldRings = 2;
Untangled untangleVertices(TriangleMesh& mesh, Placement& placed, const RawMesh& raw,
                           double voxelSize, const std::vector<Box3>& pinned, double writtenScale,
                           const std::vector<uint32_t>* firstCheck = nullptr) {
  Untangled u;
  // The points as the file stores them, kept up to date as vertices move.
  TriangleMesh stored;
  stored.vertices.resize(mesh.vertices.size());
  auto store = [&](uint32_t v) {
    stored.vertices[v] = roundedToFloat(mesh.vertices[v] * writtenScale);
  };
  tbb::parallel_for(uint32_t(0), uint32_t(mesh.vertices.size()), store);
  // The triangles are lent to it for the checks (not copied) and given back at the end.
  struct Lent {
    TriangleMesh &from, &to;
    Lent(TriangleMesh& f, TriangleMesh& t) : from(f), to(t) { to.triangles.swap(from.triangles); }
    ~Lent() { to.triangles.swap(from.triangles); }
  } lent(mesh, stored);
  const auto& triangles = stored.triangles;
  // At the mesher's point already (1), or pinned where it is (2).
  std::vector<uint8_t> fixed(mesh.vertices.size(), 0);
  if (!pinned.empty())
    tbb::parallel_for(size_t(0), mesh.vertices.size(), [&](size_t v) {
      if (insideAny(mesh.vertices[v], pinned)) fixed[v] = 2;
    });
  // Where folds can be: the triangles within kFoldRings of a vertex placed farther than
  // kFoldMoveVoxels from the mesher's own point (elsewhere the mesh is the mesher's, up to
  // that move).
  std::vector<uint8_t> near(firstCheck ? 0 : mesh.vertices.size(), 0);
  const double far2 = std::pow(kFoldMoveVoxels * voxelSize, 2);
  tbb::parallel_for(size_t(0), near.size(), [&](size_t v) {
    const openvdb::Vec3s& p = raw.points[v];
    const Vec3 d = mesh.vertices[v] - Vec3{p.x(), p.y(), p.z()};
    near[v] = dot(d, d) > far2;
  });
  for (int ring = 0; ring < kFoldRings && !firstCheck; ++ring) {
    std::vector<uint8_t> grown = near;
    for (const auto& t : triangles)
      if (near[t[0]] || near[t[1]] || near[t[2]]) grown[t[0]] = grown[t[1]] = grown[t[2]] = 1;
    near.swap(grown);
  }
  std::vector<uint32_t> folds;
  if (firstCheck) folds = *firstCheck;
  for (uint32_t t = 0; t < triangles.size() && !firstCheck; ++t) {
    const auto& tri = triangles[t];
    if (near[tri[0]] || near[tri[1]] || near[tri[2]]) folds.push_back(t);
  }
  u.checked = folds.size();
  std::vector<std::array<uint32_t, 2>> pairs =
      selfIntersectingPairs(stored, &folds, kUnroundedCrossing);
  u.found = pairs.size();
  // Test hook: fewer passes (0: none), so that tests can make the writer meet crossing
  // triangles on a real part.
  const char* passesHook = std::getenv("NUOFFSET_TEST_UNTANGLE_PASSES");
  const int passes = passesHook ? std::atoi(passesHook) : kUntanglePasses;
  for (int pass = 0; pass < passes && !pairs.empty(); ++pass) {
    std::vector<uint8_t> moved(mesh.vertices.size(), 0);
    std::vector<std::array<uint32_t, 2>> stuck;
    for (const auto& pair : pairs) {
      bool any = false;
      for (uint32_t t : pair)
        for (uint32_t v : triangles[t]) {
          if (moved[v]) {
            any = true;
            continue;
          }
          if (!placed.sharp.empty() && placed.sharp[v] == kAtSharpPoint && fixed[v] != 2) {
            mesh.vertices[v] = (mesh.vertices[v] + placed.smooth[v]) * 0.5;
            placed.sharp[v] = kHalfwayBack;
          } else if (!placed.sharp.empty() && placed.sharp[v] && fixed[v] != 2) {
            mesh.vertices[v] = placed.smooth[v];
            placed.sharp[v] = 0;
            u.undone += placed.isCounted(v);
          } else if (!fixed[v]) {
            mesh.vertices[v] = {raw.points[v].x(), raw.points[v].y(), raw.points[v].z()};
            fixed[v] = 1;
            u.unprojected += placed.isCounted(v);
          } else {
            continue;
          }
          store(v);
          moved[v] = any = true;
        }
      if (!any) stuck.push_back(pair);
    }
    if (stuck.size() == pairs.size()) break;
    // Every triangle a moved one can now cross (boxes that meet), and the stuck pairs'.
    std::vector<uint32_t> seeds;
    for (uint32_t t = 0; t < triangles.size(); ++t) {
      const auto& tri = triangles[t];
      if (moved[tri[0]] || moved[tri[1]] || moved[tri[2]]) seeds.push_back(t);
    }
    std::vector<uint32_t> list = kernel::trianglesMeeting(stored, seeds);
    for (const auto& pair : stuck) list.insert(list.end(), {pair[0], pair[1]});
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    pairs = selfIntersectingPairs(stored, &list, kUnroundedCrossing);
  }
  u.left = pairs.size();
  return u;
}

/// The triangles of @a raw, outward (STL's winding), quads split along the shorter diagonal.
std::vector<std::array<uint32_t, 3>> triangulate(const RawMesh& raw,
                                                 const std::vector<Vec3>& vertices) {
  std::vector<std::array<uint32_t, 3>> tris;
  tris.reserve(raw.tris.size() + 2 * raw.quads.size());
  // OpenVDB winds its polygons clockwise seen from outside; reverse for STL's convention.
  for (const auto& t : raw.tris) tris.push_back({t[0], t[2], t[1]});
  for (const auto& q : raw.quads) {
    const double d02 = length(vertices[q[0]] - vertices[q[2]]);
    const double d13 = length(vertices[q[1]] - vertices[q[3]]);
    if (d02 <= d13) {
      tris.push_back({q[0], q[2], q[1]});
      tris.push_back({q[0], q[3], q[2]});
    } else {
      tris.push_back({q[0], q[3], q[1]});
      tris.push_back({q[1], q[3], q[2]});
    }
  }
  return tris;
}

}  // namespace

void addPhases(std::vector<StageTiming>& total, const std::vector<StageTiming>& laps) {
  for (const StageTiming& lap : laps) {
    auto it = std::find_if(total.begin(), total.end(),
                           [&](const StageTiming& p) { return p.stage == lap.stage; });
    if (it == total.end())
      total.push_back(lap);
    else
      it->seconds += lap.seconds;
  }
}

double adaptivityForDeviation(double maxDeviationVoxels) {
  return std::clamp(0.5 * maxDeviationVoxels * maxDeviationVoxels, 0.0, 1.0);
}

TriangleMesh extractSurface(const openvdb::FloatGrid& grid, const ExtractOptions& options,
                            ExtractStats* stats) {
  initializeOpenVdb();
  reportProgress(options.progress, "mesh", 0.0);
  ExtractStats st;
  std::vector<StageTiming> laps;
  detail::StageClock clock(laps);
  // Sharp features stay unmerged: their vertices go to quadratic-error points, and a merged
  // region there would bridge the edge with one large triangle.
  openvdb::BoolTree::Ptr keep, features, nearFeatures;
  if (options.normals && options.adaptivity > 0) {
    features = kernel::featureVoxels(*options.normals);
    nearFeatures = kernel::nearFeatureVoxels(*features);
    keep = openvdb::BoolTree::Ptr(new openvdb::BoolTree(*features));
  }
  if (options.unmerged && options.adaptivity > 0) {
    if (!keep) keep = openvdb::BoolTree::Ptr(new openvdb::BoolTree(false));
    keep->topologyUnion(*options.unmerged);
  }
  openvdb::BoolTree::Ptr kinks;  // for the measure
  if (options.normals && options.maxDeviation > 0) kinks = kernel::kinkedVoxels(*options.normals);
  clock.stop("features");
  TriangleMesh out;
  const bool bounded = options.maxDeviation > 0 && options.adaptivity > 0;
  std::vector<float> perTriangle;  // the last measure's, per triangle of out
  // In a tile, only the triangles it writes (ExtractOptions::countedIn) steer the refinement:
  // the others are its neighbours' to write, and where the ring's faces cut the interior the
  // grid meshes as a wall far beyond the bound (7.2 voxels on spool_holder at 0.002 in),
  // which made the split fail for the whole tile.
  auto written = [&](size_t t) {
    if (!options.countedIn) return true;
    const auto& tri = out.triangles[t];
    return options.countedIn->containsHalfOpen(
        (out.vertices[tri[0]] + out.vertices[tri[1]] + out.vertices[tri[2]]) / 3.0);
  };
  auto writtenMax = [&](const std::vector<float>& measured) {
    float m = 0;
    for (size_t t = 0; t < measured.size(); ++t)
      if (written(t)) m = std::max(m, measured[t]);
    return m;
  };
  auto writtenCrossing = [&] {
    std::vector<uint32_t> c = kernel::crossingTriangles(out, options.writtenScale);
    c.erase(std::remove_if(c.begin(), c.end(), [&](uint32_t t) { return !written(t); }), c.end());
    return c;
  };
  // Few triangles beyond the bound, none crossing: split them where they are
  // (kernel::splitBeyondBound) rather than mesh the whole grid again (the 1 in cube turned
  // 17 degrees at 0.002 in: 4 triangles, against a second meshing of 0.7 s). In a tile, only
  // edges whose triangles lie wholly in its own columns, a voxel in from the seams, are split
  // (kernel::SplitContext::within): the pieces stay the tile's, and no triangle the
  // neighbour writes changes (without countedIn, a tile does not split).
  // With untangling, pieces that cross a triangle as written are unfolded
  // (SplitContext::writtenScale). Kept if no piece crosses one and nothing is left beyond,
  // or, when @a last (no meshing follows), fewer are and the largest deviation is no larger;
  // else \return false and out and perTriangle are as they were. \pre @a noneCrossing, or
  // the crossings were untangled in place already (the split renumbers the triangles, and
  // kernel::flipCrossingQuads reads them as triangulate laid them out).
  bool partlyMeasured = false;  // st.deviation holds only a maximum (after a split)
  // A split kept with triangles still beyond (after the last meshing), and what it replaced.
  // The simplification may then go as far as the unsplit mesh's maximum (st.deviation keeps
  // it): held to the split mesh's own, it kept nothing on spot at 0.002 in (883,952
  // triangles); so, 148,794 triangles within 0.1505 voxel, against 148,380 within 0.209
  // unsplit. If it still keeps nothing, the unsplit mesh is simplified instead.
  struct Unsplit {
    size_t vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<float> measured;
    std::optional<MeshDeviation> deviation;
  };
  std::optional<Unsplit> unsplit;
  auto splitLocally = [&](const std::vector<uint32_t>& beyond, bool noneCrossing, bool last) {
    size_t counted = out.triangles.size();
    if (options.countedIn) {
      counted = 0;
      for (size_t t = 0; t < out.triangles.size(); ++t) counted += written(t);
    }
    if (beyond.empty() || !noneCrossing || (options.unmerged && !options.countedIn) ||
        beyond.size() > kMaxSplitShare * double(counted))
      return false;
    // The split appends vertices and replaces the triangle list: what undoes it.
    const size_t vertices = out.vertices.size();
    std::vector<std::array<uint32_t, 3>> triangles = out.triangles;
    std::vector<float> measured = perTriangle;
    kernel::SplitContext sc;
    sc.grid = &grid;
    sc.maxDeviation = options.maxDeviation;
    sc.projectionSteps = options.projectionSteps;
    sc.normals = options.normals;
    sc.nearFeatures = nearFeatures.get();
    sc.kinks = kinks.get();
    if (options.countedIn) {  // a voxel in from the seams (see SplitContext::within)
      const double h = grid.voxelSize()[0];
      sc.within = *options.countedIn;
      sc.within->min = sc.within->min + Vec3{h, h, 0};
      sc.within->max = sc.within->max - Vec3{h, h, 0};
    }
    if (options.untangle) sc.writtenScale = options.writtenScale;
    const float before = writtenMax(perTriangle);  // before the split renumbers the triangles
    const kernel::SplitStats split = kernel::splitBeyondBound(out, perTriangle, beyond, sc);
    const float largest = writtenMax(perTriangle);
    const bool better =
        !split.beyond || (last && split.beyond < beyond.size() && largest <= before);
    // No piece crosses a triangle as written (the split left the others as they were).
    if (better && split.crossingPieces == 0) {
      st.splitEdges = split.edges;
      if (options.countedIn) {  // a tile's own: its midpoints in its columns
        st.splitEdges = 0;
        for (size_t v = vertices; v < out.vertices.size(); ++v)
          st.splitEdges += options.countedIn->containsHalfOpen(out.vertices[v]);
      }
      // The whole measure waits until it is known which mesh is kept; the simplification
      // reads only the maximum. With nothing left beyond, that is the split mesh's
      // triangles' largest (each holds its own samples and its corners'); with some left,
      // the unsplit mesh's stays (Unsplit).
      if (split.beyond)
        unsplit = Unsplit{vertices, std::move(triangles), std::move(measured), st.deviation};
      else
        st.deviation->max = largest;
      partlyMeasured = true;
      clock.stop("split");
      return true;
    }
    out.vertices.resize(vertices);
    out.triangles = triangles;
    perTriangle = measured;
    clock.stop("split");
    return false;
  };
  // The written triangles beyond the bound (perTriangle), but for those whose corners all lie
  // at a sharp feature or next to one: the measure reads the trilinear field, which is
  // bevelled there, and meshing those cells again did not lower it (on the 4 x 4 x 1 in
  // block at 0.004 in: 0.560 voxel either way, at twice the stage's cost). @a raw: the
  // mesher's points, in out's vertex order.
  auto beyondBound = [&](const RawMesh& raw) {
    std::vector<uint32_t> beyond;
    std::optional<openvdb::tree::ValueAccessor<const openvdb::BoolTree>> atFeature;
    if (nearFeatures) atFeature.emplace(*nearFeatures);
    for (size_t t = 0; t < perTriangle.size(); ++t) {
      if (perTriangle[t] <= options.maxDeviation || !written(t)) continue;
      bool allAtFeatures = bool(atFeature);
      for (int k = 0; k < 3 && allAtFeatures; ++k)
        allAtFeatures = kernel::cellNearFeature(
            *atFeature, cellOf(raw.points[out.triangles[t][k]], grid.transform()));
      if (!allAtFeatures) beyond.push_back(uint32_t(t));
    }
    return beyond;
  };
  for (int round = 0;; ++round) {
    RawMesh raw = meshPolygons(grid, options.adaptivity, keep);
    ++st.meshings;
    clock.stop("volume_to_mesh");
    reportProgress(options.progress, "mesh", 0.3 + 0.2 * round);
    out = TriangleMesh{};
    Placement placed;
    placeVertices(grid, raw, options, out.vertices, placed);
    if (options.countedIn) {
      placed.counted.resize(raw.points.size());
      tbb::parallel_for(size_t(0), raw.points.size(), [&](size_t v) {
        const openvdb::Vec3s& p = raw.points[v];
        placed.counted[v] = options.countedIn->containsHalfOpen({p.x(), p.y(), p.z()});
      });
    }
    clock.stop("place");
    // Only untangling and refinement read the mesher's points again; otherwise the peak is
    // the triangle list being filled.
    if (!options.untangle && options.maxDeviation <= 0)
      std::vector<openvdb::Vec3s>().swap(raw.points);
    out.triangles = triangulate(raw, out.vertices);
    const size_t quadStart = raw.tris.size();
    std::vector<openvdb::Vec3I>().swap(raw.tris);
    std::vector<openvdb::Vec4I>().swap(raw.quads);
    if (options.untangle) {
      const Untangled u = untangleVertices(out, placed, raw, grid.voxelSize()[0], options.pinned,
                                           options.writtenScale);
      st.untangledVertices = u.undone;
      st.unprojectedVertices = u.unprojected;
      st.foldTriangles = u.checked;
      st.crossingPairsFound = u.found;
      st.crossingPairsLeft = u.left;
    }
    clock.stop("untangle");
    st.sharpVertices = placed.sharpCount();
    // Cells to keep from merging in the next meshing: those of the triangles that cross
    // another, and of those beyond the bound.
    std::vector<openvdb::Coord> split;
    auto splitCellsOf = [&](uint32_t t) {
      for (uint32_t v : out.triangles[t]) split.push_back(cellOf(raw.points[v], grid.transform()));
    };
    const bool last = round >= kMaxRefinements;
    std::vector<uint32_t> crossing;
    if (options.untangle && options.adaptivity > 0) {
      crossing = writtenCrossing();
      st.crossingTriangles += crossing.size();
      if (round < kMaxCrossingRefinements)
        for (uint32_t t : crossing) splitCellsOf(t);
      clock.stop("crossings");
    }
    if (options.maxDeviation > 0) {
      st.deviation = measureMeshDeviation(out, grid, options.normals, &perTriangle,
                                          nearFeatures.get(), kinks.get());
      clock.stop("measure");
      // Split where they are, or mesh the cells of every vertex of a triangle beyond the
      // bound again.
      if (bounded && st.deviation->max > options.maxDeviation) {
        const std::vector<uint32_t> beyond = beyondBound(raw);
        if (!splitLocally(beyond, crossing.empty(), last) && !last)
          for (uint32_t t : beyond) splitCellsOf(t);
      }
    }
    if (!split.empty()) {
      if (!keep) keep = openvdb::BoolTree::Ptr(new openvdb::BoolTree(false));
      const size_t before = keep->activeVoxelCount();
      openvdb::tree::ValueAccessor<openvdb::BoolTree> acc(*keep);
      for (const openvdb::Coord& c : split) acc.setValueOn(c);
      st.refinedCells = keep->activeVoxelCount();
      if (st.refinedCells > before) continue;  // mesh again with the new cells single
    }
    // Crossings no split can undo (single cells already, or no meshing left): untangle them
    // where they are, as untangleVertices does near large moves.
    if (!crossing.empty()) {
      const Untangled u = untangleVertices(out, placed, raw, grid.voxelSize()[0], options.pinned,
                                           options.writtenScale, &crossing);
      st.untangledVertices += u.undone;
      st.unprojectedVertices += u.unprojected;
      st.foldTriangles += u.checked;
      st.crossingPairsFound += u.found;
      st.crossingPairsLeft = u.left;
      st.sharpVertices = placed.sharpCount();
      if (u.left) st.flippedQuads = kernel::flipCrossingQuads(out, quadStart, options.writtenScale);
      clock.stop("untangle");
      if (options.maxDeviation > 0) {
        st.deviation = measureMeshDeviation(out, grid, options.normals, &perTriangle,
                                            nearFeatures.get(), kinks.get());
        clock.stop("measure");
      }
      // The crossings kept the split from running above; untangled, they no longer read the
      // layout it changes. On fertility at 0.004 in, whole, 2 crossing triangles had kept
      // chords of merged cells sagging 0.14 voxel from being split.
      if (bounded && st.deviation->max > options.maxDeviation && !partlyMeasured)
        splitLocally(beyondBound(raw), /*noneCrossing=*/true, /*last=*/true);
    }
    break;
  }
  if (bounded && options.simplify)
    simplifyMeasured(out, perTriangle, grid, options, nearFeatures.get(), kinks.get(), st.deviation,
                     st.simplification);
  clock.stop("simplify");
  if (unsplit && options.simplify && !st.simplification.kept) {
    out.vertices.resize(unsplit->vertices);
    out.triangles = std::move(unsplit->triangles);
    perTriangle = std::move(unsplit->measured);
    st.deviation = unsplit->deviation;
    st.splitEdges = 0;
    partlyMeasured = false;
    const int attempts = st.simplification.attempts;
    st.simplification = {};
    simplifyMeasured(out, perTriangle, grid, options, nearFeatures.get(), kinks.get(), st.deviation,
                     st.simplification);
    st.simplification.attempts += attempts;
    clock.stop("simplify");
  }
  if (partlyMeasured && !st.simplification.kept) {
    st.deviation =
        measureMeshDeviation(out, grid, options.normals, nullptr, nearFeatures.get(), kinks.get());
    clock.stop("measure");
  }
  addPhases(st.phases, laps);
  reportProgress(options.progress, "mesh", 1.0);
  if (stats) *stats = st;
  return out;
}

}  // namespace nuoffset
