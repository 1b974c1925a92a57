// Compensate one loaded part and write what belongs to it alone: shared by `compensate` and
// `job`.
#pragma once

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "layer_output.h"
#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/report/metrics.h"

namespace cli {

/// Where one part's outputs go, and what its report states besides the compensation.
struct PartRun {
  std::string input;  ///< mesh file read
  std::string stl;    ///< toolpath STL to write
  std::string vdb;    ///< part, toolpath and compensation grids to write ("" = none)
  std::string name;   ///< the part's name in a job ("" = none): STL header, .vdb `part_name`
  /// Slice the toolpath with these flags into layerSink (nullptr = no layers).
  const LayerFlags* layers = nullptr;
  nuoffset::LayerSink* layerSink = nullptr;  ///< where the layers go (profile units)
  std::string layerFile;                     ///< the layer file they end in (report)
  bool layerReference = false;         ///< give each layer the part's own section (SVG previews)
  int labelId = 1;                     ///< the layers' part label
  bool report = true;                  ///< build the report (its offsets cost a pass over the mesh)
  bool checkSelfIntersections = true;  ///< also refuse a toolpath mesh that intersects itself
  double voxelFlag = 0;                ///< voxel as requested (profile unit; report)
  double tolerance = 0;                ///< tolerance as requested (profile unit; report)
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

/// What a part's run produced.
struct PartOutcome {
  nuoffset::CompensateResult result;
  nuoffset::SliceStats layers;                   ///< what the slicing made (if run.layers)
  nlohmann::json report;                         ///< the part's report (if run.report)
  nuoffset::MeshRepair meshRepair;               ///< the toolpath mesh's defects and repairs
  std::optional<nuoffset::OffsetStats> offsets;  ///< measured tile by tile (tiled runs)
  /// Of the toolpath mesh as written, after its repair (refused: before it; tiled: of the
  /// streamed tiles).
  size_t toolpathTriangles = 0;
  double toolpathVolume = 0;  ///< its signed volume, world units^3
  std::string refusal;        ///< why the toolpath was not written ("" = it was)
};

/// A part whose toolpath mesh the writer refused (nothing of it written), with the part's
/// report, which states the defects (null when no report was asked for).
class PartRefused : public nuoffset::DefectiveOutput {
 public:
  PartRefused(const std::string& what, nlohmann::json report)
      : nuoffset::DefectiveOutput(what), report(std::move(report)) {}
  nlohmann::json report;
};

/// Compensate @a part with @a options, then write its toolpath STL (in the mesh's unit) and,
/// if asked, its .vdb; slice its layers into run.layerSink (not finished) and build its report.
/// The STL is written only when valid (writeValidStl: closed, oriented, manifold, zero-area
/// triangles removed; self-intersections counted with run.checkSelfIntersections). A tiled
/// run streams it tile by tile through the same checks (ValidStlStream); its 3MF is whole.
/// \throw BadInput naming run.input when nothing is left to draw (the part is thinner than
/// the cure shape everywhere); PartRefused (a DefectiveOutput, with the report when
/// run.report, output.written false) when the mesh cannot be made valid; whatever
/// compensate() and the writers throw.
PartOutcome compensateAndWrite(const LoadedPart& part, const nuoffset::MachineProfile& machine,
                               const nuoffset::CureShape& shape,
                               const nuoffset::CompensateOptions& options, const PartRun& run,
                               const nuoffset::ProgressFn& layerProgress);

}  // namespace cli
