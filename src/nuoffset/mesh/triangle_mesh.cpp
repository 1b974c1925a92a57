#include "nuoffset/mesh/triangle_mesh.h"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace nuoffset {

Box3 TriangleMesh::bounds() const {
  Box3 b;
  for (const auto& v : vertices) b.expand(v);
  return b;
}

double TriangleMesh::signedVolume() const {
  // Sum of tetrahedra against a reference point near the mesh (reduces cancellation).
  const Vec3 o = vertices.empty() ? Vec3{} : bounds().center();
  double v6 = 0;
  for (const auto& t : triangles) {
    const Vec3 a = vertices[t[0]] - o, b = vertices[t[1]] - o, c = vertices[t[2]] - o;
    v6 += dot(a, cross(b, c));
  }
  return v6 / 6.0;
}

double TriangleMesh::area() const {
  double a2 = 0;
  for (const auto& t : triangles)
    a2 += length(cross(vertices[t[1]] - vertices[t[0]], vertices[t[2]] - vertices[t[0]]));
  return 0.5 * a2;
}

void TriangleMesh::scale(double s) {
  for (auto& v : vertices) v *= s;
}

void TriangleMesh::flip() {
  for (auto& t : triangles) std::swap(t[1], t[2]);
}

namespace {
struct UnionFind {
  std::vector<uint32_t> p;
  explicit UnionFind(size_t n) : p(n) { std::iota(p.begin(), p.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) { p[find(a)] = find(b); }
};
}  // namespace

MeshTopology analyzeTopology(const TriangleMesh& mesh) {
  MeshTopology topo;
  // Directed half-edges keyed by (min, max) vertex; value: count and orientation balance.
  struct EdgeUse {
    uint32_t count = 0;
    int32_t forward = 0;  // uses as (min -> max) minus uses as (max -> min)
    uint32_t firstTri = 0;
  };
  std::unordered_map<uint64_t, EdgeUse> edges;
  edges.reserve(mesh.triangles.size() * 2);
  UnionFind shells(mesh.triangles.size());
  for (uint32_t ti = 0; ti < mesh.triangles.size(); ++ti) {
    const auto& t = mesh.triangles[ti];
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = t[e], b = t[(e + 1) % 3];
      if (a == b) continue;  // collapsed edge of a degenerate triangle
      const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, inserted] = edges.try_emplace(key);
      if (inserted)
        it->second.firstTri = ti;
      else
        shells.unite(ti, it->second.firstTri);
      it->second.count++;
      it->second.forward += a < b ? 1 : -1;
    }
  }
  UnionFind loops(mesh.vertices.size());
  std::vector<uint32_t> boundaryVerts;
  for (const auto& [key, use] : edges) {
    if (use.count == 1) {
      ++topo.boundaryEdges;
      const uint32_t a = uint32_t(key >> 32), b = uint32_t(key & 0xffffffffu);
      loops.unite(a, b);
      boundaryVerts.push_back(a);
    } else if (use.count > 2) {
      ++topo.nonManifoldEdges;
    } else if (use.forward != 0) {
      ++topo.misorientedEdges;
    }
  }
  std::vector<uint32_t> roots;
  for (uint32_t v : boundaryVerts) roots.push_back(loops.find(v));
  std::sort(roots.begin(), roots.end());
  topo.holes = size_t(std::unique(roots.begin(), roots.end()) - roots.begin());
  std::vector<uint32_t> shellRoots;
  for (uint32_t ti = 0; ti < mesh.triangles.size(); ++ti) shellRoots.push_back(shells.find(ti));
  std::sort(shellRoots.begin(), shellRoots.end());
  topo.components = size_t(std::unique(shellRoots.begin(), shellRoots.end()) - shellRoots.begin());
  return topo;
}

size_t weldExactDuplicates(TriangleMesh& mesh) {
  const size_t n = mesh.vertices.size();
  auto bits = [](double d) {
    if (d == 0.0) d = 0.0;  // fold -0 into +0
    uint64_t u;
    std::memcpy(&u, &d, sizeof u);
    return u;
  };
  // Every vertex's coordinate bits with its index, sorted: equal points are adjacent, the
  // first-listed one first.
  struct Entry {
    uint64_t x, y, z;
    uint32_t index;
    bool samePoint(const Entry& o) const { return x == o.x && y == o.y && z == o.z; }
    bool operator<(const Entry& o) const {
      if (x != o.x) return x < o.x;
      if (y != o.y) return y < o.y;
      if (z != o.z) return z < o.z;
      return index < o.index;
    }
  };
  std::vector<Entry> sorted(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        const Vec3& v = mesh.vertices[i];
                        sorted[i] = {bits(v.x), bits(v.y), bits(v.z), uint32_t(i)};
                      }
                    });
  tbb::parallel_sort(sorted.begin(), sorted.end());
  std::vector<uint32_t> first(n);  // each vertex's first-listed equal
  for (size_t k = 0; k < n; ++k)
    first[sorted[k].index] =
        k && sorted[k].samePoint(sorted[k - 1]) ? first[sorted[k - 1].index] : sorted[k].index;
  std::vector<Entry>().swap(sorted);
  // The kept vertices in the order of their first use, as they were listed.
  std::vector<uint32_t> remap(n);
  std::vector<Vec3> unique;
  unique.reserve(n);
  for (uint32_t i = 0; i < n; ++i) {
    if (first[i] == i) {
      remap[i] = uint32_t(unique.size());
      unique.push_back(mesh.vertices[i]);
    } else {
      remap[i] = remap[first[i]];
    }
  }
  const size_t removed = n - unique.size();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.triangles.size(), 1 << 14),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t t = r.begin(); t != r.end(); ++t)
                        for (auto& i : mesh.triangles[t]) i = remap[i];
                    });
  mesh.vertices = std::move(unique);
  return removed;
}

}  // namespace nuoffset
