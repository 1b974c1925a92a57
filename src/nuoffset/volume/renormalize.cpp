#include "nuoffset/volume/renormalize.h"

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <algorithm>
#include <cmath>

#include "nuoffset/errors.h"

namespace nuoffset {

openvdb::FloatGrid::Ptr renormalizeLevelSet(const openvdb::FloatGrid& grid, double halfWidth,
                                            const ProgressFn& progress) {
  reportProgress(progress, "renormalize", 0.0);
  // sdfToSdf keeps the input's active voxels: widen a narrower band first (the new voxels
  // start at the band's clamp value, which has the right sign).
  const openvdb::FloatGrid* input = &grid;
  openvdb::FloatGrid::Ptr wide;
  const double dx = grid.voxelSize()[0];
  const int more = int(std::ceil(halfWidth - grid.background() / dx - 1e-6));
  if (more > 0) {
    wide = grid.deepCopy();
    openvdb::tools::dilateActiveValues(wide->tree(), more, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                       openvdb::tools::IGNORE_TILES);
    input = wide.get();
  }
  openvdb::FloatGrid::Ptr sdf = openvdb::tools::sdfToSdf(*input, 0.0f, 1);
  wide.reset();
  if (!sdf) throw BadInput("renormalize: the level set has no zero crossing");
  // sdfToSdf leaves inactive values at +-max float; restore a proper narrow band.
  const float bg = float(halfWidth * dx);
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

openvdb::FloatGrid::Ptr widenExteriorBand(const openvdb::FloatGrid& grid, double exteriorVoxels) {
  const double dx = grid.voxelSize()[0];
  const double have = grid.background() / dx;
  const int more = std::max(1, int(std::ceil(exteriorVoxels - have)) + 1);
  openvdb::FloatGrid::Ptr wide =
      openvdb::tools::dilateSdf(grid, more, openvdb::tools::NN_FACE_EDGE_VERTEX, 1,
                                openvdb::tools::FastSweepingDomain::SWEEP_GREATER_THAN_ISOVALUE);
  if (!wide) throw BadInput("widenExteriorBand: the level set has no zero crossing");
  const float bg = float(exteriorVoxels * dx);
  for (auto it = wide->tree().beginValueOn(); it; ++it) {
    const float v = *it;
    if (!std::isfinite(v) || std::fabs(v) >= bg) {
      it.setValue(v < 0 ? -bg : bg);
      it.setValueOff();
    }
  }
  openvdb::tools::changeLevelSetBackground(wide->tree(), bg);
  wide->setGridClass(openvdb::GRID_LEVEL_SET);
  wide->setName(grid.getName());
  return wide;
}

}  // namespace nuoffset
