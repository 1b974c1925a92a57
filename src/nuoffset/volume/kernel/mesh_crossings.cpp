#include "nuoffset/volume/kernel/mesh_crossings.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_set>

#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"

namespace nuoffset::kernel {

std::vector<uint32_t> trianglesMeeting(const TriangleMesh& mesh,
                                       const std::vector<uint32_t>& seeds) {
  if (seeds.empty()) return {};
  auto boxOf = [&](uint32_t t) {
    Box3 b;
    for (uint32_t v : mesh.triangles[t]) b.expand(mesh.vertices[v]);
    return b;
  };
  // The cells (side: the largest seed box's, so a seed touches at most 8) of the seeds,
  // their boxes grown as the untangling test grows them.
  auto seedBox = [&](uint32_t t) { return crossingTestBox(mesh, t, kUnroundedCrossing); };
  Box3 all;
  double side = 0;
  for (uint32_t t : seeds) {
    const Box3 b = seedBox(t);
    all.expand(b.min);
    all.expand(b.max);
    const Vec3 e = b.size();
    side = std::max({side, e.x, e.y, e.z});
  }
  side = std::max(side, 1e-9 * length(all.size()) + 1e-300);
  auto span = [&](const Box3& b, int axis) {
    return std::array<int64_t, 2>{int64_t(std::floor((b.min[axis] - all.min[axis]) / side)),
                                  int64_t(std::floor((b.max[axis] - all.min[axis]) / side))};
  };
  auto key = [](int64_t i, int64_t j, int64_t k) {
    return (uint64_t(i & 0x1fffff) << 42) | (uint64_t(j & 0x1fffff) << 21) | uint64_t(k & 0x1fffff);
  };
  std::unordered_set<uint64_t> cells;
  for (uint32_t t : seeds) {
    const Box3 b = seedBox(t);
    const auto x = span(b, 0), y = span(b, 1), z = span(b, 2);
    for (int64_t i = x[0]; i <= x[1]; ++i)
      for (int64_t j = y[0]; j <= y[1]; ++j)
        for (int64_t k = z[0]; k <= z[1]; ++k) cells.insert(key(i, j, k));
  }
  std::vector<uint32_t> out;
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const Box3 b = boxOf(t);
    if (b.max.x < all.min.x || b.min.x > all.max.x || b.max.y < all.min.y || b.min.y > all.max.y ||
        b.max.z < all.min.z || b.min.z > all.max.z)
      continue;
    const auto x = span(b, 0), y = span(b, 1), z = span(b, 2);
    bool meets = false;
    for (int64_t i = x[0]; i <= x[1] && !meets; ++i)
      for (int64_t j = y[0]; j <= y[1] && !meets; ++j)
        for (int64_t k = z[0]; k <= z[1] && !meets; ++k) meets = cells.count(key(i, j, k)) != 0;
    if (meets) out.push_back(t);
  }
  return out;
}

std::vector<uint32_t> crossingTriangles(const TriangleMesh& mesh, double writtenScale) {
  std::vector<uint32_t> crossing;
  for (const auto& pair :
       selfIntersectingPairs(roundedAsWritten(mesh, writtenScale), nullptr, kWrittenCrossing))
    crossing.insert(crossing.end(), {pair[0], pair[1]});
  return crossing;
}

size_t flipCrossingQuads(TriangleMesh& mesh, size_t quadStart, double writtenScale) {
  std::vector<uint32_t> quads;  // the first half of each quad with a crossing triangle
  for (uint32_t t : crossingTriangles(mesh, writtenScale))
    if (t >= quadStart) quads.push_back(uint32_t(quadStart + (t - quadStart) / 2 * 2));
  std::sort(quads.begin(), quads.end());
  quads.erase(std::unique(quads.begin(), quads.end()), quads.end());
  if (quads.empty()) return 0;
  TriangleMesh stored;
  stored.vertices.resize(mesh.vertices.size());
  tbb::parallel_for(size_t(0), mesh.vertices.size(), [&](size_t v) {
    stored.vertices[v] = roundedToFloat(mesh.vertices[v] * writtenScale);
  });
  stored.triangles.swap(mesh.triangles);
  std::vector<uint32_t> seeds;
  for (uint32_t q : quads) seeds.insert(seeds.end(), {q, q + 1});
  const std::vector<uint32_t> near = trianglesMeeting(stored, seeds);
  auto pairsOf = [&](uint32_t q) {
    size_t n = 0;
    for (const auto& pair : selfIntersectingPairs(stored, &near, kUnroundedCrossing))
      n += pair[0] == q || pair[0] == q + 1 || pair[1] == q || pair[1] == q + 1;
    return n;
  };
  auto normalOf = [&](const std::array<uint32_t, 3>& t) {
    const auto& v = stored.vertices;
    return cross(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]]);
  };
  size_t flipped = 0;
  for (uint32_t q : quads) {
    const size_t before = pairsOf(q);
    if (!before) continue;
    // (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c).
    const auto s = stored.triangles[q], t = stored.triangles[q + 1];
    int i = 0, j = 0;  // the diagonal: s[i] -> s[i + 1], t[j + 1] -> t[j]
    auto findDiagonal = [&] {
      for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
          if (s[i] == t[(j + 1) % 3] && s[(i + 1) % 3] == t[j]) return true;
      return false;
    };
    if (!findDiagonal()) continue;
    const uint32_t a = s[i], b = s[(i + 1) % 3], c = s[(i + 2) % 3], d = t[(j + 2) % 3];
    bool edgeExists = false;  // (c, d) already an edge: the flip would make it non-manifold
    for (uint32_t u : near) {
      const auto& w = stored.triangles[u];
      const bool hasC = w[0] == c || w[1] == c || w[2] == c;
      const bool hasD = w[0] == d || w[1] == d || w[2] == d;
      edgeExists |= hasC && hasD;
    }
    const std::array<uint32_t, 3> s2{c, a, d}, t2{d, b, c};
    const Vec3 quadNormal = normalOf(s) + normalOf(t);
    if (edgeExists || !(dot(normalOf(s2), quadNormal) > 0) || !(dot(normalOf(t2), quadNormal) > 0))
      continue;
    stored.triangles[q] = s2;
    stored.triangles[q + 1] = t2;
    if (pairsOf(q) < before) {
      ++flipped;
    } else {
      stored.triangles[q] = s;
      stored.triangles[q + 1] = t;
    }
  }
  mesh.triangles.swap(stored.triangles);
  return flipped;
}

}  // namespace nuoffset::kernel
