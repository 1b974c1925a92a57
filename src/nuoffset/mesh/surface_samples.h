/// @file surface_samples.h
/// @brief Points spread evenly over a mesh surface, and their distance to convex edges.
#pragma once

#include <cstdint>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// One sample of a surface: a point, its triangle's unit outward normal and the area it
/// stands for (squared world units).
struct SurfacePoint {
  Vec3 position, normal;
  double area = 0;
  uint32_t triangle = 0;
};

/// Samples on a regular barycentric lattice in every triangle with spacing at most
/// @a spacing (world units), at least the triangle's centroid; the spacing grows when the
/// count would pass @a maxSamples. Degenerate triangles give none. Deterministic.
std::vector<SurfacePoint> sampleSurface(const TriangleMesh& mesh, double spacing,
                                        size_t maxSamples);

/// Distance (world units) from each point to the nearest convex feature edge of @a mesh: an
/// edge whose two triangles meet at a dihedral angle of more than @a featureDegrees and
/// whose solid angle is below 180 degrees (the part is convex there). Distances beyond
/// @a maxDistance are reported as maxDistance. The mesh must be closed and outward.
std::vector<double> distanceToConvexEdges(const TriangleMesh& mesh,
                                          const std::vector<SurfacePoint>& points,
                                          double maxDistance, double featureDegrees = 20.0);

}  // namespace nuoffset
