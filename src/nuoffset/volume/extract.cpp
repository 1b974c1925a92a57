// volumeToMesh lives here and only here.
#include "nuoffset/volume/extract.h"

#include <tbb/parallel_for.h>

#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/volume/kernel/feature_voxels.h"
#include "nuoffset/volume/kernel/mesh_crossings.h"
#include "nuoffset/volume/kernel/place_vertices.h"
#include "nuoffset/volume/kernel/split_beyond_bound.h"

namespace nuoffset {

namespace {

/// Mesh @a grid with @a adaptivity, never merging the cells in @a keep.
kernel::RawMesh meshPolygons(const openvdb::FloatGrid& grid, double adaptivity,
                             const openvdb::BoolTree::Ptr& keep) {
  openvdb::tools::VolumeToMesh mesher(0.0, std::clamp(adaptivity, 0.0, 1.0),
                                      /*relaxDisorientedTriangles=*/true);
  if (keep) mesher.setAdaptivityMask(keep);
  mesher(grid);
  kernel::RawMesh m;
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
  auto beyondBound = [&](const kernel::RawMesh& raw) {
    std::vector<uint32_t> beyond;
    std::optional<openvdb::tree::ValueAccessor<const openvdb::BoolTree>> atFeature;
    if (nearFeatures) atFeature.emplace(*nearFeatures);
    for (size_t t = 0; t < perTriangle.size(); ++t) {
      if (perTriangle[t] <= options.maxDeviation || !written(t)) continue;
      bool allAtFeatures = bool(atFeature);
      for (int k = 0; k < 3 && allAtFeatures; ++k)
        allAtFeatures = kernel::cellNearFeature(
            *atFeature, kernel::cellOf(raw.points[out.triangles[t][k]], grid.transform()));
      if (!allAtFeatures) beyond.push_back(uint32_t(t));
    }
    return beyond;
  };
  for (int round = 0;; ++round) {
    kernel::RawMesh raw = meshPolygons(grid, options.adaptivity, keep);
    ++st.meshings;
    clock.stop("volume_to_mesh");
    reportProgress(options.progress, "mesh", 0.3 + 0.2 * round);
    out = TriangleMesh{};
    kernel::Placement placed;
    kernel::placeVertices(grid, raw, options.normals, options.pinned, options.projectionSteps,
                          out.vertices, placed);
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
    out.triangles = kernel::triangulate(raw, out.vertices);
    const size_t quadStart = raw.tris.size();
    std::vector<openvdb::Vec3I>().swap(raw.tris);
    std::vector<openvdb::Vec4I>().swap(raw.quads);
    if (options.untangle) {
      const kernel::Untangled u = kernel::untangleVertices(out, placed, raw, grid.voxelSize()[0],
                                                           options.pinned, options.writtenScale);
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
      for (uint32_t v : out.triangles[t])
        split.push_back(kernel::cellOf(raw.points[v], grid.transform()));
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
      const kernel::Untangled u = kernel::untangleVertices(
          out, placed, raw, grid.voxelSize()[0], options.pinned, options.writtenScale, &crossing);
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
