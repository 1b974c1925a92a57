/// @file metrics.h
/// @brief Measured quantities of a compensation, for reports.
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/weighted_stats.h"

namespace nuoffset {

/// The offset distance (world units, >= 0 where the toolpath lies inside the part) from the
/// toolpath surface to the part surface, by toolpath triangle orientation, weighted by area.
struct OffsetStats {
  WeightedStats upFacing;    ///< triangles with n_z > 0.5
  WeightedStats downFacing;  ///< n_z < -0.5
  WeightedStats walls;       ///< the others
};

/// -phi_F (trilinear in @a part, world units) at the centroid of every toolpath triangle of
/// positive area, grouped by the triangle's normal.
OffsetStats measureOffsets(const TriangleMesh& toolpath, const openvdb::FloatGrid& part);

/// measureOffsets in parts (a tiled run's tiles, CompensateOptions::onTile): add the
/// triangles of @a toolpath sampled in @a part to @a stats, then finishOffsets once.
void addOffsets(OffsetStats& stats, const TriangleMesh& toolpath, const openvdb::FloatGrid& part);
void finishOffsets(OffsetStats& stats);

/// Range of the beam angle (degrees from vertical) over the part's vertices and the point
/// of its XY footprint nearest the platform centre.
struct AngleRange {
  double minDegrees = 0, maxDegrees = 0;
};
AngleRange beamAngleRange(const TriangleMesh& part, const CureShape& shape);

}  // namespace nuoffset
