// Independent sampled cure profiles for the tests: points on the boundary of the analytic
// clipped ellipsoid (DESIGN section 2), generated here from the oracle's axes, and their
// Minkowski-interpolated support written again from the file format's definition.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "helpers/oracle.h"

namespace oracle {

/// Boundary points of the clipped ellipsoid A: the lower surface {A p : |p| = 1, (A p).z <= 0}
/// on a latitude-longitude net of @a n x 2n directions p, and the rim ellipse (2n points).
inline std::vector<Vec3> ellipsoidBoundaryPoints(const std::array<Vec3, 3>& A, int n) {
  auto map = [&](const Vec3& p) { return A[0] * p.x + A[1] * p.y + A[2] * p.z; };
  std::vector<Vec3> out;
  for (int i = 0; i <= n; ++i) {
    const double th = M_PI * i / n;
    for (int j = 0; j < (i == 0 || i == n ? 1 : 2 * n); ++j) {
      const double ph = M_PI * j / n;
      const Vec3 u = map({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)});
      if (u.z <= 0) out.push_back(u);
    }
  }
  // The rim: p with k.p = 0, |p| = 1, k = (A^T e_z).
  const Vec3 k = nuoffset::normalize(Vec3{A[0].z, A[1].z, A[2].z});
  const Vec3 e1 =
      nuoffset::normalize(nuoffset::cross(k, std::fabs(k.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
  const Vec3 e2 = nuoffset::cross(k, e1);
  for (int j = 0; j < 2 * n; ++j) {
    const double t = M_PI * j / n;
    Vec3 u = map(e1 * std::cos(t) + e2 * std::sin(t));
    u.z = 0;  // zero to rounding
    out.push_back(u);
  }
  return out;
}

/// A sampled-profile grid: node coordinates and one point set per node (row-major in y).
struct SampledGrid {
  std::vector<double> xs, ys;
  std::vector<std::vector<Vec3>> sets;  // sets[j * xs.size() + i]

  /// The file text (x,y,px,py,pz; 17 digits).
  std::string csv() const {
    std::string s = "x,y,px,py,pz\n";
    char buf[160];
    for (size_t j = 0; j < ys.size(); ++j)
      for (size_t i = 0; i < xs.size(); ++i)
        for (const Vec3& p : sets[j * xs.size() + i]) {
          std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g\n", xs[i], ys[j], p.x, p.y,
                        p.z);
          s += buf;
        }
    return s;
  }

  /// sigma_v(n) = sum_k w_k max over set k of n.p with the bilinear weights of v's cell.
  double support(const Vec3& v, const Vec3& n) const {
    auto cell = [](const std::vector<double>& g, double x, size_t& i) {
      x = std::clamp(x, g.front(), g.back());
      i = 0;
      while (i + 2 < g.size() && x > g[i + 1]) ++i;
      return (x - g[i]) / (g[i + 1] - g[i]);
    };
    size_t i, j;
    const double s = cell(xs, v.x, i), t = cell(ys, v.y, j);
    auto maxOf = [&](size_t a, size_t b) {
      double best = -HUGE_VAL;
      for (const Vec3& p : sets[b * xs.size() + a]) best = std::max(best, nuoffset::dot(n, p));
      return best;
    };
    return (1 - s) * (1 - t) * maxOf(i, j) + s * (1 - t) * maxOf(i + 1, j) +
           (1 - s) * t * maxOf(i, j + 1) + s * t * maxOf(i + 1, j + 1);
  }
};

/// Samples of the analytic galvo model @a m at the nodes xs x ys, @a n as above.
inline SampledGrid sampledGalvo(const Machine& m, std::vector<double> xs, std::vector<double> ys,
                                int n) {
  SampledGrid g{std::move(xs), std::move(ys), {}};
  for (double y : g.ys)
    for (double x : g.xs) g.sets.push_back(ellipsoidBoundaryPoints(axes(m, {x, y, 0}), n));
  return g;
}

}  // namespace oracle
