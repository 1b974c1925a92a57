#include "nuoffset/volume/renormalize.h"

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/Prune.h>

#include "nuoffset/errors.h"

namespace nuoffset {

openvdb::FloatGrid::Ptr renormalizeLevelSet(const openvdb::FloatGrid& grid, double halfWidth,
                                            const ProgressFn& progress) {
  reportProgress(progress, "renormalize", 0.0);
  openvdb::FloatGrid::Ptr sdf = openvdb::tools::sdfToSdf(grid, 0.0f, 1);
  if (!sdf) throw BadInput("renormalize: the level set has no zero crossing");
  // sdfToSdf leaves inactive values at +-max float; restore a proper narrow band.
  const float bg = float(halfWidth * grid.voxelSize()[0]);
  for (auto it = sdf->tree().beginValueOn(); it; ++it) {
    const float v = *it;
    if (std::fabs(v) >= bg) {
      it.setValue(v < 0 ? -bg : bg);
      it.setValueOff();
    }
  }
  openvdb::tools::changeLevelSetBackground(sdf->tree(), bg);
  openvdb::tools::pruneLevelSet(sdf->tree());
  sdf->setGridClass(openvdb::GRID_LEVEL_SET);
  sdf->setName(grid.getName());
  reportProgress(progress, "renormalize", 1.0);
  return sdf;
}

}  // namespace nuoffset
