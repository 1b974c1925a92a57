#include "nuoffset/volume/kernel/leaf_driver.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tree/LeafManager.h>

#include <atomic>
#include <chrono>
#include <limits>
#include <string>

#include "nuoffset/detail/progress_relay.h"
#include "nuoffset/errors.h"

namespace nuoffset::kernel {

namespace {

/// Leaf-count progress from worker threads, throttled to one call every 0.2 s.
class ParallelProgress {
 public:
  ParallelProgress(const ProgressFn& fn, const char* stage, size_t total)
      : relay_(fn, stage), total_(total) {}
  /// Count @a n more leaves done. \return false when cancelled.
  bool advance(size_t n) {
    const size_t done = done_.fetch_add(n) + n;
    if (relay_.cancelled() || !relay_.active()) return !relay_.cancelled();
    const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
    auto last = last_.load();
    if (now - last < 200'000'000 && done < total_) return true;
    if (!last_.compare_exchange_strong(last, now)) return true;
    return relay_.report(total_ ? double(done) / double(total_) : 1.0);
  }
  bool cancelled() const { return relay_.cancelled(); }

 private:
  detail::ProgressRelay relay_;
  size_t total_;
  std::atomic<size_t> done_{0};
  std::atomic<long long> last_{0};
};

}  // namespace

openvdb::FloatGrid::Ptr cookLeaves(const openvdb::FloatGrid& input, const LeafKernelFn& kernel,
                                   const ProgressFn& fn, const LeafRun& run,
                                   MorphologyStats* statsOut) {
  openvdb::FloatGrid::Ptr out = input.deepCopy();
  if (run.region) out->tree().clip(*run.region);
  out->setName(run.gridName);
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(out->tree());
  struct Local {
    LeafBlock block;
    MorphologyStats stats;
  };
  tbb::enumerable_thread_specific<Local> locals;
  ParallelProgress progress(fn, run.stage, leaves.leafCount());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount(), 8),
                    [&](const tbb::blocked_range<size_t>& range) {
                      if (progress.cancelled()) return;
                      Local& local = locals.local();
                      InputAccessor acc(input.tree());
                      for (size_t li = range.begin(); li != range.end(); ++li)
                        kernel(leaves.leaf(li), acc, local.block, local.stats);
                      progress.advance(range.size());
                    });
  if (progress.cancelled()) throw Cancelled(run.cancelMessage);

  MorphologyStats total;
  for (const Local& l : locals) total.merge(l.stats);
  total.leaves = leaves.leafCount();
  if (statsOut) *statsOut = total;
  // Settled voxels, the input's inactive voxels and tiles, the background: +-clamp by sign.
  openvdb::tools::changeLevelSetBackground(out->tree(), run.background);
  out->tree().prune();
  out->setGridClass(openvdb::GRID_LEVEL_SET);
  return out;
}

void checkUniform(const openvdb::FloatGrid& g, const char* what) {
  if (!g.hasUniformVoxels()) throw BadInput(std::string(what) + ": the grid needs uniform voxels");
  if (!g.transform().isLinear())
    throw BadInput(std::string(what) + ": the grid needs a linear transform");
}

void inputClamps(const openvdb::FloatGrid& input, const MorphologyOptions& options, float& reach,
                 float& far) {
  reach = options.interiorBand > 0 ? -float(options.interiorBand) + 0.25f
                                   : -std::numeric_limits<float>::max();
  far = float(input.background() / input.voxelSize()[0]) - 0.25f;
}

}  // namespace nuoffset::kernel
