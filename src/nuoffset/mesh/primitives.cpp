#include "nuoffset/mesh/primitives.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace nuoffset {

TriangleMesh makeBox(const Vec3& c, const Vec3& s, double deg) {
  TriangleMesh m;
  const double t = deg * M_PI / 180, ct = std::cos(t), st = std::sin(t);
  for (int i = 0; i < 8; ++i) {
    const double x = (i & 1 ? 0.5 : -0.5) * s.x, y = (i & 2 ? 0.5 : -0.5) * s.y,
                 z = (i & 4 ? 0.5 : -0.5) * s.z;
    m.vertices.push_back({c.x + ct * x - st * y, c.y + st * x + ct * y, c.z + z});
  }
  // Outward, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TriangleMesh makeFrame(const Vec3& c, const Vec3& s, double hole) {
  TriangleMesh m;
  // Vertex (ring r: 0 outer, 1 inner; corner q counter-clockwise; level z: 0 bottom, 1 top).
  const double hx[2] = {0.5 * s.x, 0.5 * hole}, hy[2] = {0.5 * s.y, 0.5 * hole};
  const int qx[4] = {-1, 1, 1, -1}, qy[4] = {-1, -1, 1, 1};
  auto id = [](int r, int q, int z) { return uint32_t(z * 8 + r * 4 + q); };
  for (int z = 0; z < 2; ++z)
    for (int r = 0; r < 2; ++r)
      for (int q = 0; q < 4; ++q)
        m.vertices.push_back(
            {c.x + qx[q] * hx[r], c.y + qy[q] * hy[r], c.z + (z ? 0.5 : -0.5) * s.z});
  auto quad = [&](uint32_t a, uint32_t b, uint32_t cc, uint32_t d) {  // a,b,c,d counter-clockwise
    m.triangles.push_back({a, b, cc});
    m.triangles.push_back({a, cc, d});
  };
  for (int q = 0; q < 4; ++q) {
    const int n = (q + 1) % 4;
    quad(id(0, q, 0), id(0, n, 0), id(0, n, 1), id(0, q, 1));  // outer wall, faces out
    quad(id(1, n, 0), id(1, q, 0), id(1, q, 1), id(1, n, 1));  // hole wall, faces the axis
    quad(id(0, q, 1), id(0, n, 1), id(1, n, 1), id(1, q, 1));  // top ring, faces up
    quad(id(0, n, 0), id(0, q, 0), id(1, q, 0), id(1, n, 0));  // bottom ring, faces down
  }
  return m;
}

