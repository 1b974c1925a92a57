/// @file trilinear.h
/// @brief (internal) Trilinear interpolation of one voxel cell, with its gradient.
#pragma once

namespace nuoffset::detail {

/// Corner values c[i][j][k] at (x + i, y + j, z + k) of a unit cell; fx, fy, fz in [0, 1].
using CellCorners = double[2][2][2];

/// The trilinear value inside the cell.
inline double trilinearValue(const CellCorners& c, double fx, double fy, double fz) {
  const double a00 = c[0][0][0] + (c[0][0][1] - c[0][0][0]) * fz;
  const double a01 = c[0][1][0] + (c[0][1][1] - c[0][1][0]) * fz;
  const double a10 = c[1][0][0] + (c[1][0][1] - c[1][0][0]) * fz;
  const double a11 = c[1][1][0] + (c[1][1][1] - c[1][1][0]) * fz;
  const double b0 = a00 + (a01 - a00) * fy, b1 = a10 + (a11 - a10) * fy;
  return b0 + (b1 - b0) * fx;
}

/// The trilinear value and its exact gradient g (per cell edge length) inside the cell.
inline double trilinearValueGrad(const CellCorners& c, double fx, double fy, double fz,
                                 double (&g)[3]) {
  const double a00 = c[0][0][0] + (c[0][0][1] - c[0][0][0]) * fz;
  const double a01 = c[0][1][0] + (c[0][1][1] - c[0][1][0]) * fz;
  const double a10 = c[1][0][0] + (c[1][0][1] - c[1][0][0]) * fz;
  const double a11 = c[1][1][0] + (c[1][1][1] - c[1][1][0]) * fz;
  const double b0 = a00 + (a01 - a00) * fy, b1 = a10 + (a11 - a10) * fy;
  const double d00 = c[0][0][1] - c[0][0][0], d01 = c[0][1][1] - c[0][1][0];
  const double d10 = c[1][0][1] - c[1][0][0], d11 = c[1][1][1] - c[1][1][0];
  const double e0 = d00 + (d01 - d00) * fy, e1 = d10 + (d11 - d10) * fy;
  g[0] = b1 - b0;
  g[1] = (a01 - a00) + ((a11 - a10) - (a01 - a00)) * fx;
  g[2] = e0 + (e1 - e0) * fx;
  return b0 + (b1 - b0) * fx;
}

}  // namespace nuoffset::detail
