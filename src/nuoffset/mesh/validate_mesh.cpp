#include "nuoffset/mesh/validate_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "nuoffset/errors.h"

namespace nuoffset {

namespace {

// ---- Triangle-triangle intersection (Moller 1997, with coplanar handling by edge tests) ----

/// Whether segments a and b cross properly (each one's ends strictly on both sides of the
/// other's line, by more than @a tol: mesh units).
bool edgeEdge2d(const double* a0, const double* a1, const double* b0, const double* b1,
                double tol) {
  // Twice the area of (p, q, r): |q - p| times r's signed distance from the line pq, 0 when
  // that distance is within tol (compared squared: d^2 <= tol^2 |q - p|^2).
  auto side = [tol](const double* p, const double* q, const double* r) {
    const double ex = q[0] - p[0], ey = q[1] - p[1];
    const double d = ex * (r[1] - p[1]) - ey * (r[0] - p[0]);
    return d * d <= tol * tol * (ex * ex + ey * ey) ? 0 : d;
  };
  auto straddles = [](double s, double t) { return (s > 0 && t < 0) || (s < 0 && t > 0); };
  if (!straddles(side(a0, a1, b0), side(a0, a1, b1))) return false;
  return straddles(side(b0, b1, a0), side(b0, b1, a1));
}

bool coplanarOverlap(const Vec3& n, const Vec3 (&t1)[3], const Vec3 (&t2)[3], double tol) {
  // Project onto the plane most perpendicular to n. Overlaps of coplanar faces are not
  // counted as self-intersections (they are common in CAD exports and harmless here), only
  // proper crossings of their edges.
  int i0 = 0, i1 = 1;
  const double ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
  if (ax >= ay && ax >= az)
    i0 = 1, i1 = 2;
  else if (ay >= az)
    i0 = 0, i1 = 2;
  double p[3][2], q[3][2];
  for (int i = 0; i < 3; ++i) {
    p[i][0] = t1[i][i0], p[i][1] = t1[i][i1];
    q[i][0] = t2[i][i0], q[i][1] = t2[i][i1];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (edgeEdge2d(p[i], p[(i + 1) % 3], q[j], q[(j + 1) % 3], tol)) return true;
  return false;
}

/// How a triangle lies against a plane, beyond a tolerance: within it, on one side, or
/// across (vertices beyond it on both sides).
enum class Side { within, one, across };

/// The signed distances (times |n|) @a d of @a t's vertices from the plane through @a o with
/// normal @a n, and how @a t lies against it beyond @a tol (mesh units).
Side sideOf(const Vec3& n, const Vec3& o, const Vec3 (&t)[3], double tol, double (&d)[3]) {
  const double limit = tol * length(n);
  bool above = false, below = false;
  for (int i = 0; i < 3; ++i) {
    d[i] = dot(n, t[i] - o);
    above |= d[i] > limit;
    below |= d[i] < -limit;
  }
  return above && below ? Side::across : above || below ? Side::one : Side::within;
}

/// A unit in the last place of a float at the largest coordinate of @a t1 and @a t2 (mesh
/// units): rounding them to float (STL) moves each coordinate by up to half of it.
double floatUlp(const Vec3 (&t1)[3], const Vec3 (&t2)[3]) {
  double largest = 0;
  for (const auto* t : {&t1, &t2})
    for (const Vec3& v : *t)
      largest = std::max({largest, std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
  return double(std::numeric_limits<float>::epsilon()) * largest;
}

/// True when the two triangles' interiors cross (shared vertices excluded by the caller), by
/// more than @a tol (mesh units): each has a vertex farther than it on both sides of the
/// other's plane, and the two segments where each meets the other's plane overlap by more
/// than it; or one lies within @a coplanarTol of the other's plane and their edges cross in
/// it (a point within @a tol of an edge's line counting as on it). A float STL file moves
/// every vertex by up to half a unit in the last place: nearly coplanar neighbours that only
/// touch would otherwise be found crossing after rounding.
bool trianglesIntersect(const Vec3 (&t1)[3], const Vec3 (&t2)[3], double tol, double coplanarTol) {
  const Vec3 n2 = cross(t2[1] - t2[0], t2[2] - t2[0]);
  const Vec3 n1 = cross(t1[1] - t1[0], t1[2] - t1[0]);
  if (!(dot(n1, n1) > 0) || !(dot(n2, n2) > 0)) return false;  // zero-area: counted apart
  double du[3], dv[3];
  const Side s1 = sideOf(n2, t2[0], t1, tol, du), s2 = sideOf(n1, t1[0], t2, tol, dv);
  auto within = [&](const double(&d)[3], const Vec3& n) {
    const double limit = coplanarTol * length(n);
    return std::fabs(d[0]) <= limit && std::fabs(d[1]) <= limit && std::fabs(d[2]) <= limit;
  };
  if (within(du, n2) || within(dv, n1)) {
    if (coplanarOverlap(n1, t1, t2, tol)) return true;
  }
  // They cross only where the planes' common line runs through both interiors, and then each
  // has vertices beyond the tolerance on both sides of the other's plane. One on one side
  // (touching the plane at a vertex or along an edge, like the two faces of a crease, or a
  // flap resting on a face) only touches the other.
  if (s1 != Side::across || s2 != Side::across) return false;
  const Vec3 u = normalize(cross(n1, n2));
  // The segment where a triangle meets the other's plane (its vertices on that plane and the
  // crossings of its edges whose ends lie on opposite sides, from the distances as they
  // are), as its two ends farthest apart along u, the planes' common direction.
  auto segment = [&](const Vec3(&t)[3], const double(&d)[3], Vec3& lo, Vec3& hi) -> bool {
    double a = HUGE_VAL, b = -HUGE_VAL;
    auto take = [&](const Vec3& p) {
      const double s = dot(u, p);
      if (s < a) a = s, lo = p;
      if (s > b) b = s, hi = p;
    };
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      if (d[i] == 0) take(t[i]);
      if ((d[i] > 0 && d[j] < 0) || (d[i] < 0 && d[j] > 0))
        take(t[i] + (t[j] - t[i]) * (d[i] / (d[i] - d[j])));
    }
    return a <= b;
  };
  Vec3 p0, p1, q0, q1;
  if (!segment(t1, du, p0, p1) || !segment(t2, dv, q0, q1)) return false;
  // The two segments overlap along u by more than the rounding, and lie on one line: when
  // the planes are nearly parallel, points within tol of both fill a slab, not a line.
  const double a0 = dot(u, p0), a1 = dot(u, p1), b0 = dot(u, q0), b1 = dot(u, q1);
  const double lo = std::max(a0, b0), hi = std::min(a1, b1);
  if (!(hi > lo + tol)) return false;
  auto at = [&](const Vec3& e0, const Vec3& e1, double a, double b, double s) {
    return b > a ? e0 + (e1 - e0) * ((s - a) / (b - a)) : e0;
  };
  for (const double s : {lo, hi})
    if (length(at(p0, p1, a0, a1, s) - at(q0, q1, b0, b1, s)) > 2 * tol) return false;
  return true;
}

}  // namespace

Box3 crossingTestBox(const TriangleMesh& mesh, uint32_t t, const CrossingTolerance& tolerance) {
  Box3 b;
  for (auto vi : mesh.triangles[t]) b.expand(mesh.vertices[vi]);
  const double g = std::max(tolerance.acrossUlps, tolerance.coplanarUlps) *
                   double(std::numeric_limits<float>::epsilon()) *
                   std::max({std::fabs(b.min.x), std::fabs(b.min.y), std::fabs(b.min.z),
                             std::fabs(b.max.x), std::fabs(b.max.y), std::fabs(b.max.z)});
  b.min = b.min - Vec3{g, g, g};
  b.max = b.max + Vec3{g, g, g};
  return b;
}

size_t countSelfIntersections(const TriangleMesh& mesh) {
  return selfIntersectingPairs(mesh).size();
}

std::vector<std::array<uint32_t, 2>> selfIntersectingPairs(const TriangleMesh& mesh,
                                                           const std::vector<uint32_t>* among,
                                                           const CrossingTolerance& tolerance) {
  std::vector<uint32_t> all;
  if (!among) {
    all.resize(mesh.triangles.size());
    for (uint32_t t = 0; t < all.size(); ++t) all[t] = t;
  }
  const std::vector<uint32_t>& tri = among ? *among : all;
  const size_t nt = tri.size();
  if (nt < 2) return {};
  // Every triangle's box, once.
  std::vector<Box3> boxes(nt);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nt, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t ti = r.begin(); ti != r.end(); ++ti)
                        boxes[ti] = crossingTestBox(mesh, tri[ti], tolerance);
                    });
  Box3 box;
  for (const Box3& b : boxes) {
    box.expand(b.min);
    box.expand(b.max);
  }
  const Vec3 ext = box.size();
  // A uniform grid: every triangle is listed in each cell its bounding box touches, so two
  // triangles whose boxes overlap share a cell whatever the cell size; the size only sets the
  // cost. Start at four average edge lengths (a surface mesh: a few dozen triangles per cell)
  // and grow it while the lists would exceed eight entries per triangle (large CAD faces).
  double avgEdge = 0;
  for (uint32_t t : tri)
    avgEdge += length(mesh.vertices[mesh.triangles[t][1]] - mesh.vertices[mesh.triangles[t][0]]);
  avgEdge /= double(nt);
  const double vol = std::max(ext.x, 1e-30) * std::max(ext.y, 1e-30) * std::max(ext.z, 1e-30);
  const double coarsest = std::max(std::cbrt(vol / double(nt)) * 2.0, avgEdge);
  double cell = std::min(coarsest, 4 * avgEdge);
  if (!(cell > 0)) return {};
  using Span = std::array<int64_t, 6>;
  auto spanOf = [&](const Vec3& lo, const Vec3& hi, double c) -> Span {
    return {
        int64_t(std::floor((lo.x - box.min.x) / c)), int64_t(std::floor((hi.x - box.min.x) / c)),
        int64_t(std::floor((lo.y - box.min.y) / c)), int64_t(std::floor((hi.y - box.min.y) / c)),
        int64_t(std::floor((lo.z - box.min.z) / c)), int64_t(std::floor((hi.z - box.min.z) / c))};
  };
  auto cellsOf = [](const Span& s) {
    return uint64_t(s[1] - s[0] + 1) * uint64_t(s[3] - s[2] + 1) * uint64_t(s[5] - s[4] + 1);
  };
  // Entries per triangle at cell size c; their running sum gives each triangle's place.
  std::vector<uint64_t> first(nt + 1);
  auto count = [&](double c) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, nt, 4096),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t ti = r.begin(); ti != r.end(); ++ti)
                          first[ti + 1] = cellsOf(spanOf(boxes[ti].min, boxes[ti].max, c));
                      });
    first[0] = 0;
    for (size_t ti = 0; ti < nt; ++ti) first[ti + 1] += first[ti];
    return first[nt];
  };
  uint64_t entries = count(cell);
  while (entries > 8 * uint64_t(nt) && cell < coarsest) {
    cell = std::min(coarsest, cell * 2);
    entries = count(cell);
  }
  auto key = [](int64_t i, int64_t j, int64_t k) {
    return (uint64_t(i & 0x1fffff) << 42) | (uint64_t(j & 0x1fffff) << 21) | uint64_t(k & 0x1fffff);
  };
  std::vector<std::pair<uint64_t, uint32_t>> listed(static_cast<size_t>(entries));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nt, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t ti = r.begin(); ti != r.end(); ++ti) {
                        const Span s = spanOf(boxes[ti].min, boxes[ti].max, cell);
                        size_t n = size_t(first[ti]);
                        for (int64_t i = s[0]; i <= s[1]; ++i)
                          for (int64_t j = s[2]; j <= s[3]; ++j)
                            for (int64_t k = s[4]; k <= s[5]; ++k)
                              listed[n++] = {key(i, j, k), uint32_t(ti)};
                      }
                    });
  std::vector<uint64_t>().swap(first);
  tbb::parallel_sort(listed.begin(), listed.end());
  std::vector<size_t> cellStart;
  for (size_t n = 0; n < listed.size(); ++n)
    if (n == 0 || listed[n].first != listed[n - 1].first) cellStart.push_back(n);
  cellStart.push_back(listed.size());
  tbb::enumerable_thread_specific<std::vector<uint64_t>> found;
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, cellStart.size() - 1, 64),
      [&](const tbb::blocked_range<size_t>& r) {
        std::vector<uint64_t>& pairs = found.local();
        std::vector<uint32_t> order;
        for (size_t c = r.begin(); c != r.end(); ++c) {
          // The cell's triangles by their boxes' lowest x, swept: a box starting beyond a's
          // end, and every one after it, misses a's box.
          order.clear();
          for (size_t n = cellStart[c]; n < cellStart[c + 1]; ++n)
            order.push_back(listed[n].second);
          std::sort(order.begin(), order.end(), [&](uint32_t i, uint32_t j) {
            return boxes[i].min.x < boxes[j].min.x || (boxes[i].min.x == boxes[j].min.x && i < j);
          });
          const uint64_t here = listed[cellStart[c]].first;
          for (size_t a = 0; a < order.size(); ++a)
            for (size_t b = a + 1; b < order.size(); ++b) {
              const uint32_t ia = order[a], ib = order[b];
              const Box3 &ba = boxes[ia], &bb = boxes[ib];
              if (ba.max.x < bb.min.x) break;
              if (ba.max.y < bb.min.y || bb.max.y < ba.min.y || ba.max.z < bb.min.z ||
                  bb.max.z < ba.min.z)
                continue;
              // Boxes that overlap share every cell of their overlap: test the pair once, in
              // the overlap's lowest cell.
              const Vec3 lo{std::max(ba.min.x, bb.min.x), std::max(ba.min.y, bb.min.y),
                            std::max(ba.min.z, bb.min.z)};
              const Span o = spanOf(lo, lo, cell);
              if (key(o[0], o[2], o[4]) != here) continue;
              const uint32_t ta = tri[ia], tb = tri[ib];
              const auto& A = mesh.triangles[ta];
              const auto& B = mesh.triangles[tb];
              bool shares = false;
              for (auto x : A)
                for (auto y : B) shares |= (x == y);
              if (shares) continue;
              const Vec3 t1[3] = {mesh.vertices[A[0]], mesh.vertices[A[1]], mesh.vertices[A[2]]};
              const Vec3 t2[3] = {mesh.vertices[B[0]], mesh.vertices[B[1]], mesh.vertices[B[2]]};
              const double ulp = floatUlp(t1, t2);
              if (trianglesIntersect(t1, t2, tolerance.acrossUlps * ulp,
                                     tolerance.coplanarUlps * ulp))
                pairs.push_back((uint64_t(std::min(ta, tb)) << 32) | std::max(ta, tb));
            }
        }
      });
  std::vector<uint64_t> pairs;
  for (const auto& f : found) pairs.insert(pairs.end(), f.begin(), f.end());
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<std::array<uint32_t, 2>> out(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) out[i] = {uint32_t(pairs[i] >> 32), uint32_t(pairs[i])};
  return out;
}

