// Defects and repairs of a mesher's output, vertex by vertex: each vertex's corners, the edges
// to its neighbours and the fans they form are examined locally (in parallel), so the cost is
// linear and no global edge map is built.
#include "nuoffset/mesh/repair_mesh.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <vector>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/detail/repair_zero_area.h"
#include "nuoffset/mesh/validate_mesh.h"

namespace nuoffset {

using detail::doubleArea;
using detail::examined;
using detail::removeZeroAreaTriangles;
using detail::VertexCorners;

namespace {

/// Union-find over a vertex's few corners.
struct SmallUnionFind {
  std::vector<uint32_t> parent;
  void reset(size_t n) {
    parent.resize(n);
    std::iota(parent.begin(), parent.end(), 0u);
  }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) { parent[find(a)] = find(b); }
};

/// One use of an edge (v, w) by a corner of v: outgoing (v -> w, the corner's next vertex) or
/// incoming (w -> v, the corner's previous vertex), with the triangle's third vertex.
struct EdgeUse {
  uint32_t w;      ///< the other end
  uint32_t local;  ///< index of the corner in v's list
  uint32_t third;  ///< the triangle's third vertex
  bool outgoing;
};

/// The angle of a triangle's third vertex @a c around the edge from @a a to @a b (a < b by
/// index, so that both ends compute the same value).
double angleAround(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e = b - a;
  const double ee = dot(e, e);
  Vec3 w = c - a;
  w -= e * (ee > 0 ? dot(w, e) / ee : 0.0);
  const Vec3 u1 =
      normalize(std::fabs(e.x) < 0.9 * std::sqrt(ee) ? cross(e, {1, 0, 0}) : cross(e, {0, 1, 0}));
  const Vec3 u2 = normalize(cross(e, u1));
  return std::atan2(dot(w, u2), dot(w, u1));
}

/// What one vertex's corners form: its fans (a fan id per corner) and the defects of its
/// edges (counted on the edges to larger neighbours only, so each edge counts once).
struct VertexAnalysis {
  size_t boundary = 0, nonManifold = 0, misoriented = 0;
  uint32_t fans = 0;
  std::vector<uint32_t> fanOfCorner;  ///< fan id (0 .. fans-1) of each corner of the vertex
};

class VertexExaminer {
 public:
  /// With @a state (a window, see repairWindow), each edge is counted at the end that
  /// settles first; without it, at its smaller end.
  VertexExaminer(const TriangleMesh& m, const VertexCorners& vc,
                 const std::vector<VertexState>* state = nullptr)
      : m_(m), vc_(vc), state_(state) {}

