/// @file grid_cell.h
/// @brief Internal: the bilinear cell of a point in a rectangular grid of calibration nodes.
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

namespace nuoffset::detail {

/// Bilinear cell of @a x in the increasing node list @a xs (at least 2 nodes): index i and
/// weight t of xs[i + 1], with x clamped to the list's range.
inline std::pair<size_t, double> cellOf(const std::vector<double>& xs, double x) {
  x = std::clamp(x, xs.front(), xs.back());
  size_t i = size_t(std::upper_bound(xs.begin(), xs.end(), x) - xs.begin());
  i = std::min(std::max<size_t>(i, 1), xs.size() - 1) - 1;
  const double t = (x - xs[i]) / (xs[i + 1] - xs[i]);
  return {i, std::clamp(t, 0.0, 1.0)};
}

}  // namespace nuoffset::detail
