#include "nuoffset/shape/cure_shape.h"

#include <algorithm>
#include <cmath>

namespace nuoffset {

ClippedEllipsoid::ClippedEllipsoid(const std::array<Vec3, 3>& axes) : axes_(axes) {
  k_ = {axes_[0].z, axes_[1].z, axes_[2].z};
  kk_ = dot(k_, k_);
}

std::vector<Vec3> ClippedEllipsoid::boundarySamples(int rings, int perRing) const {
  // Parameter space: the unit ball cut by k.p <= 0. Its boundary is the half sphere
  // { |p| = 1, k.p <= 0 } (the lower surface) whose edge, k.p = 0, maps to the rim ellipse.
  // Cutting is not projecting: points are generated on the cut surface, never moved onto it.
  const double klen = std::sqrt(kk_);
  const Vec3 kh = klen > 0 ? k_ / klen : Vec3{0, 0, 1};
  const Vec3 e1 = normalize(std::fabs(kh.x) < 0.9 ? cross(kh, {1, 0, 0}) : cross(kh, {0, 1, 0}));
  const Vec3 e2 = cross(kh, e1);
  std::vector<Vec3> out;
  out.reserve(static_cast<size_t>(rings + 1) * perRing + 1);
  auto map = [&](const Vec3& p) { return axes_[0] * p.x + axes_[1] * p.y + axes_[2] * p.z; };
  out.push_back(map(-kh));  // lowest point of the parameter half sphere
  for (int r = 1; r <= rings; ++r) {
    const double alpha = 0.5 * M_PI * r / rings;  // r == rings is the rim
    for (int i = 0; i < perRing; ++i) {
      const double t = 2 * M_PI * i / perRing;
      const Vec3 p = (e1 * std::cos(t) + e2 * std::sin(t)) * std::sin(alpha) - kh * std::cos(alpha);
      out.push_back(map(p));
    }
  }
  return out;
}

double ClippedEllipsoid::extent() const {
  // Orthogonal semi-axes: the farthest point of the full ellipsoid is the longest semi-axis.
  return std::max({length(axes_[0]), length(axes_[1]), length(axes_[2])});
}

double ClippedEllipsoid::lateralReach() const {
  return std::max(
      {support({1, 0, 0}), support({-1, 0, 0}), support({0, 1, 0}), support({0, -1, 0})});
}

}  // namespace nuoffset