MeshValidation validateMesh(const TriangleMesh& mesh, const std::string& origin,
                            const ValidateOptions& options) {
  MeshValidation r;
  if (mesh.triangles.empty()) throw BadInput(origin + ": the mesh has no triangles");
  size_t nonFinite = 0;
  for (const auto& v : mesh.vertices)
    if (!isFinite(v)) ++nonFinite;
  if (nonFinite) {
    throw BadInput(origin + ": " + std::to_string(nonFinite) +
                   " vertices have NaN or infinite coordinates");
  }
  r.topology = analyzeTopology(mesh);
  const auto& t = r.topology;
  if (!t.closedManifold()) {
    std::ostringstream os;
    os << origin << ": the mesh is not a closed 2-manifold surface:";
    if (t.boundaryEdges)
      os << " " << t.boundaryEdges << " boundary edges in " << t.holes
         << (t.holes == 1 ? " hole" : " holes");
    if (t.boundaryEdges && t.nonManifoldEdges) os << ",";
    if (t.nonManifoldEdges)
      os << " " << t.nonManifoldEdges << " non-manifold edges (shared by more than two triangles)";
    os << ". Close or repair it first (for example with admesh or MeshLab); an open surface has "
          "no inside, so it cannot be compensated.";
    throw BadInput(os.str());
  }
  const Box3 box = mesh.bounds();
  const double diag = length(box.size());
  const double areaTol = 1e-12 * diag * diag;
  for (const auto& tri : mesh.triangles) {
    const double a2 = length(cross(mesh.vertices[tri[1]] - mesh.vertices[tri[0]],
                                   mesh.vertices[tri[2]] - mesh.vertices[tri[0]]));
    if (!(a2 > areaTol)) ++r.degenerateTriangles;
  }
  if (r.degenerateTriangles == mesh.triangles.size())
    throw BadInput(origin + ": every triangle has zero area; the mesh encloses no volume");
  const double sv = mesh.signedVolume();
  r.volume = std::fabs(sv);
  if (!(r.volume > 1e-9 * diag * diag * diag))
    throw BadInput(origin + ": the mesh encloses no volume (signed volume " + std::to_string(sv) +
                   ")");
  r.insideOut = sv < 0;
  if (t.misorientedEdges)
    r.warnings.push_back(std::to_string(t.misorientedEdges) +
                         " edges with inconsistent winding (accepted: the inside is taken from "
                         "the closed surface, not the winding)");
  if (r.insideOut)
    r.warnings.push_back(
        "the mesh is inside out (negative signed volume); accepted, orientation "
        "is ignored");
  if (r.degenerateTriangles)
    r.warnings.push_back(std::to_string(r.degenerateTriangles) +
                         " zero-area triangles (accepted, they bound no volume)");
  if (options.countSelfIntersections) {
    r.selfIntersections = countSelfIntersections(mesh);
    if (r.selfIntersections)
      r.warnings.push_back(std::to_string(r.selfIntersections) +
                           " self-intersecting triangle pairs (accepted: the level set takes the "
                           "union of the enclosed volume)");
  }
  return r;
}

}  // namespace nuoffset
