/// @file grid_cell.h
/// @brief Internal: the bilinear cell of a point in a rectangular grid of calibration nodes.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "nuoffset/errors.h"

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

/// Sort @a xs and @a ys (node coordinates as read, repeated) into the distinct increasing
/// node lists of a grid; BadInput naming @a origin unless each has at least 2.
inline void gridAxes(std::vector<double>& xs, std::vector<double>& ys, const std::string& origin) {
  for (auto* v : {&xs, &ys}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  if (xs.size() < 2 || ys.size() < 2)
    throw BadInput(origin + ": the nodes must span at least 2 distinct x and 2 distinct y " +
                   "values (got " + std::to_string(xs.size()) + " x " + std::to_string(ys.size()) +
                   ")");
}

/// Nodes every @a spacing over [-extent/2, extent/2] (world units), both ends included;
/// BadInput beyond 1000 nodes.
inline std::vector<double> platformNodes(double extent, double spacing) {
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw BadInput("node spacing must be a positive length");
  const size_t n = size_t(std::floor(extent / spacing + 1e-9));
  if (n + 1 > 1000) throw BadInput("node spacing too fine: more than 1000 nodes per axis");
  std::vector<double> v;
  for (size_t i = 0; i <= n; ++i) v.push_back(-extent / 2 + double(i) * spacing);
  if (extent / 2 - v.back() > 1e-9 * extent) v.push_back(extent / 2);
  return v;
}

}  // namespace nuoffset::detail