  /// Examine vertex @a v; @a uses and @a uf are scratch space.
  void examine(uint32_t v, VertexAnalysis& out, std::vector<EdgeUse>& uses,
               SmallUnionFind& uf) const {
    const uint32_t begin = vc_.offset[v], n = vc_.offset[v + 1] - begin;
    out.boundary = out.nonManifold = out.misoriented = 0;
    out.fans = 0;
    out.fanOfCorner.assign(n, 0);
    if (n == 0) return;
    uses.clear();
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t c = vc_.corner[begin + i], t = c / 3, k = c % 3;
      const auto& tri = m_.triangles[t];
      const uint32_t next = tri[(k + 1) % 3], prev = tri[(k + 2) % 3];
      if (next != v) uses.push_back({next, i, prev, true});
      if (prev != v) uses.push_back({prev, i, next, false});
    }
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& a, const EdgeUse& b) {
      return a.w != b.w ? a.w < b.w : a.local < b.local;
    });
    uf.reset(n);
    for (size_t i = 0; i < uses.size();) {
      size_t j = i;
      while (j < uses.size() && uses[j].w == uses[i].w) ++j;
      linkEdge(v, &uses[i], j - i, out, uf);
      i = j;
    }
    // Fans: the union-find's roots, numbered in the order of the corners.
    std::vector<uint32_t>& fan = out.fanOfCorner;
    std::vector<uint32_t> rootFan(n, UINT32_MAX);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t r = uf.find(i);
      if (rootFan[r] == UINT32_MAX) rootFan[r] = out.fans++;
      fan[i] = rootFan[r];
    }
  }

 private:
  /// The @a count uses of the edge (v, w): join the corners a sheet connects across it.
  void linkEdge(uint32_t v, EdgeUse* use, size_t count, VertexAnalysis& out,
                SmallUnionFind& uf) const {
    const uint32_t w = use[0].w;
    const bool counts = countsAt(v, w);
    size_t outs = 0;
    for (size_t i = 0; i < count; ++i) outs += use[i].outgoing;
    const size_t ins = count - outs;
    if (count == 1) {
      out.boundary += counts;
      return;
    }
    if (count == 2) {
      if (outs == 1) {
        uf.unite(use[0].local, use[1].local);
      } else {
        out.misoriented += counts;
      }
      return;
    }
    out.nonManifold += counts;
    if (outs != ins) return;  // no consistent pairing: leave the sheets apart
    // Pair the uses across the solid's wedges: sorted by angle around the edge (oriented from
    // the smaller vertex index to the larger), a face whose solid side is counter-clockwise
    // joins the next face, whose solid side is clockwise.
    const uint32_t lo = std::min(v, w), hi = std::max(v, w);
    const Vec3 &a = m_.vertices[lo], &b = m_.vertices[hi];
    struct Around {
      double angle;
      bool solidCcw;
      uint32_t local;
    };
    std::vector<Around> around(count);
    for (size_t i = 0; i < count; ++i) {
      // The use's direction along lo -> hi: forward faces have their solid side clockwise.
      const bool fromLo = use[i].outgoing == (v == lo);
      around[i] = {angleAround(a, b, m_.vertices[use[i].third]), !fromLo, use[i].local};
    }
    std::sort(around.begin(), around.end(),
              [](const Around& x, const Around& y) { return x.angle < y.angle; });
    for (size_t i = 0; i < count; ++i) {
      const Around& x = around[i];
      const Around& y = around[(i + 1) % count];
      if (x.solidCcw && !y.solidCcw) uf.unite(x.local, y.local);
    }
  }

  /// Whether the edge (v, w) is counted at v: once per edge, at its smaller end, or in a
  /// window at the end examined first (w not yet examined, or both settling and v the
  /// smaller).
  bool countsAt(uint32_t v, uint32_t w) const {
    if (!state_) return v < w;
    const VertexState sw = (*state_)[w];
    return sw == VertexState::open || sw == VertexState::complete ||
           (sw == VertexState::settling && v < w);
  }

  const TriangleMesh& m_;
  const VertexCorners& vc_;
  const std::vector<VertexState>* state_;
};

bool settling(const std::vector<VertexState>* state, uint32_t v) {
  return !state || (*state)[v] == VertexState::settling;
}

double zeroAreaTolerance(const TriangleMesh& m) {
  return nuoffset::zeroAreaTolerance(m.bounds());
}

/// Examine every vertex (with @a state, every settling one) in parallel; @a visit(v,
/// analysis) is called for each (any thread).
template <class Visit>
void examineVertices(const TriangleMesh& m, const VertexCorners& vc, Visit&& visit,
                     const std::vector<VertexState>* state = nullptr) {
  const VertexExaminer ex(m, vc, state);
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(m.vertices.size()), 4096),
                    [&](const tbb::blocked_range<uint32_t>& r) {
                      VertexAnalysis a;
                      std::vector<EdgeUse> uses;
                      SmallUnionFind uf;
                      for (uint32_t v = r.begin(); v != r.end(); ++v) {
                        if (!settling(state, v)) continue;
                        ex.examine(v, a, uses, uf);
                        visit(v, a);
                      }
                    });
}

