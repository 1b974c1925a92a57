/// @file hermite_cell.h
/// @brief (internal, volume/) The Hermite planes of one voxel cell of a level set and the
/// quadratic-error (dual contouring) point they define: where the mesher puts a vertex on a
/// sharp edge or corner, and how far a point lies from the surface there. OpenVDB core only.
#pragma once

#include <openvdb/math/Mat3.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "nuoffset/detail/trilinear.h"

namespace nuoffset::kernel {

/// A cell is a sharp feature when two of its corners' normals differ by more than this
/// cosine (8 degrees): a convex or concave edge or corner, or a surface curved more tightly
/// than about 12 voxels.
constexpr double kFeatureCos = 0.99;

/// Eigenvalues of the normal matrix below this fraction of the largest are dropped (the
/// directions along which the planes do not fix the point: along an edge, or any direction
/// on a face); the point moves only in the others.
constexpr double kQefTruncation = 0.05;

/// How far (voxels) outside its cell a quadratic-error point may lie and still be used.
constexpr double kQefCellMargin = 0.05;

/// Most projected-gradient steps of HermiteCell::solveInCell (each moves by the gradient
/// over the normal matrix's trace, which bounds its largest eigenvalue).
constexpr int kQefDescentSteps = 200;

/// The planes n_k . x = d_k (index space; x in voxels) of a cell's corners c_k with exact
/// values: n_k the corner's Hermite normal, d_k = n_k . c_k - phi(c_k) / voxel.
class HermiteCell {
 public:
  using FloatAccessor = openvdb::FloatGrid::ConstAccessor;
  using NormalAccessor = openvdb::Vec3SGrid::ConstAccessor;

  /// Gather the cell with lowest corner @a ijk. Corners need an active (exact) value and a
  /// normal. \return whether all eight have both.
  bool gather(const FloatAccessor& phi, const NormalAccessor& normals, const openvdb::Coord& ijk,
              double invVoxel) {
    origin_ = ijk;
    count_ = 0;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) {
          const openvdb::Coord c = ijk.offsetBy(i, j, k);
          float v = 0;
          const bool exact = phi.probeValue(c, v);
          corner_[i][j][k] = double(v) * invVoxel;
          openvdb::Vec3f n;
          if (!exact || !normals.probeValue(c, n)) continue;
          const openvdb::Vec3d nd(n);
          n_[size_t(count_)] = nd;
          d_[size_t(count_)] = nd.dot(openvdb::Vec3d(c.x(), c.y(), c.z())) - corner_[i][j][k];
          ++count_;
        }
    return count_ == 8;
  }

  /// Whether the corners' normals disagree by more than kFeatureCos.
  bool feature() const {
    for (int a = 0; a < count_; ++a)
      for (int b = a + 1; b < count_; ++b)
        if (n_[size_t(a)].dot(n_[size_t(b)]) < kFeatureCos) return true;
    return false;
  }

  /// The point minimising sum_k (n_k . x - d_k)^2 nearest @a mass (truncated pseudo-inverse
  /// of the normal matrix; @a mass itself if the planes fix nothing). \return false unless
  /// it lies in the cell (kQefCellMargin); @a x is set either way.
  bool solve(const openvdb::Vec3d& mass, openvdb::Vec3d& x) const {
    x = mass;
    openvdb::math::Mat3d A(0, 0, 0, 0, 0, 0, 0, 0, 0);
    openvdb::Vec3d r(0.0);
    for (int k = 0; k < count_; ++k) {
      const openvdb::Vec3d& n = n_[size_t(k)];
      const double res = d_[size_t(k)] - n.dot(mass);
      for (int a = 0; a < 3; ++a) {
        r[a] += n[a] * res;
        for (int b = 0; b < 3; ++b) A(a, b) += n[a] * n[b];
      }
    }
    openvdb::math::Mat3d Q;
    openvdb::Vec3d D;
    if (!openvdb::math::diagonalizeSymmetricMatrix(A, Q, D)) return false;
    const double top = std::max({D[0], D[1], D[2]});
    if (!(top > 0)) return false;
    // x = mass + Q diag(1/D) Q^T r over the kept eigenvalues.
    openvdb::Vec3d step(0.0);
    for (int e = 0; e < 3; ++e) {
      if (D[e] < kQefTruncation * top) continue;
      const openvdb::Vec3d q(Q(0, e), Q(1, e), Q(2, e));
      step += q * (q.dot(r) / D[e]);
    }
    x = mass + step;
    return inCell(x);
  }

