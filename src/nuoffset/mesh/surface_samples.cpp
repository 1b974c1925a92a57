#include "nuoffset/mesh/surface_samples.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace nuoffset {

std::vector<SurfacePoint> sampleSurface(const TriangleMesh& mesh, double spacing,
                                        size_t maxSamples) {
  const double area = mesh.area();
  // n(n+1)/2 points per triangle of edge ~ n * spacing: about area / (0.43 spacing^2) in all.
  if (maxSamples > 0 && area / (0.43 * spacing * spacing) > double(maxSamples))
    spacing = std::sqrt(area / (0.43 * double(maxSamples)));
  std::vector<SurfacePoint> out;
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3 a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    const Vec3 cr = cross(b - a, c - a);
    const double triArea = 0.5 * length(cr);
    if (!(triArea > 0)) continue;
    const Vec3 n = cr / (2 * triArea);
    const double longest = std::max({length(b - a), length(c - b), length(a - c)});
    const int k = std::max(1, int(std::ceil(longest / spacing)));
    // Barycentric lattice points strictly inside: (i + 1/3, j + 1/3) / k for i + j < k.
    std::vector<Vec3> pts;
    for (int i = 0; i < k; ++i)
      for (int j = 0; i + j < k; ++j) {
        const double u = (i + 1.0 / 3) / k, v = (j + 1.0 / 3) / k;
        pts.push_back(a + (b - a) * u + (c - a) * v);
        if (i + j + 1 < k) {  // the flipped sub-triangle's centroid
          const double u2 = (i + 2.0 / 3) / k, v2 = (j + 2.0 / 3) / k;
          pts.push_back(a + (b - a) * u2 + (c - a) * v2);
        }
      }
    const double w = triArea / double(pts.size());
    for (const Vec3& p : pts) out.push_back({p, n, w, t});
  }
  return out;
}

namespace {
double pointSegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return length(p - (a + ab * t));
}
}  // namespace

std::vector<double> distanceToConvexEdges(const TriangleMesh& mesh,
                                          const std::vector<SurfacePoint>& points,
                                          double maxDistance, double featureDegrees) {
  // Feature edges: pair up half-edges by their vertex pair.
  struct Half {
    uint32_t tri, opposite;
  };
  std::unordered_map<uint64_t, std::vector<Half>> edges;
  auto key = [](uint32_t a, uint32_t b) {
    return (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
  };
  for (uint32_t t = 0; t < mesh.triangles.size(); ++t)
    for (int e = 0; e < 3; ++e) {
      const auto& tri = mesh.triangles[t];
      edges[key(tri[e], tri[(e + 1) % 3])].push_back({t, tri[(e + 2) % 3]});
    }
  auto normal = [&](uint32_t t) {
    const auto& tri = mesh.triangles[t];
    return normalize(cross(mesh.vertices[tri[1]] - mesh.vertices[tri[0]],
                           mesh.vertices[tri[2]] - mesh.vertices[tri[0]]));
  };
  const double cosFeature = std::cos(featureDegrees * M_PI / 180);
  std::vector<std::array<Vec3, 2>> convex;
  for (const auto& [k, halves] : edges) {
    if (halves.size() != 2) continue;
    const Vec3 n0 = normal(halves[0].tri), n1 = normal(halves[1].tri);
    if (dot(n0, n1) > cosFeature) continue;
    const Vec3 a = mesh.vertices[uint32_t(k >> 32)], b = mesh.vertices[uint32_t(k)];
    // Convex: the other triangle's far vertex lies behind this triangle's plane.
    if (dot(mesh.vertices[halves[1].opposite] - a, n0) < 0) convex.push_back({a, b});
  }
  std::vector<double> out(points.size(), maxDistance);
  if (convex.empty()) return out;
  // Bucket edge segments in a hash grid of cell 2 maxDistance, registered every half cell:
  // a point within maxDistance of a segment is within 0.75 cell of a registered sample, so
  // in a neighbouring cell.
  const double cell = std::max(2 * maxDistance, 1e-12);
  auto cellOf = [&](double v) { return int64_t(std::floor(v / cell)); };
  auto hash = [](int64_t x, int64_t y, int64_t z) {
    return uint64_t(x * 73856093) ^ uint64_t(y * 19349663) ^ uint64_t(z * 83492791);
  };
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  for (uint32_t i = 0; i < convex.size(); ++i) {
    const Vec3 &a = convex[i][0], &b = convex[i][1];
    const int steps = std::max(1, int(std::ceil(2 * length(b - a) / cell)));
    std::vector<uint64_t> seen;
    for (int s = 0; s <= steps; ++s) {
      const Vec3 p = a + (b - a) * (double(s) / steps);
      const uint64_t h = hash(cellOf(p.x), cellOf(p.y), cellOf(p.z));
      if (std::find(seen.begin(), seen.end(), h) != seen.end()) continue;
      seen.push_back(h);
      grid[h].push_back(i);
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i].position;
    const int64_t cx = cellOf(p.x), cy = cellOf(p.y), cz = cellOf(p.z);
    double best = maxDistance;
    for (int64_t x = cx - 1; x <= cx + 1; ++x)
      for (int64_t y = cy - 1; y <= cy + 1; ++y)
        for (int64_t z = cz - 1; z <= cz + 1; ++z) {
          auto it = grid.find(hash(x, y, z));
          if (it == grid.end()) continue;
          for (uint32_t e : it->second)
            best = std::min(best, pointSegmentDistance(p, convex[e][0], convex[e][1]));
        }
    out[i] = best;
  }
  return out;
}

}  // namespace nuoffset
