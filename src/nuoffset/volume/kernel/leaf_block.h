/// @file leaf_block.h
/// @brief (internal, volume/) A dense copy of a level set around one leaf, and the reach of a
/// cure shape that sizes it. OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "nuoffset/detail/trilinear.h"
#include "nuoffset/geometry.h"
#include "nuoffset/shape/cure_shape.h"

namespace nuoffset::kernel {

using LeafT = openvdb::FloatTree::LeafNodeType;
using InputAccessor = openvdb::tree::ValueAccessor<const openvdb::FloatTree>;

/// Twice the central-difference gradient of @a acc's grid at voxel @a c (grid values per
/// voxel, i.e. world units per voxel for a level set in world units).
inline Vec3 centralDifference(const InputAccessor& acc, const openvdb::Coord& c) {
  return {acc.getValue(c.offsetBy(1, 0, 0)) - acc.getValue(c.offsetBy(-1, 0, 0)),
          acc.getValue(c.offsetBy(0, 1, 0)) - acc.getValue(c.offsetBy(0, -1, 0)),
          acc.getValue(c.offsetBy(0, 0, 1)) - acc.getValue(c.offsetBy(0, 0, -1))};
}

/// How far (whole voxels) a shape reaches toward -x, +x, -y, +y, -z, +z from its path point.
struct LeafReach {
  int xm, xp, ym, yp, zm, zp;
};

/// The reach of @a E (voxel units): each support rounded up with a margin of 0.05 voxel.
inline LeafReach reachOf(const LocalShape& E) {
  auto up = [](double s) { return s > 1e-9 ? int(std::ceil(s + 0.05)) : 0; };
  return {up(E.support({-1, 0, 0})), up(E.support({1, 0, 0})),  up(E.support({0, -1, 0})),
          up(E.support({0, 1, 0})),  up(E.support({0, 0, -1})), up(E.support({0, 0, 1}))};
}

/// The block around leaf origin @a o that a shape with reach @a r needs (index space,
/// inclusive): +1 for trilinear stencils and central differences, +1 for the shape's
/// variation within the leaf.
inline void blockBounds(const openvdb::Coord& o, const LeafReach& r, openvdb::Coord& lo,
                        openvdb::Coord& hi) {
  lo = openvdb::Coord(o.x() - r.xm - 2, o.y() - r.ym - 2, o.z() - r.zm - 2);
  hi =
      openvdb::Coord(o.x() + 7 + r.xp + 2, o.y() + 7 + r.yp + 2, o.z() + 7 + (r.zp ? r.zp + 2 : 1));
}

/// A dense copy of a field (scaled, e.g. to signed voxel units) over an index box around one
/// leaf. Layout matches OpenVDB leaves: z fastest, then y, then x.
class LeafBlock {
 public:
  /// Copy @a acc's values times @a scale over [lo, hi] (inclusive, index space); tiles and
  /// the background are copied as their (signed) values.
  void fill(const InputAccessor& acc, const openvdb::Coord& lo, const openvdb::Coord& hi,
            float scale) {
    lo_ = lo;
    nx_ = hi.x() - lo.x() + 1;
    ny_ = hi.y() - lo.y() + 1;
    nz_ = hi.z() - lo.z() + 1;
    data_.resize(size_t(nx_) * ny_ * nz_);
    auto floor8 = [](int v) { return v & ~7; };
    for (int lx = floor8(lo.x()); lx <= hi.x(); lx += 8) {
      const int x0 = std::max(lx, lo.x()), x1 = std::min(lx + 7, hi.x());
      for (int ly = floor8(lo.y()); ly <= hi.y(); ly += 8) {
        const int y0 = std::max(ly, lo.y()), y1 = std::min(ly + 7, hi.y());
        for (int lz = floor8(lo.z()); lz <= hi.z(); lz += 8) {
          const int z0 = std::max(lz, lo.z()), z1 = std::min(lz + 7, hi.z());
          const openvdb::Coord origin(lx, ly, lz);
          const LeafT* leaf = acc.probeConstLeaf(origin);
          if (leaf) {
            const float* src = leaf->buffer().data();
            for (int x = x0; x <= x1; ++x)
              for (int y = y0; y <= y1; ++y) {
                const float* s = src + (((x & 7) << 6) | ((y & 7) << 3) | (z0 & 7));
                float* d = &data_[index(x, y, z0)];
                for (int z = z0; z <= z1; ++z) *d++ = *s++ * scale;
              }
          } else {
            const float v = acc.getValue(origin) * scale;  // tile or background (signed)
            for (int x = x0; x <= x1; ++x)
              for (int y = y0; y <= y1; ++y) {
                float* d = &data_[index(x, y, z0)];
                for (int z = z0; z <= z1; ++z) *d++ = v;
              }
          }
        }
      }
    }
  }

