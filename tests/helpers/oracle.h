// Independent truth for the tests: the formulas of DESIGN.md section 2-3, written again from
// the text with no use of the library's shape code, so that a bug there cannot hide here.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "nuoffset/geometry.h"
#include "nuoffset/mesh/triangle_mesh.h"

namespace oracle {

using nuoffset::Vec3;

/// Galvo machine: bullet a, b, c and mirror height L (inches in the built-in profiles).
/// uniform = true gives the platform-centre shape everywhere.
struct Machine {
  double a = 0.005, b = 0.005, c = 0.015, L = 30.53;
  bool uniform = false;
  double refraction = 1.0;
};

inline Machine viperPro() {
  return {0.005, 0.005, 0.015, 30.53, false, 1.0};
}

/// Columns aU, bV, cW of DESIGN section 2 at platform point v.
std::array<Vec3, 3> axes(const Machine& m, const Vec3& v);

/// Columns aU, bV, cW for a given unit beam axis W (DESIGN section 2's frame).
std::array<Vec3, 3> axesOf(double a, double b, double c, const Vec3& W);

/// sigma_v(n) by the closed form of DESIGN section 3.
double support(const Machine& m, const Vec3& v, const Vec3& n);
/// The same closed form for the clipped ellipsoid with columns @a A (kept part z <= 0).
double supportOfAxes(const std::array<Vec3, 3>& A, const Vec3& n);

/// max over E_v of f(y) by dense sampling of the lower surface and rim, then local
/// refinement of the best samples in the (theta, phi) parametrisation.
/// For convex f the maximum lies on that boundary.
template <class F>
double maximizeOverShape(const Machine& m, const Vec3& v, F f, int dense = 48);

/// A box part: centre, edge lengths, rotation about z (degrees).
struct Box {
  Vec3 centre, size;
  double rotateDegrees = 0;
  std::array<Vec3, 6> normals() const;
  std::array<double, 6> offsets() const;  // n_i . y <= d_i
};

/// phi_H of the exact erosion of a box: max_i (n_i.v - d_i + sigma_v(n_i)) (world units).
double boxToolpath(const Machine& m, const Box& box, const Vec3& v);
/// The six per-face terms n_i.v - d_i + sigma_v(n_i).
std::array<double, 6> boxToolpathFaces(const Machine& m, const Box& box, const Vec3& v);
/// The six face terms of the exact dilation of a box H by the cure shape (the predicted
/// part): n_i.v - d_i - sigma_v(n_i). Away from edges, the largest is phi_P.
std::array<double, 6> boxDilationFaces(const Machine& m, const Box& box, const Vec3& v);

/// Support along horizontal @a n of the cure shape's horizontal slice at depth @a h >= 0
/// below the path point (the ellipse the bullet cures h below the drawn plane); -inf when
/// the bullet does not reach that deep.
double sliceSupport(const Machine& m, const Vec3& v, const Vec3& n, double h);

/// phi_H of the exact erosion of a ball: max over E_v of |y - C| - r, numerically.
double sphereToolpath(const Machine& m, const Vec3& centre, double radius, const Vec3& v);

// ---- implementation of the template ----
template <class F>
double maximizeOverShape(const Machine& m, const Vec3& v, F f, int dense) {
  const auto A = axes(m, v);
  const Vec3 k{A[0].z, A[1].z, A[2].z};
  const Vec3 kh = nuoffset::normalize(k);
  const Vec3 e1 = nuoffset::normalize(
      nuoffset::cross(kh, std::fabs(kh.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
  const Vec3 e2 = nuoffset::cross(kh, e1);
  // p(alpha, t) on the unit half sphere k.p <= 0 (alpha = pi/2 is the rim).
  auto point = [&](double alpha, double t) {
    const Vec3 p = (e1 * std::cos(t) + e2 * std::sin(t)) * std::sin(alpha) - kh * std::cos(alpha);
    return v + A[0] * p.x + A[1] * p.y + A[2] * p.z;
  };
  double best = f(v);
  double bestA = 0, bestT = 0;
  for (int i = 0; i <= dense / 2; ++i) {
    const double alpha = 0.5 * M_PI * i / (dense / 2);
    for (int j = 0; j < dense; ++j) {
      const double t = 2 * M_PI * j / dense;
      const double val = f(point(alpha, t));
      if (val > best) best = val, bestA = alpha, bestT = t;
    }
  }
  // Local pattern search around the best sample.
  double da = 0.5 * M_PI / (dense / 2), dt = 2 * M_PI / dense;
  for (int it = 0; it < 60; ++it) {
    bool moved = false;
    for (int s = 0; s < 4; ++s) {
      double a = bestA + (s == 0 ? da : s == 1 ? -da : 0);
      const double t = bestT + (s == 2 ? dt : s == 3 ? -dt : 0);
      a = std::clamp(a, 0.0, 0.5 * M_PI);
      const double val = f(point(a, t));
      if (val > best) best = val, bestA = a, bestT = t, moved = true;
    }
    if (!moved) da *= 0.5, dt *= 0.5;
    if (da < 1e-9) break;
  }
  return best;
}

}  // namespace oracle
