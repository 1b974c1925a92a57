/// @file report.h
/// @brief The JSON report of a compensate run.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nuoffset/layers/slice_layers.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/report/metrics.h"

namespace nuoffset {

/// What a part's layers went to and what they hold (lengths in the profile's unit).
struct LayerReport {
  std::string file;    ///< the layer file written ("" = none)
  std::string format;  ///< "cli", "cli-binary" or "slc"
  double thickness = 0;
  std::optional<HatchOptions> hatch;
  SliceStats stats;
};

/// Everything a compensate report states. Lengths in the machine profile's unit.
struct CompensationReport {
  std::string toolVersion;
  std::string input, output;
  std::string meshUnit;
  std::string model;  ///< "galvo" or "uniform"
  MachineProfile machine;
  double rotateDegrees = 0;
  bool placed = false;
  double atX = 0, atY = 0;
  Box3 partBounds;  ///< placed part, profile units
  MeshValidation validation;
  double voxelSize = 0;
  double tolerance = 0;     ///< 0 when --voxel was given
  double adaptivity = 0;    ///< the mesher's starting adaptivity
  double maxDeviation = 0;  ///< the mesh bound, profile units (0: none)
  ExtractStats mesh;        ///< sharp vertices, meshings
  BandWidths partBand;
  size_t partActiveVoxels = 0, toolpathActiveVoxels = 0;
  MorphologyStats erode;
  std::vector<StageTiming> timings;
  double totalSeconds = 0;
  size_t peakRssBytes = 0, estimatedPeakBytes = 0;
  AngleRange beamAngle;
  OffsetStats offsets;
  size_t toolpathTriangles = 0;
  MeshRepair meshRepair;  ///< the toolpath mesh's defects before the repair and in the file
  /// Why the toolpath was not written (the writer's message: defects left after the repair);
  /// "" when it was. meshRepair.after then holds the defects that refused it.
  std::string refusal;
  std::optional<MeshDeviation> deviation;  ///< the toolpath mesh from its level set's zero set
  /// Tiled runs: the tiles that held toolpath, their side and halo (voxels); 0: whole part.
  size_t tiles = 0;
  int tileVoxels = 0, tileHaloVoxels = 0;
  LayerReport layers;                         ///< the layer file written, if any
  double partVolume = 0, toolpathVolume = 0;  ///< cubed profile units
};

/// The layers block of a report: null when no file was written. Shared by the job report.
nlohmann::json layersJson(const LayerReport& r);

/// The report as a JSON value (keys sorted; lengths in the profile's unit), for callers that
/// add to it (a job's per-part entries).
nlohmann::json reportJson(const CompensationReport& r);

/// reportJson(r) as text: pretty-printed with two spaces, ending in a newline.
std::string toJson(const CompensationReport& r);

/// Write the report atomically to @a path. Throws IoError.
void writeReport(const CompensationReport& r, const std::string& path);

}  // namespace nuoffset