  /// The value at integer voxel (x, y, z). \pre inside the filled box.
  float at(int x, int y, int z) const { return data_[index(x, y, z)]; }

  /// Whether the field bends anywhere in the block: returns true when every second
  /// difference along x, y and z is within +-@a tol (block units), and sets @a convexFree
  /// when none exceeds +tol. Kinks (edges and corners of F, its medial axis) are where the
  /// field over a shape can have several local maxima; a concave bend (d2 < -tol) leaves the
  /// support-point iteration's fixed point global, a convex one (d2 > tol) needs extra seeds.
  /// Stencils touching a clamp value (>= @a hi or <= @a lo) are skipped: the clamp is not a
  /// feature of F, and values there never win the maximum for an unclamped voxel.
  bool classify(float tol, float lo, float hi, bool& convexFree) const {
    const size_t sy = size_t(nz_), sx = size_t(ny_) * nz_;
    // Branch-free over each z row (it vectorizes): a stencil counts when none of its three
    // values is a clamp value; it bends when |d2| > tol, and convexly when d2 > tol.
    int bends = 0, convex = 0;
    for (int x = 1; x + 1 < nx_ && !(bends && convex); ++x)
      for (int y = 1; y + 1 < ny_; ++y) {
        const float* c = &data_[size_t(x) * sx + size_t(y) * sy];
        int rowBends = 0, rowConvex = 0;
        for (int z = 1; z + 1 < nz_; ++z) {
          const float b = c[z];
          const float a[3] = {c[z - 1], c[z - sy], c[z - sx]};
          const float e[3] = {c[z + 1], c[z + sy], c[z + sx]};
          for (int k = 0; k < 3; ++k) {
            const float top = std::max(std::max(a[k], b), e[k]);
            const float bottom = std::min(std::min(a[k], b), e[k]);
            const int valid = int(top < hi) & int(bottom > lo);
            const float d2 = a[k] + e[k] - 2 * b;
            rowBends |= valid & int(std::fabs(d2) > tol);
            rowConvex |= valid & int(d2 > tol);
          }
        }
        bends |= rowBends;
        convex |= rowConvex;
      }
    convexFree = !convex;
    return !bends;
  }

  /// As classify(), without the convexity.
  bool smooth(float tol, float lo, float hi) const {
    bool convexFree = true;
    return classify(tol, lo, hi, convexFree);
  }

  /// Trilinear value at index-space point @a p. \pre p lies inside the block.
  double value(const Vec3& p) const {
    double c[2][2][2], fx, fy, fz;
    corners(p, c, fx, fy, fz);
    return detail::trilinearValue(c, fx, fy, fz);
  }

  /// Trilinear value at @a p and its gradient @a g (block units per voxel).
  double valueGrad(const Vec3& p, Vec3& g) const {
    double c[2][2][2], fx, fy, fz, d[3];
    corners(p, c, fx, fy, fz);
    const double v = detail::trilinearValueGrad(c, fx, fy, fz, d);
    g = {d[0], d[1], d[2]};
    return v;
  }

  /// Central-difference gradient at an integer voxel (block units per voxel).
  Vec3 centralGradient(int x, int y, int z) const {
    return {0.5 * (at(x + 1, y, z) - at(x - 1, y, z)), 0.5 * (at(x, y + 1, z) - at(x, y - 1, z)),
            0.5 * (at(x, y, z + 1) - at(x, y, z - 1))};
  }

 private:
  void corners(const Vec3& p, double (&c)[2][2][2], double& fx, double& fy, double& fz) const {
    const int i = floorInt(p.x), j = floorInt(p.y), k = floorInt(p.z);
    fx = p.x - i, fy = p.y - j, fz = p.z - k;
    const float* q = &data_[index(i, j, k)];
    const size_t sy = size_t(nz_), sx = size_t(ny_) * nz_;
    c[0][0][0] = q[0], c[0][0][1] = q[1], c[0][1][0] = q[sy], c[0][1][1] = q[sy + 1];
    c[1][0][0] = q[sx], c[1][0][1] = q[sx + 1], c[1][1][0] = q[sx + sy],
    c[1][1][1] = q[sx + sy + 1];
  }
  /// floor(t) for |t| < 2^31: the same value as std::floor, without its handling of values
  /// far outside any grid's index range.
  static int floorInt(double t) {
    const int i = int(t);
    return i - int(t < double(i));
  }
  size_t index(int x, int y, int z) const {
    return (size_t(x - lo_.x()) * ny_ + size_t(y - lo_.y())) * nz_ + size_t(z - lo_.z());
  }
  openvdb::Coord lo_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> data_;
};

}  // namespace nuoffset::kernel
