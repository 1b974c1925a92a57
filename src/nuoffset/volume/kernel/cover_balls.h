/// @file cover_balls.h
/// @brief (internal, volume/) Balls that cover a cure shape, for a cheap upper bound of a field
/// over it.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "nuoffset/shape/cure_shape.h"

namespace nuoffset::kernel {

/// Balls covering an ellipsoid-form shape (in its units): the ellipsoid cut into 8 slabs
/// along its longest semi-axis, each slab inside the ball around its middle; slabs that lie
/// wholly in the removed half are left out. Empty for the sampled form.
struct CoverBalls {
  int count = 0;
  std::array<Vec3, 8> centre{};
  std::array<double, 8> radius{};

  explicit CoverBalls(const LocalShape& E) {
    const auto axes = E.semiAxes();
    if (!axes) return;
    const auto& A = *axes;
    int j = 0;
    for (int i = 1; i < 3; ++i)
      if (length(A[i]) > length(A[j])) j = i;
    // The semi-axes are orthogonal: at t along A[j], the cross-section is an ellipse
    // perpendicular to it with semi-axes |A_a| sqrt(1 - t^2) and |A_b| sqrt(1 - t^2).
    const double across = std::max(length(A[(j + 1) % 3]), length(A[(j + 2) % 3]));
    const double along = length(A[j]);
    for (int k = 0; k < 8; ++k) {
      const double t0 = -1 + k * 0.25, t1 = t0 + 0.25;
      const double widest = t0 < 0 && t1 > 0 ? 1.0 : std::sqrt(1 - std::min(t0 * t0, t1 * t1));
      const Vec3 c = A[j] * (0.5 * (t0 + t1));
      const double r = std::hypot(0.125 * along, widest * across);
      // Leave out slabs wholly on the removed side of the plane z = 0 (points on the plane
      // belong to the neighbouring slab too).
      const double lean = std::sqrt(std::max(0.0, 1 - A[j].z * A[j].z / (along * along)));
      const double spread = widest * across * lean;
      const double zLow = std::min(t0 * A[j].z, t1 * A[j].z) - spread;
      const double zHigh = std::max(t0 * A[j].z, t1 * A[j].z) + spread;
      if (E.keepsAbove() ? zHigh <= 0 : zLow >= 0) continue;
      centre[size_t(count)] = c;
      radius[size_t(count++)] = r;
    }
  }
};

}  // namespace nuoffset::kernel