/// Give every fan of a vertex beyond its first its own copy of the vertex; with
/// @a separation > 0 (mesh units) move every copy that far (at most a quarter of the way)
/// toward the centroid of its fan's other vertices, into its own sheet.
/// With @a state, only settling vertices, and each copy settles with them.
void splitPinchedVertices(TriangleMesh& m, double separation, MeshRepair& rep,
                          std::vector<VertexState>* state = nullptr) {
  const VertexCorners vc(m);
  struct Split {
    uint32_t v;
    std::vector<uint32_t> fanOfCorner;
    uint32_t fans;
  };
  tbb::combinable<std::vector<Split>> found;
  examineVertices(
      m, vc,
      [&](uint32_t v, const VertexAnalysis& a) {
        if (a.fans > 1) found.local().push_back({v, a.fanOfCorner, a.fans});
      },
      state);
  std::vector<Split> splits;
  found.combine_each(
      [&](const std::vector<Split>& s) { splits.insert(splits.end(), s.begin(), s.end()); });
  std::sort(splits.begin(), splits.end(), [](const Split& a, const Split& b) { return a.v < b.v; });
  std::vector<Vec3> sum;
  std::vector<uint32_t> count;
  for (const Split& s : splits) {
    const Vec3 p = m.vertices[s.v];
    const uint32_t first = uint32_t(m.vertices.size());
    for (uint32_t f = 1; f < s.fans; ++f) m.vertices.push_back(p);
    if (state) state->resize(m.vertices.size(), VertexState::settling);
    rep.splitVertices += s.fans - 1;
    const uint32_t begin = vc.offset[s.v];
    sum.assign(s.fans, Vec3{});
    count.assign(s.fans, 0);
    for (uint32_t i = 0; i < s.fanOfCorner.size(); ++i) {
      const uint32_t f = s.fanOfCorner[i];
      const uint32_t c = vc.corner[begin + i];
      const auto& tri = m.triangles[c / 3];
      sum[f] += m.vertices[tri[(c % 3 + 1) % 3]] + m.vertices[tri[(c % 3 + 2) % 3]];
      count[f] += 2;
      if (f != 0) m.triangles[c / 3][c % 3] = first + f - 1;
    }
    if (!(separation > 0)) continue;
    for (uint32_t f = 0; f < s.fans; ++f) {
      const Vec3 toward = sum[f] / double(count[f]) - p;
      const double len = length(toward);
      if (!(len > 0)) continue;
      m.vertices[f == 0 ? s.v : first + f - 1] =
          p + toward * (std::min(separation, 0.25 * len) / len);
    }
  }
}

/// Vertices no triangle uses are dropped (merging leaves them behind), with their @a state.
void dropUnusedVertices(TriangleMesh& m, std::vector<VertexState>* state = nullptr) {
  std::vector<uint32_t> index(m.vertices.size(), UINT32_MAX);
  for (const auto& t : m.triangles)
    for (uint32_t v : t) index[v] = 0;
  uint32_t n = 0;
  for (uint32_t v = 0; v < m.vertices.size(); ++v)
    if (index[v] == 0) {
      m.vertices[n] = m.vertices[v];
      if (state) (*state)[n] = (*state)[v];
      index[v] = n++;
    }
  if (n == m.vertices.size()) return;
  m.vertices.resize(n);
  if (state) state->resize(n);
  for (auto& t : m.triangles)
    for (uint32_t& v : t) v = index[v];
}

}  // namespace

std::string MeshDefects::describe() const {
  std::ostringstream os;
  auto item = [&](size_t n, const char* one, const char* many) {
    if (!n) return;
    if (os.tellp() > 0) os << ", ";
    os << n << " " << (n == 1 ? one : many);
  };
  item(boundaryEdges, "boundary edge", "boundary edges");
  item(nonManifoldEdges, "non-manifold edge", "non-manifold edges");
  item(misorientedEdges, "misoriented edge", "misoriented edges");
  item(nonManifoldVertices, "non-manifold vertex", "non-manifold vertices");
  item(zeroAreaTriangles, "zero-area triangle", "zero-area triangles");
  item(selfIntersections, "self-intersecting triangle pair", "self-intersecting triangle pairs");
  return os.tellp() > 0 ? os.str() : "no defects";
}

