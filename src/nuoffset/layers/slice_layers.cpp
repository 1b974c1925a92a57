#include "nuoffset/layers/slice_layers.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>

#include "nuoffset/detail/progress_relay.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/slice_level_set.h"

namespace nuoffset {

std::vector<Layer> sliceLayers(const openvdb::FloatGrid& grid, const SliceOptions& o) {
  const double T = o.layerThickness;
  if (!(T > 0) || !std::isfinite(T)) throw BadInput("layer thickness must be a positive length");
  if (!std::isfinite(o.firstLayer)) throw BadInput("first layer height must be finite");
  const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (box.empty()) return {};
  const double dx = grid.voxelSize()[0];
  const double zmin = grid.transform().indexToWorld(box.min()).z();
  const double zmax = grid.transform().indexToWorld(box.max()).z();
  const long k0 = std::max(1L, long(std::ceil((zmin - o.firstLayer) / T)));
  const long k1 = long(std::floor((zmax - o.firstLayer) / T));
  if (k1 < k0) return {};
  if (k1 - k0 > 10'000'000) throw BadInput("more than 10 million layers; check the thickness");
  const double tol = o.simplifyTolerance > 0 ? o.simplifyTolerance : 0.05 * dx;
  std::vector<Layer> layers(size_t(k1 - k0 + 1));
  std::atomic<size_t> done{0};
  detail::ProgressRelay relay(o.progress, "slice");
  tbb::parallel_for(size_t(0), layers.size(), [&](size_t i) {
    if (relay.cancelled()) return;
    Layer& L = layers[i];
    L.z = o.firstLayer + double(k0 + long(i)) * T;
    for (Contour& c : sliceLevelSet(grid, L.z)) {
      Contour s = simplifyContour(c, tol);
      s.part = o.part;
      if (s.points.size() >= 3) L.contours.push_back(std::move(s));
    }
    const size_t n = ++done;
    if (n % 16 == 0 || n == layers.size()) relay.report(double(n) / double(layers.size()));
  });
  if (relay.cancelled()) throw Cancelled("cancelled during slicing");
  std::vector<Layer> out;
  for (Layer& L : layers)
    if (!L.contours.empty()) out.push_back(std::move(L));
  return out;
}

}  // namespace nuoffset
