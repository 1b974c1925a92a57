// Error statistics of a toolpath mesh against an exact phi_H.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace checks {

struct ErrorStats {
  size_t faceVertices = 0, allVertices = 0;
  double faceRms = 0, faceMax = 0, allMax = 0;  // voxels
};

/// @param exact   exact phi_H at a point (world units)
/// @param onFace  whether a point counts as "on a face" (away from edges)
inline ErrorStats toolpathErrors(const nuoffset::TriangleMesh& mesh, double voxel,
                                 const std::function<double(const nuoffset::Vec3&)>& exact,
                                 const std::function<bool(const nuoffset::Vec3&)>& onFace) {
  ErrorStats s;
  double sum2 = 0;
  for (const auto& v : mesh.vertices) {
    const double e = std::fabs(exact(v)) / voxel;
    s.allMax = std::max(s.allMax, e);
    ++s.allVertices;
    if (onFace(v)) {
      ++s.faceVertices;
      sum2 += e * e;
      s.faceMax = std::max(s.faceMax, e);
    }
  }
  s.faceRms = s.faceVertices ? std::sqrt(sum2 / double(s.faceVertices)) : 0;
  return s;
}

}  // namespace checks
