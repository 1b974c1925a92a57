// The per-part report of compensate, shared by `compensate` and `job`.
#pragma once

#include <string>

#include "cli_common.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/report/report.h"

namespace cli {

/// What a part's run produced besides the compensation itself.
struct PartOutputs {
  std::string input, output;  ///< mesh read, toolpath STL written
  std::string layers;         ///< CLI file ("" = none)
  size_t layerCount = 0;
  double layerThickness = 0;
  double voxelFlag = 0, tolerance = 0, adaptivity = 0;  ///< as requested (profile unit)
  double seconds = 0;
};

/// Fill the report of one compensated part (placed @a placement, loaded as @a part).
nuoffset::CompensationReport partReport(const LoadedPart& part,
                                        const nuoffset::Placement& placement,
                                        const nuoffset::MachineProfile& machine,
                                        const nuoffset::CureShape& shape,
                                        const nuoffset::CompensateResult& r,
                                        const PartOutputs& out);

/// Write the part, toolpath and compensation grids of @a r (with descriptions) to @a path,
/// lengths scaled by @a back (profile unit to mesh unit).
void writeCompensationVdb(const std::string& path, const nuoffset::CompensateResult& r,
                          const std::map<std::string, std::string>& meta, double back);

}  // namespace cli
