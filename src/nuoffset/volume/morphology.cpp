#include "nuoffset/volume/morphology.h"

namespace nuoffset {

void MorphologyStats::merge(const MorphologyStats& o) {
  voxels += o.voxels;
  coverSettled += o.coverSettled;
  clampedOutside += o.clampedOutside;
  clampedInside += o.clampedInside;
  exact += o.exact;
  samples += o.samples;
  lineSearches += o.lineSearches;
  leaves += o.leaves;
  smoothLeaves += o.smoothLeaves;
  propagated += o.propagated;
}

}  // namespace nuoffset