TriangleMesh makePlateWithHoles(const Vec3& c, const Vec3& s, int cols, int rows, double holeRadius,
                                int perSide) {
  if (cols < 1 || rows < 1 || perSide < 1)
    throw std::invalid_argument("makePlateWithHoles: cols, rows and perSide must be >= 1");
  const double w = s.x / cols, h = s.y / rows;  // cell sides, world units
  if (!(holeRadius > 0) || !(holeRadius < 0.5 * std::min(w, h)))
    throw std::invalid_argument("makePlateWithHoles: the hole radius must be in (0, " +
                                std::to_string(0.5 * std::min(w, h)) + ")");
  TriangleMesh m;
  const int n = perSide;
  const double x0 = c.x - 0.5 * s.x, y0 = c.y - 0.5 * s.y;
  const double zs[2] = {c.z - 0.5 * s.z, c.z + 0.5 * s.z};
  // Cell-boundary vertices on the lattice of side pieces (ix, iy), one per level, shared by
  // the cells that meet there.
  std::map<std::array<int, 3>, uint32_t> lattice;
  auto boundary = [&](int ix, int iy, int level) {
    auto [it, fresh] = lattice.try_emplace({ix, iy, level}, uint32_t(m.vertices.size()));
    if (fresh) m.vertices.push_back({x0 + ix * w / n, y0 + iy * h / n, zs[level]});
    return it->second;
  };
  auto quad = [&](uint32_t a, uint32_t b, uint32_t cc, uint32_t d) {  // counter-clockwise
    m.triangles.push_back({a, b, cc});
    m.triangles.push_back({a, cc, d});
  };
  // Lattice position of ring point k of the ring (ix0, iy0) .. (ix0 + nx, iy0 + ny),
  // counter-clockwise from its lower-left corner.
  auto ringPoint = [](int k, int ix0, int iy0, int nx, int ny) -> std::array<int, 2> {
    if (k < nx) return {ix0 + k, iy0};
    if ((k -= nx) < ny) return {ix0 + nx, iy0 + k};
    if ((k -= ny) < nx) return {ix0 + nx - k, iy0 + ny};
    return {ix0, iy0 + ny - (k - nx)};
  };
  const int ring = 4 * n;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      const double cx = x0 + (i + 0.5) * w, cy = y0 + (j + 0.5) * h;
      std::vector<uint32_t> outer[2], hole[2];
      for (int level = 0; level < 2; ++level) {
        outer[level].resize(ring + 1);
        hole[level].resize(ring + 1);
      }
      for (int k = 0; k < ring; ++k) {
        const auto p = ringPoint(k, i * n, j * n, n, n);
        for (int level = 0; level < 2; ++level) outer[level][k] = boundary(p[0], p[1], level);
        const Vec3& b = m.vertices[outer[0][k]];
        const double dx = b.x - cx, dy = b.y - cy, len = std::hypot(dx, dy);
        for (int level = 0; level < 2; ++level) {
          hole[level][k] = uint32_t(m.vertices.size());
          m.vertices.push_back({cx + holeRadius * dx / len, cy + holeRadius * dy / len, zs[level]});
        }
      }
      for (int level = 0; level < 2; ++level) {
        outer[level][ring] = outer[level][0];
        hole[level][ring] = hole[level][0];
      }
      for (int k = 0; k < ring; ++k) {
        quad(outer[1][k], outer[1][k + 1], hole[1][k + 1], hole[1][k]);  // top, faces up
        quad(hole[0][k], hole[0][k + 1], outer[0][k + 1], outer[0][k]);  // bottom, faces down
        quad(hole[0][k + 1], hole[0][k], hole[1][k], hole[1][k + 1]);  // hole wall, faces its axis
      }
    }
  const int nx = cols * n, ny = rows * n;
  for (int k = 0; k < 2 * (nx + ny); ++k) {  // the outer wall, faces out
    const auto p = ringPoint(k, 0, 0, nx, ny), q = ringPoint(k + 1, 0, 0, nx, ny);
    quad(boundary(p[0], p[1], 0), boundary(q[0], q[1], 0), boundary(q[0], q[1], 1),
         boundary(p[0], p[1], 1));
  }
  return m;
}

TriangleMesh makeSphere(const Vec3& c, double r, int subdivisions) {
  const double p = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, p, 0},  {1, p, 0},  {-1, -p, 0}, {1, -p, 0}, {0, -1, p},  {0, 1, p},
                         {0, -1, -p}, {0, 1, -p}, {p, 0, -1},  {p, 0, 1},  {-p, 0, -1}, {-p, 0, 1}};
  for (auto& x : v) x = normalize(x);
  std::vector<std::array<uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const std::pair<uint32_t, uint32_t> key(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(normalize(v[a] + v[b]));
      return mid[key] = uint32_t(v.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> g;
    g.reserve(f.size() * 4);
    for (const auto& t : f) {
      const uint32_t a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), d = midpoint(t[2], t[0]);
      g.push_back({t[0], a, d});
      g.push_back({t[1], b, a});
      g.push_back({t[2], d, b});
      g.push_back({a, b, d});
    }
    f.swap(g);
  }
  TriangleMesh m;
  m.vertices.reserve(v.size());
  for (const auto& x : v) m.vertices.push_back(c + x * r);
  m.triangles = std::move(f);
  return m;
}

}  // namespace nuoffset
