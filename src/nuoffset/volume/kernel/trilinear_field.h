/// @file trilinear_field.h
/// @brief (internal, volume/) A level set read as a trilinear field, and the Newton steps
/// that move a point onto its zero crossing: how the bounded mesher places a vertex off the
/// sharp features (volume/extract) and a split edge's midpoint (split_beyond_bound). OpenVDB
/// core only.
#pragma once

#include <openvdb/openvdb.h>

#include <cmath>

#include "nuoffset/detail/trilinear.h"

namespace nuoffset::kernel {

/// The cell (its lowest corner) that holds an index-space point.
inline openvdb::Coord cellOf(const openvdb::Vec3d& p) {
  return openvdb::Coord(int(std::floor(p.x())), int(std::floor(p.y())), int(std::floor(p.z())));
}

/// Trilinear value and gradient of a grid at an index-space point.
struct TrilinearField {
  openvdb::FloatGrid::ConstAccessor acc;
  /// \return the value (the grid's unit) at @a p (index space); @a g gets the gradient (per
  ///         voxel).
  double valueGrad(const openvdb::Vec3d& p, openvdb::Vec3d& g) {
    const openvdb::Coord ijk = cellOf(p);
    double c[2][2][2], d[3];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) c[i][j][k] = acc.getValue(ijk.offsetBy(i, j, k));
    const double v =
        detail::trilinearValueGrad(c, p.x() - ijk.x(), p.y() - ijk.y(), p.z() - ijk.z(), d);
    g = openvdb::Vec3d(d[0], d[1], d[2]);
    return v;
  }
};

/// How far (voxels) the Newton steps of projectOntoZero may take a point from where it began.
constexpr double kMaxProjectionMoveVoxels = 0.75;

/// @a p0 (index space) moved by up to @a steps Newton steps onto @a field's zero crossing,
/// each step kept only while it stays within kMaxProjectionMoveVoxels of @a p0 (and the
/// gradient is not nearly zero). \return the point reached (index space).
inline openvdb::Vec3d projectOntoZero(TrilinearField& field, const openvdb::Vec3d& p0, int steps) {
  openvdb::Vec3d p = p0;
  for (int s = 0; s < steps; ++s) {
    openvdb::Vec3d g;
    const double f = field.valueGrad(p, g);
    const double gg = g.lengthSqr();
    if (gg < 1e-6) break;
    openvdb::Vec3d q = p - g * (f / gg);
    if ((q - p0).length() > kMaxProjectionMoveVoxels) break;  // stay near the start
    p = q;
  }
  return p;
}

}  // namespace nuoffset::kernel
