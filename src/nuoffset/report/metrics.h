/// @file metrics.h
/// @brief Measured quantities of a compensation, for reports.
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// min / area-weighted mean / max of a length (world units) over a set of surface pieces.
struct RangeStats {
  size_t count = 0;
  double area = 0;  ///< squared world units
  double min = 0, mean = 0, max = 0;
  void add(double value, double weight);
  void finish();

 private:
  double sum_ = 0;
};

/// Offset distance of the toolpath from the part (world units, >= 0 where the surface moved
/// inward): at each toolpath triangle's centroid, -phi_F there, grouped by the triangle's
/// normal: down-facing (n_z < -0.5), up-facing (n_z > 0.5), walls (the rest).
struct OffsetStats {
  RangeStats upFacing, downFacing, walls;
};
OffsetStats measureOffsets(const TriangleMesh& toolpath, const openvdb::FloatGrid& part);

/// Range of the beam angle (degrees from vertical) over the part's vertices and the point
/// of its XY footprint nearest the platform centre.
struct AngleRange {
  double minDegrees = 0, maxDegrees = 0;
};
AngleRange beamAngleRange(const TriangleMesh& part, const CureShape& shape);

}  // namespace nuoffset
