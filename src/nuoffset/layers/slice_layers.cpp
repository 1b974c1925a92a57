#include "nuoffset/layers/slice_layers.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>

#include "nuoffset/detail/progress_relay.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/detail/section_segments.h"
#include "nuoffset/layers/slice_level_set.h"

namespace nuoffset {

namespace {

/// Layers sliced together before they are passed on: enough to keep both cores busy, few
/// enough that a batch of a large platform's layers stays small.
constexpr size_t kBatchLayers = 32;

void checkSliceOptions(const SliceOptions& o) {
  const double T = o.layerThickness;
  if (!(T > 0) || !std::isfinite(T)) throw BadInput("layer thickness must be a positive length");
  if (!std::isfinite(o.firstLayer)) throw BadInput("first layer height must be finite");
  if (o.hatch) checkHatchOptions(*o.hatch);
}

/// The planes k0 .. k1 (k >= 1) within the index z range [zmin, zmax] of a grid's active
/// voxels; k1 < k0 when none.
std::pair<long, long> planeRange(const openvdb::math::Transform& xform,
                                 const openvdb::CoordBBox& box, const SliceOptions& o) {
  const double T = o.layerThickness;
  const double zmin = xform.indexToWorld(box.min()).z();
  const double zmax = xform.indexToWorld(box.max()).z();
  const long k0 = std::max(1L, long(std::ceil((zmin - o.firstLayer) / T)));
  const long k1 = long(std::floor((zmax - o.firstLayer) / T));
  if (k1 - k0 > 10'000'000) throw BadInput("more than 10 million layers; check the thickness");
  return {k0, k1};
}

using SectionFn = std::function<std::vector<Contour>(long k, double z)>;

/// The layers of planes k0 .. k1 from their sections (@a sectionAt: the toolpath's contours,
/// @a referenceAt: the reference's): simplified, filled, passed on a batch at a time.
SliceStats emitLayers(long k0, long k1, double voxelSize, const SliceOptions& o,
                      const SectionFn& sectionAt, const SectionFn& referenceAt, LayerSink& sink) {
  SliceStats stats;
  if (k1 < k0) return stats;
  const double T = o.layerThickness;
  const double tol = o.simplifyTolerance > 0 ? o.simplifyTolerance : 0.05 * voxelSize;
  std::optional<HatchOptions> hatch = o.hatch;
  if (hatch && !(hatch->quantum > 0)) hatch->quantum = 1e-4 * voxelSize;
  const size_t total = size_t(k1 - k0 + 1);
  std::atomic<size_t> done{0};
  detail::ProgressRelay relay(o.progress, "slice");
  std::vector<Layer> batch;
  for (size_t first = 0; first < total; first += kBatchLayers) {
    const size_t n = std::min(kBatchLayers, total - first);
    batch.assign(n, Layer{});
    stats.maxLayersHeld = std::max(stats.maxLayersHeld, n);
    tbb::parallel_for(size_t(0), n, [&](size_t i) {
      if (relay.cancelled()) return;
      const long k = k0 + long(first + i);
      Layer& L = batch[i];
      L.z = o.firstLayer + double(k) * T;
      for (Contour& c : sectionAt(k, L.z)) {
        Contour s = simplifyContour(c, tol);
        s.part = o.part;
        if (s.points.size() >= 3) L.contours.push_back(std::move(s));
      }
      if (!L.contours.empty()) {
        if (hatch) fillLayer(L, k, *hatch);
        if (referenceAt) L.reference = referenceAt(k, L.z);
      }
      const size_t m = ++done;
      if (m % 16 == 0 || m == total) relay.report(double(m) / double(total));
    });
    if (relay.cancelled()) throw Cancelled("cancelled during slicing");
    for (const Layer& L : batch) {
      if (L.contours.empty()) continue;
      ++stats.layers;
      stats.contours += L.contours.size();
      stats.hatches += L.hatches.size();
      stats.lengths += layerPathLengths(L);
      sink.add(L);
    }
  }
  return stats;
}

}  // namespace

SliceStats sliceLayers(const openvdb::FloatGrid& grid, const SliceOptions& o, LayerSink& sink) {
  checkSliceOptions(o);
  const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (box.empty()) return {};
  const auto [k0, k1] = planeRange(grid.transform(), box, o);
  SectionFn reference;
  if (o.reference) reference = [&](long, double z) { return sliceLevelSet(*o.reference, z); };
  return emitLayers(
      k0, k1, grid.voxelSize()[0], o, [&](long, double z) { return sliceLevelSet(grid, z); },
      reference, sink);
}

std::vector<Layer> sliceLayers(const openvdb::FloatGrid& grid, const SliceOptions& o) {
  LayerCollector all;
  sliceLayers(grid, o, all);
  return std::move(all.layers);
}

namespace {

/// The active voxels' box of what a tile contributes to the assembled grid: the leaves whose
/// origin lies in @a cells and the active tiles of upper nodes, clipped to @a cells (x, y).
openvdb::CoordBBox activeBoxOfTile(const openvdb::FloatGrid& grid,
                                   const openvdb::CoordBBox& cells) {
  openvdb::CoordBBox box;
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    if (!detail::inColumns(cells, leaf->origin()) || leaf->isEmpty()) continue;
    openvdb::CoordBBox b;
    leaf->evalActiveBoundingBox(b, /*visitVoxels=*/true);
    box.expand(b);
  }
  auto it = grid.tree().cbeginValueOn();
  it.setMaxDepth(it.getLeafDepth() - 1);  // active tiles only
  for (; it; ++it) {
    openvdb::CoordBBox b;
    it.getBoundingBox(b);
    b = openvdb::CoordBBox(openvdb::Coord(std::max(b.min().x(), cells.min().x()),
                                          std::max(b.min().y(), cells.min().y()), b.min().z()),
                           openvdb::Coord(std::min(b.max().x(), cells.max().x()),
                                          std::min(b.max().y(), cells.max().y()), b.max().z()));
    if (!b.empty()) box.expand(b);
  }
  return box;
}

/// The index z range of the leaves whose origin lies in @a cells (x, y).
std::pair<int, int> leafRowsOfTile(const openvdb::FloatGrid& grid,
                                   const openvdb::CoordBBox& cells) {
  int lo = INT32_MAX, hi = INT32_MIN;
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf) {
    const openvdb::Coord o = leaf->origin();
    if (!detail::inColumns(cells, o)) continue;
    lo = std::min(lo, o.z());
    hi = std::max(hi, o.z() + 7);
  }
  return {lo, hi};
}

