// The mesher's vertices placed (quadratic-error points at sharp features, else projected onto
// the zero crossing), folds untangled, and the polygons triangulated: extractSurface's steps
// between volumeToMesh and the bound.
#include "nuoffset/volume/kernel/place_vertices.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>

#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/volume/kernel/hermite_cell.h"
#include "nuoffset/volume/kernel/mesh_crossings.h"

namespace nuoffset::kernel {

namespace {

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

/// Where the vertex of a sharp-feature cell goes (index space, from the mesher's point
/// @a p0): the quadratic-error point when it lies in the cell; otherwise, next to a corner,
/// the cell's own constrained minimum (HermiteCell::solveInCell), and next to an edge, the
/// nearest plane's projection. \return false when the point found lies outside the cell.
bool sharpPoint(const HermiteCell& cell, const openvdb::Vec3d& p0, openvdb::Vec3d& x) {
  if (cell.solve(p0, x)) return true;
  return cell.rank() == 3 ? cell.solveInCell(x) : cell.projectOntoNearestPlane(p0, x);
}

}  // namespace

void placeVertices(const openvdb::FloatGrid& grid, const RawMesh& raw,
                   const openvdb::Vec3SGrid* normalGrid, const std::vector<Box3>& pinned,
                   int projectionSteps, std::vector<Vec3>& out, Placement& placed) {
  const openvdb::math::Transform& xform = grid.transform();
  const double invVoxel = 1.0 / grid.voxelSize()[0];
  const std::vector<openvdb::Coord> shared =
      normalGrid ? sharedCells(raw.points, xform) : std::vector<openvdb::Coord>{};
  out.resize(raw.points.size());
  placed.sharp.assign(normalGrid ? raw.points.size() : 0, 0);
  placed.smooth.resize(normalGrid ? raw.points.size() : 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, raw.points.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      TrilinearField field{grid.getConstAccessor()};
                      std::optional<openvdb::Vec3SGrid::ConstAccessor> normals;
                      if (normalGrid) normals.emplace(normalGrid->getConstAccessor());
                      HermiteCell cell;
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        const openvdb::Vec3d p0 = xform.worldToIndex(openvdb::Vec3d(raw.points[i]));
                        const openvdb::Vec3d p = projectOntoZero(field, p0, projectionSteps);
                        const openvdb::Coord c = cellOf(p0);
                        const openvdb::Vec3d w = xform.indexToWorld(p);
                        out[i] = {w.x(), w.y(), w.z()};
                        openvdb::Vec3d x;
                        const openvdb::Vec3s& m = raw.points[i];  // the mesher's point
                        if (normals && !std::binary_search(shared.begin(), shared.end(), c) &&
                            !insideAny({m.x(), m.y(), m.z()}, pinned) &&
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

Untangled untangleVertices(TriangleMesh& mesh, Placement& placed, const RawMesh& raw,
                           double voxelSize, const std::vector<Box3>& pinned, double writtenScale,
                           const std::vector<uint32_t>* firstCheck) {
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
    std::vector<uint32_t> list = trianglesMeeting(stored, seeds);
    for (const auto& pair : stuck) list.insert(list.end(), {pair[0], pair[1]});
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    pairs = selfIntersectingPairs(stored, &list, kUnroundedCrossing);
  }
  u.left = pairs.size();
  return u;
}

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

}  // namespace nuoffset::kernel
