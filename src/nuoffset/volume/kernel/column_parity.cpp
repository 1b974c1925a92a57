#include "nuoffset/volume/kernel/column_parity.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

namespace nuoffset::kernel {

namespace {

using i128 = __int128;

constexpr int kFixedBits = 20;  ///< projected vertices are rounded to 2^-20 voxel

/// A projected vertex in fixed point (2^-20 voxel) and its z (index space).
struct FixedPoint {
  int64_t x, y;
  double z;
};

constexpr int64_t kFixedOne = int64_t(1) << kFixedBits;

/// Floor and ceiling of a fixed-point coordinate in whole voxels (no shifts of negative
/// values: undefined before C++20).
int64_t floorVoxel(int64_t v) {
  return v >= 0 ? v / kFixedOne : -((-v + kFixedOne - 1) / kFixedOne);
}
int64_t ceilVoxel(int64_t v) {
  return -floorVoxel(-v);
}

/// Twice the signed area of (a, b, p): > 0 when p lies left of a -> b.
i128 edgeFunction(const FixedPoint& a, const FixedPoint& b, int64_t px, int64_t py) {
  return i128(b.x - a.x) * i128(py - a.y) - i128(b.y - a.y) * i128(px - a.x);
}

/// Whether the column point moved by (ε, ε·δ) lies strictly left of a -> b, given the edge
/// function @a e at the point itself.
bool leftOfPerturbed(i128 e, const FixedPoint& a, const FixedPoint& b) {
  if (e != 0) return e > 0;
  if (b.y != a.y) return b.y < a.y;  // d e / d x = -(b.y - a.y)
  return b.x > a.x;                  // d e / d y = b.x - a.x
}

/// Visit every column (x, y) of [x0, x1] x [y0, y1] that triangle @a t's projection covers
/// (counter-clockwise first) with the z of its plane there.
template <typename Visit>
void rasterize(FixedPoint a, FixedPoint b, FixedPoint c, int64_t x0, int64_t y0, int64_t x1,
               int64_t y1, const Visit& visit) {
  i128 area = edgeFunction(a, b, c.x, c.y);
  if (area == 0) return;  // seen edge-on: no column crosses it
  if (area < 0) {
    std::swap(b, c);
    area = -area;
  }
  const int64_t cx0 = std::max(x0, ceilVoxel(std::min({a.x, b.x, c.x})));
  const int64_t cx1 = std::min(x1, floorVoxel(std::max({a.x, b.x, c.x})));
  const int64_t cy0 = std::max(y0, ceilVoxel(std::min({a.y, b.y, c.y})));
  const int64_t cy1 = std::min(y1, floorVoxel(std::max({a.y, b.y, c.y})));
  const double inv = 1.0 / double(area);
  for (int64_t y = cy0; y <= cy1; ++y) {
    const int64_t py = y * kFixedOne;
    for (int64_t x = cx0; x <= cx1; ++x) {
      const int64_t px = x * kFixedOne;
      const i128 ea = edgeFunction(b, c, px, py);  // weight of a
      if (!leftOfPerturbed(ea, b, c)) continue;
      const i128 eb = edgeFunction(c, a, px, py);
      if (!leftOfPerturbed(eb, c, a)) continue;
      const i128 ec = edgeFunction(a, b, px, py);
      if (!leftOfPerturbed(ec, a, b)) continue;
      const double z = (double(ea) * a.z + double(eb) * b.z + double(ec) * c.z) * inv;
      visit(x, y, z);
    }
  }
}

}  // namespace

ColumnParity::ColumnParity(const TriangleMesh& mesh, double voxelSize, double zOffset, int64_t x0,
                           int64_t y0, int64_t x1, int64_t y1)
    : x0_(x0),
      y0_(y0),
      nx_(std::max<int64_t>(0, x1 - x0 + 1)),
      ny_(std::max<int64_t>(0, y1 - y0 + 1)) {
  const size_t columns = size_t(nx_) * size_t(ny_);
  start_.assign(columns + 1, 0);
  if (columns == 0) return;
  const double invDx = 1.0 / voxelSize;
  // The voxelizer's index-space coordinates (IndexSpaceMesh), then fixed point: exact, since
  // scaling by a power of two is.
  std::vector<FixedPoint> fixed(mesh.vertices.size());
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, fixed.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) {
          const Vec3& p = mesh.vertices[i];
          fixed[i] = {std::llround(std::ldexp(p.x * invDx, kFixedBits)),
                      std::llround(std::ldexp(p.y * invDx, kFixedBits)), (p.z - zOffset) * invDx};
        }
      });
  std::unique_ptr<std::atomic<uint32_t>[]> count(new std::atomic<uint32_t>[columns]);
  for (size_t c = 0; c < columns; ++c) count[c].store(0, std::memory_order_relaxed);
  auto eachTriangle = [&](const auto& visit) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh.triangles.size(), 1024),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t t = r.begin(); t != r.end(); ++t) {
                          const auto& tri = mesh.triangles[t];
                          rasterize(fixed[tri[0]], fixed[tri[1]], fixed[tri[2]], x0_, y0_, x1, y1,
                                    visit);
                        }
                      });
  };
  auto columnOf = [&](int64_t x, int64_t y) {
    return size_t(y - y0_) * size_t(nx_) + size_t(x - x0_);
  };
  eachTriangle([&](int64_t x, int64_t y, double) {
    count[columnOf(x, y)].fetch_add(1, std::memory_order_relaxed);
  });
  for (size_t c = 0; c < columns; ++c) {
    start_[c + 1] = start_[c] + count[c].load(std::memory_order_relaxed);
    count[c].store(0, std::memory_order_relaxed);
  }
  z_.resize(start_[columns]);
  eachTriangle([&](int64_t x, int64_t y, double z) {
    const size_t c = columnOf(x, y);
    z_[start_[c] + count[c].fetch_add(1, std::memory_order_relaxed)] = z;
  });
  tbb::parallel_for(tbb::blocked_range<size_t>(0, columns, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      for (size_t c = r.begin(); c != r.end(); ++c)
                        std::sort(z_.begin() + start_[c], z_.begin() + start_[c + 1]);
                    });
}

}  // namespace nuoffset::kernel