/// The pieces of one grid's sections, plane by plane, gathered from its tiles.
struct PlanePieces {
  std::vector<detail::SectionSegment> segments;
  std::vector<detail::SeamCrossing> seam;
};

class PieceStore {
 public:
  /// Cut @a grid's tile @a cells at every plane k >= 1 whose voxel rows meet its leaves.
  void add(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& cells, const SliceOptions& o) {
    const auto [lo, hi] = leafRowsOfTile(grid, cells);
    if (lo > hi) return;
    const double T = o.layerThickness;
    // Index z of plane k, as sliceLevelSet computes it from the plane's height.
    auto zIndex = [&](long k) {
      return grid.transform().worldToIndex(openvdb::Vec3d(0, 0, o.firstLayer + double(k) * T)).z();
    };
    const double zlo = grid.transform().indexToWorld(openvdb::Vec3d(0, 0, lo - 1)).z();
    const double zhi = grid.transform().indexToWorld(openvdb::Vec3d(0, 0, hi + 1)).z();
    const long k0 = std::max(1L, long(std::floor((zlo - o.firstLayer) / T)));
    const long k1 = long(std::ceil((zhi - o.firstLayer) / T));
    if (k1 < k0) return;
    std::vector<PlanePieces> cut(size_t(k1 - k0 + 1));
    tbb::parallel_for(size_t(0), cut.size(), [&](size_t i) {
      detail::appendSectionSegments(grid, zIndex(k0 + long(i)), &cells, cut[i].segments,
                                    &cut[i].seam);
    });
    for (size_t i = 0; i < cut.size(); ++i) {
      if (cut[i].segments.empty() && cut[i].seam.empty()) continue;
      PlanePieces& p = planes_[k0 + long(i)];
      p.segments.insert(p.segments.end(), cut[i].segments.begin(), cut[i].segments.end());
      p.seam.insert(p.seam.end(), cut[i].seam.begin(), cut[i].seam.end());
      bytes_ += cut[i].segments.size() * sizeof(detail::SectionSegment) +
                cut[i].seam.size() * sizeof(detail::SeamCrossing);
    }
  }

  /// Plane k's contours (its pieces released); none when it has no pieces.
  std::vector<Contour> take(long k) {
    std::unique_lock<std::mutex> lock(mutex_);
    auto it = planes_.find(k);
    if (it == planes_.end()) return {};
    PlanePieces p = std::move(it->second);
    lock.unlock();
    return detail::linkSectionSegments(p.segments, p.seam);
  }

  size_t bytes() const { return bytes_; }

 private:
  std::map<long, PlanePieces> planes_;
  std::mutex mutex_;
  size_t bytes_ = 0;
};

}  // namespace

class TiledSlicer::Impl {
 public:
  explicit Impl(const SliceOptions& o) : o_(o) {
    checkSliceOptions(o);
    o_.reference = nullptr;
  }

  void addTile(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& cells,
               const openvdb::FloatGrid* reference) {
    if (!transform_) {
      transform_ = grid.transform().copy();
    }
    const openvdb::CoordBBox b = activeBoxOfTile(grid, cells);
    if (!b.empty()) active_.expand(b);
    toolpath_.add(grid, cells, o_);
    if (reference) {
      reference_.add(*reference, cells, o_);
      withReference_ = true;
    }
  }

  SliceStats finish(LayerSink& sink) {
    if (active_.empty() || !transform_) return {};
    const auto [k0, k1] = planeRange(*transform_, active_, o_);
    SectionFn reference;
    if (withReference_) reference = [&](long k, double) { return reference_.take(k); };
    return emitLayers(
        k0, k1, transform_->voxelSize()[0], o_, [&](long k, double) { return toolpath_.take(k); },
        reference, sink);
  }

  size_t heldBytes() const { return toolpath_.bytes() + reference_.bytes(); }

 private:
  SliceOptions o_;
  openvdb::math::Transform::Ptr transform_;  ///< the first tile's (all tiles share it)
  openvdb::CoordBBox active_;
  PieceStore toolpath_, reference_;
  bool withReference_ = false;
};

TiledSlicer::TiledSlicer(const SliceOptions& options) : impl_(std::make_unique<Impl>(options)) {}
TiledSlicer::~TiledSlicer() = default;

void TiledSlicer::addTile(const openvdb::FloatGrid& toolpath, const openvdb::CoordBBox& cells,
                          const openvdb::FloatGrid* reference) {
  impl_->addTile(toolpath, cells, reference);
}

SliceStats TiledSlicer::finish(LayerSink& sink) {
  return impl_->finish(sink);
}

size_t TiledSlicer::heldBytes() const {
  return impl_->heldBytes();
}

}  // namespace nuoffset
