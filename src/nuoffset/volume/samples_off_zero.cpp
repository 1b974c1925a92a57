#include "nuoffset/volume/samples_off_zero.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace nuoffset {

SamplesOffZero::SamplesOffZero(openvdb::FloatGrid& grid, double floorWorld) {
  const float floor = float(floorWorld);
  if (!(floor > 0)) return;
  grid.tree().getNodes(leaves_);
  moved_.resize(leaves_.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves_.size(), 64),
                    [&](const tbb::blocked_range<size_t>& range) {
                      for (size_t i = range.begin(); i != range.end(); ++i) {
                        auto& leaf = *leaves_[i];
                        for (auto it = leaf.beginValueOn(); it; ++it) {
                          const float v = *it;
                          if (!(std::fabs(v) < floor)) continue;
                          moved_[i].push_back({uint32_t(it.pos()), v});
                          it.setValue(v < 0 ? -floor : floor);
                        }
                      }
                    });
  for (const auto& m : moved_) count_ += m.size();
}

SamplesOffZero::~SamplesOffZero() {
  for (size_t i = 0; i < leaves_.size(); ++i)
    for (const Moved& m : moved_[i]) leaves_[i]->setValueOnly(m.offset, m.value);
}

}  // namespace nuoffset