void requireWritable(const MeshRepair& repair, const std::string& path) {
  if (!repair.after.any()) return;
  const char* why = repair.after.repairable()
                        ? " that the repair could not remove"
                        : " (the repair moves no geometry, so it does not untangle a fold)";
  throw MeshRefused(path + ": not written: the mesh has " + repair.after.describe() + why +
                        " (before the repair: " + repair.before.describe() + ")",
                    repair);
}

namespace {

/// findDefects' topology and zero-area counts (over a window's settling vertices and ready
/// triangles with @a state).
MeshDefects localDefects(const TriangleMesh& m, double tol, const std::vector<VertexState>* state) {
  MeshDefects d;
  const VertexCorners vc(m);
  struct Counts {
    size_t boundary = 0, nonManifold = 0, misoriented = 0, pinched = 0;
  };
  tbb::combinable<Counts> counts;
  examineVertices(
      m, vc,
      [&](uint32_t, const VertexAnalysis& a) {
        Counts& c = counts.local();
        c.boundary += a.boundary;
        c.nonManifold += a.nonManifold;
        c.misoriented += a.misoriented;
        c.pinched += a.fans > 1;
      },
      state);
  counts.combine_each([&](const Counts& c) {
    d.boundaryEdges += c.boundary;
    d.nonManifoldEdges += c.nonManifold;
    d.misorientedEdges += c.misoriented;
    d.nonManifoldVertices += c.pinched;
  });
  for (const auto& t : m.triangles)
    d.zeroAreaTriangles += !(doubleArea(m, t) > tol) && examined(state, t);
  return d;
}

}  // namespace

MeshDefects findDefects(const TriangleMesh& m, bool countSelf) {
  MeshDefects d = localDefects(m, zeroAreaTolerance(m), nullptr);
  if (countSelf) {
    d.selfIntersections = countSelfIntersections(m);
    d.selfIntersectionsCounted = true;
  }
  return d;
}

MeshRepair repairMesh(TriangleMesh& m, double separation, bool countSelf) {
  MeshRepair rep;
  rep.before = findDefects(m, countSelf);
  if (!rep.before.repairable()) {
    rep.after = rep.before;
    return rep;
  }
  if (rep.before.zeroAreaTriangles) removeZeroAreaTriangles(m, rep, zeroAreaTolerance(m));
  splitPinchedVertices(m, separation, rep);
  dropUnusedVertices(m);
  rep.after = findDefects(m, countSelf);
  return rep;
}

double zeroAreaTolerance(const Box3& bounds) {
  const double diag = length(bounds.size());
  return 1e-12 * diag * diag;
}

MeshDefects findWindowDefects(const TriangleMesh& window, const std::vector<VertexState>& state,
                              double zeroAreaTol) {
  return localDefects(window, zeroAreaTol, &state);
}

void dropUnusedWindowVertices(TriangleMesh& window, std::vector<VertexState>& state) {
  dropUnusedVertices(window, &state);
}

void repairWindow(TriangleMesh& window, std::vector<VertexState>& state, double separation,
                  double zeroAreaTol, MeshRepair& rep) {
  removeZeroAreaTriangles(window, rep, zeroAreaTol, &state);
  splitPinchedVertices(window, separation, rep, &state);
  dropUnusedVertices(window, &state);
}

TriangleMesh roundedAsWritten(const TriangleMesh& mesh, double scale) {
  TriangleMesh out = mesh;
  for (Vec3& v : out.vertices) v = roundedToFloat(v * scale);
  weldExactDuplicates(out);
  return out;
}

}  // namespace nuoffset
