/// @file evaluate.h
/// @brief The accuracy a compensation gains: compensate a part with the uniform model
/// (today's practice) and with the location-dependent one, simulate both with the true cure
/// shape, and measure each predicted part against the target.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "nuoffset/mesh/surface_samples.h"
#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/progress.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/weighted_stats.h"

namespace nuoffset {

/// Where a surface sample of the target lies.
enum class SurfaceGroup : uint8_t {
  UpFacing,    ///< n_z > 0.5
  DownFacing,  ///< n_z < -0.5
  Walls,       ///< outer walls
  Holes,       ///< inner walls: the outward ray meets the part again (holes, pockets)
};
const char* surfaceGroupName(SurfaceGroup g);

/// A statistic per group, over all faces, per axis direction and in the edge zone.
struct GroupedStats {
  WeightedStats faces;     ///< every sample outside the edge zone
  WeightedStats edgeZone;  ///< samples within the edge-zone width of a convex edge
  std::map<std::string, WeightedStats> groups;      ///< by surfaceGroupName, faces only
  std::map<std::string, WeightedStats> directions;  ///< "+x" ... "-z": normal within 10 deg
};

/// One compensation model's outcome.
struct ModelOutcome {
  std::string model;       ///< "uniform" or the true model's name
  GroupedStats deviation;  ///< predicted surface beyond the target (+ = too big), world units
  GroupedStats offset;     ///< toolpath surface inside the target (+ = moved in), world units
  size_t unresolved = 0;   ///< face samples with no predicted surface within reach
  size_t unresolvedEdgeZone = 0;  ///< the same in the edge zone (rounding deeper than reach)
  double toolpathVolume = 0;      ///< cubed world units
  TriangleMesh toolpath;
  std::vector<double> sampleDeviation;    ///< per sample (NaN if unresolved)
  openvdb::FloatGrid::Ptr deviationGrid;  ///< "deviation" on the target's band (if kept)
};

/// Options of evaluate(). Lengths in world units.
struct EvaluateOptions {
  CompensateOptions compensate;  ///< voxel size or tolerance, adaptivity, memory, progress
  /// Width of the zone around convex edges excluded from the face figures, where rounding by
  /// the cure shape is physical; 0 = the cure shape's extent plus two voxels.
  double edgeZone = 0;
  /// Sample spacing on the target's surface; 0 = one voxel. Capped by maxSamples.
  double sampleSpacing = 0;
  size_t maxSamples = 400000;
  bool keepDeviationGrids = false;
};

/// Output of evaluate().
struct EvaluateResult {
  double voxelSize = 0, edgeZoneWidth = 0;  ///< world units
  std::vector<SurfacePoint> samples;
  std::vector<SurfaceGroup> sampleGroup;
  std::vector<bool> sampleInEdgeZone;
  ModelOutcome uniform, compensated;
  double partVolume = 0;
  std::vector<StageTiming> timings;
};

/// Evaluate one closed, placed part (world units, platform coordinates). @a trueShape is the
/// machine's real cure shape (used for the compensated toolpath and for both simulations);
/// @a uniformShape is the platform-centre shape that today's practice offsets by.
EvaluateResult evaluate(const TriangleMesh& part, const CureShape& trueShape,
                        const CureShape& uniformShape, const EvaluateOptions& options);

}  // namespace nuoffset
