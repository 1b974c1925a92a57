// Layer lists compared exactly, as the build files' bytes follow them.
#pragma once

#include <string>
#include <vector>

#include "nuoffset/layers/contour.h"

namespace checks {

/// Every coordinate of every contour, hatch and reference contour of two layer lists, in
/// order, compared exactly: what a build file's bytes follow.
inline std::string firstLayerDifference(const std::vector<nuoffset::Layer>& a,
                                        const std::vector<nuoffset::Layer>& b) {
  if (a.size() != b.size())
    return std::to_string(a.size()) + " layers against " + std::to_string(b.size());
  auto same = [](const std::vector<nuoffset::Contour>& x, const std::vector<nuoffset::Contour>& y) {
    if (x.size() != y.size()) return false;
    for (size_t i = 0; i < x.size(); ++i) {
      if (x[i].points.size() != y[i].points.size() || x[i].part != y[i].part) return false;
      for (size_t j = 0; j < x[i].points.size(); ++j)
        if (x[i].points[j].x != y[i].points[j].x || x[i].points[j].y != y[i].points[j].y)
          return false;
    }
    return true;
  };
  for (size_t l = 0; l < a.size(); ++l) {
    const std::string at = "layer " + std::to_string(l) + " (z " + std::to_string(a[l].z) + ")";
    if (a[l].z != b[l].z) return at + ": z differs";
    if (!same(a[l].contours, b[l].contours)) return at + ": contours differ";
    if (!same(a[l].borders, b[l].borders)) return at + ": borders differ";
    if (!same(a[l].reference, b[l].reference)) return at + ": reference differs";
    if (a[l].hatches.size() != b[l].hatches.size()) return at + ": hatch count differs";
    for (size_t h = 0; h < a[l].hatches.size(); ++h)
      if (a[l].hatches[h].start.x != b[l].hatches[h].start.x ||
          a[l].hatches[h].start.y != b[l].hatches[h].start.y ||
          a[l].hatches[h].end.x != b[l].hatches[h].end.x ||
          a[l].hatches[h].end.y != b[l].hatches[h].end.y)
        return at + ": hatch " + std::to_string(h) + " differs";
  }
  return "";
}

}  // namespace checks