  /// How many directions the planes fix (the normal matrix's eigenvalues kept by solve): 3
  /// at a corner, 2 along an edge, 1 on a face, 0 without planes.
  int rank() const {
    openvdb::math::Mat3d A(0, 0, 0, 0, 0, 0, 0, 0, 0);
    for (int k = 0; k < count_; ++k)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) A(a, b) += n_[size_t(k)][a] * n_[size_t(k)][b];
    openvdb::math::Mat3d Q;
    openvdb::Vec3d D;
    if (!openvdb::math::diagonalizeSymmetricMatrix(A, Q, D)) return 0;
    const double top = std::max({D[0], D[1], D[2]});
    if (!(top > 0)) return 0;
    return int(D[0] >= kQefTruncation * top) + int(D[1] >= kQefTruncation * top) +
           int(D[2] >= kQefTruncation * top);
  }

  /// Whether index point @a x lies in the cell, within kQefCellMargin.
  bool inCell(const openvdb::Vec3d& x) const {
    for (int a = 0; a < 3; ++a)
      if (x[a] < origin_[a] - kQefCellMargin || x[a] > origin_[a] + 1 + kQefCellMargin)
        return false;
    return true;
  }

  /// @a p moved onto the corner plane it lies closest to. Where the cell holds the surface
  /// next to an edge but not the edge (the quadratic-error point lies outside the cell),
  /// that is the face through the cell. \return false unless the result lies in the cell.
  bool projectOntoNearestPlane(const openvdb::Vec3d& p, openvdb::Vec3d& x) const {
    int best = -1;
    double bestRes = HUGE_VAL;
    for (int k = 0; k < count_; ++k) {
      const double res = n_[size_t(k)].dot(p) - d_[size_t(k)];
      if (std::fabs(res) < std::fabs(bestRes)) bestRes = res, best = k;
    }
    if (best < 0) return false;
    x = p - n_[size_t(best)] * bestRes;
    return inCell(x);
  }

  /// The point of the cell (within kQefCellMargin) minimising sum_k (n_k . x - d_k)^2, by
  /// projected gradient descent from @a x clamped to the cell; @a x becomes it. For a cell
  /// next to a corner (rank 3) that does not hold the corner (solve's point lies outside
  /// it): the nearest single plane there may be one tilted by the part's bevelled field (a
  /// corner's normal near an edge's bisector blends its two faces'), while the box-constrained
  /// minimum stays on the faces most planes agree on. \return false if the planes fix no
  /// point.
  bool solveInCell(openvdb::Vec3d& x) const {
    double trace = 0;  // of the normal matrix sum_k n_k n_k^T: at least its largest eigenvalue
    for (int k = 0; k < count_; ++k) trace += n_[size_t(k)].lengthSqr();
    if (!(trace > 0)) return false;
    auto clamp = [&](openvdb::Vec3d v) {
      for (int a = 0; a < 3; ++a)
        v[a] = std::clamp(v[a], origin_[a] - kQefCellMargin, origin_[a] + 1 + kQefCellMargin);
      return v;
    };
    x = clamp(x);
    for (int it = 0; it < kQefDescentSteps; ++it) {
      openvdb::Vec3d g(0.0);
      for (int k = 0; k < count_; ++k) g += n_[size_t(k)] * (n_[size_t(k)].dot(x) - d_[size_t(k)]);
      const openvdb::Vec3d next = clamp(x - g / trace);
      if ((next - x).lengthSqr() < 1e-16) break;
      x = next;
    }
    return true;
  }

  /// The trilinear value (voxels) of the cell's corners at index point @a x.
  double trilinear(const openvdb::Vec3d& x) const {
    return detail::trilinearValue(corner_, x.x() - origin_.x(), x.y() - origin_.y(),
                                  x.z() - origin_.z());
  }

  /// Distance (voxels) from index point @a x to the surface the planes describe: |max_k| of
  /// the plane values where the feature is convex (the quadratic-error point @a sharp lies
  /// outside the trilinear surface), |min_k| where it is concave. Exact for the edges and
  /// corners of polyhedra.
  double planeDistance(const openvdb::Vec3d& x, const openvdb::Vec3d& sharp) const {
    const bool convex = trilinear(sharp) > 0;
    double v = convex ? -HUGE_VAL : HUGE_VAL;
    for (int k = 0; k < count_; ++k) {
      const double p = n_[size_t(k)].dot(x) - d_[size_t(k)];
      v = convex ? std::max(v, p) : std::min(v, p);
    }
    return std::fabs(v);
  }

 private:
  openvdb::Coord origin_;
  int count_ = 0;
  std::array<openvdb::Vec3d, 8> n_;
  std::array<double, 8> d_;
  detail::CellCorners corner_;
};

}  // namespace nuoffset::kernel
