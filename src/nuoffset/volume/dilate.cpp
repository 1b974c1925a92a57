// The dilation (forward cure simulation): the erosion's kernel in its Dilate mode, the
// layered dilation's own per-leaf kernel, and the exterior band the dilation reads.
#include "nuoffset/volume/dilate.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>

#include "nuoffset/errors.h"
#include "nuoffset/volume/kernel/cure_kernel.h"
#include "nuoffset/volume/kernel/leaf_block.h"
#include "nuoffset/volume/kernel/leaf_driver.h"
#include "nuoffset/volume/kernel/support_maximizer.h"

namespace nuoffset {

using kernel::centralDifference;
using kernel::checkUniform;
using kernel::InputAccessor;
using kernel::LeafBlock;
using kernel::LeafT;
using openvdb::Coord;
using openvdb::FloatGrid;

openvdb::FloatGrid::Ptr dilateByCureShape(const FloatGrid& toolpath, const CureShape& shape,
                                          const MorphologyOptions& options, MorphologyStats* stats,
                                          openvdb::Vec3SGrid::Ptr* normals) {
  checkUniform(toolpath, "dilateByCureShape");
  kernel::CureKernel<kernel::Morphology::Dilate> dilation(toolpath, shape, options);
  kernel::NormalRecorder recorder;
  if (normals) dilation.recordNormals(&recorder);
  FloatGrid::Ptr out = kernel::cookLeaves(
      toolpath, std::cref(dilation), options.progress,
      {"dilate", "predicted", "cancelled during the simulation", dilation.constants().background},
      stats);
  if (normals) *normals = recorder.grid(toolpath.transform());
  return out;
}

namespace {

/// Length of the vertical segment from the centre of an ellipsoid with semi-axes @a A to its
/// surface (A's units): 1 / |A^-1 e_z| with (A^-1 e_z)_i = a_i.z / |a_i|^2.
double verticalChord(const std::array<Vec3, 3>& A) {
  double s = 0;
  for (const Vec3& a : A) {
    const double q = a.z / dot(a, a);
    s += q * q;
  }
  return s > 0 ? 1 / std::sqrt(s) : 0;
}

/// The per-leaf kernel of dilateLayered: for voxel p and every drawn layer z_k within reach,
/// psi_k(p) = max(g_k, -h, h - top) with h = z_k - p_z, hc = clamp(h, 0, top of -E) and
/// g_k = min over the slice of E at depth hc of phi_H on the plane z_k; phi_P = min_k psi_k.
/// The block holds -phi_H (voxel units), so g_k is a maximisation over the slice of -E.
class LayerKernel {
 public:
  /// @a layerThickness and @a firstLayer in world units.
  LayerKernel(const FloatGrid& toolpath, const CureShape& shape, const MorphologyOptions& options,
              double layerThickness, double firstLayer)
      : toolpath_(toolpath),
        shape_(shape),
        options_(options),
        k_(kernel::KernelConstants::of(toolpath, shape, options)),
        layer_(layerThickness / k_.voxelSize),
        firstLayer_(toolpath.transform().worldToIndex({0, 0, firstLayer}).z()) {}

  const kernel::KernelConstants& constants() const { return k_; }

  void operator()(LeafT& leaf, const InputAccessor& acc, LeafBlock& block,
                  MorphologyStats& st) const {
    const openvdb::math::Transform& xform = toolpath_.transform();
    const Coord o = leaf.origin();
    const LocalShape centre = shapeAt(Vec3FromVdb(xform.indexToWorld(o.offsetBy(4))));
    kernel::LeafReach r = kernel::reachOf(centre);
    r.zp += int(std::ceil(k_.halfWidth)) + 1;  // layers up to the output band above the top
    Coord lo, hi;
    kernel::blockBounds(o, r, lo, hi);
    block.fill(acc, lo, hi, float(-k_.invVoxelSize));
    const bool smooth = block.smooth(options_.kinkTolerance, k_.clampLo, k_.clampHi);
    st.smoothLeaves += smooth;
    std::array<LocalShape, 64> columnShape;
    std::array<bool, 64> haveColumn{};
    const double wH = k_.halfWidth;
    for (auto it = leaf.beginValueOn(); it; ++it) {
      auto settle = [&](bool outside) {
        it.setValue(outside ? k_.background : -k_.background);
        it.setValueOff();
        ++(outside ? st.clampedOutside : st.clampedInside);
      };
      const Coord c = it.getCoord();
      const double f0 = -block.at(c.x(), c.y(), c.z());  // phi_H(p), voxel units
      ++st.voxels;
      const int col = ((c.x() & 7) << 3) | (c.y() & 7);
      if (k_.perVoxelShape || !haveColumn[col]) {
        columnShape[col] = shapeAt(Vec3FromVdb(xform.indexToWorld(c)));
        haveColumn[col] = true;
      }
      const LocalShape& E = columnShape[col];
      // psi_k >= max(f0 - extent - |gap|, gap): >= (f0 - extent) / 2 (phi_H is 1-Lipschitz).
      if (f0 - E.extent() - kernel::kExtentMargin > 2 * wH) {
        settle(true);
        continue;
      }
      // Straight above p, within one layer and within the bullet's vertical chord, lies a
      // drawn point of H when p is deeper inside H than a layer: p is cured.
      const double chord = verticalChord(*E.semiAxes());
      if (layer_ < chord && f0 + layer_ + kernel::kExtentMargin < -wH) {
        settle(false);
        continue;
      }
      const double phi = minOverLayers(block, E, c, smooth, st);
      if (phi >= wH || phi <= -wH) {
        settle(phi > 0);
      } else {
        it.setValue(kernel::snapToZero(phi) * float(k_.voxelSize));
        ++st.exact;
      }
    }
  }

 private:
  /// The shape at world point @a p, in voxel units, reflected (-E: the side a drawn point
  /// above cures).
  LocalShape shapeAt(const Vec3& p) const {
    return shape_.at(p).scaled(k_.invVoxelSize).reflected();
  }

  /// min over the layers within reach of voxel @a c of psi_k (voxel units), at most halfWidth.
  double minOverLayers(const LeafBlock& block, const LocalShape& E, const Coord& c, bool smooth,
                       MorphologyStats& st) const {
    const double wH = k_.halfWidth;
    const double top = E.height();  // how far above p a drawn point can cure p
    const double z = c.z();
    const int k0 = int(std::ceil((z - wH - firstLayer_) / layer_));
    const int k1 = int(std::floor((z + top + wH - firstLayer_) / layer_));
    double phi = wH;
    for (int k = k0; k <= k1; ++k) {
      const double zk = firstLayer_ + k * layer_;
      const double h = zk - z, hc = std::clamp(h, 0.0, top);
      // Signed distance to the heights this layer reaches (negative within them). The
      // drawn plane itself belongs to the layer (its rim cures there): 0.01 voxel of slack
      // keeps voxels on the plane inside rather than on a zero plateau.
      const double gap = std::max(-h - 0.01, h - top);
      if (gap >= phi) continue;
      LocalShape::Slice slice = E.sliceAt(hc);
      if (slice.empty) continue;
      slice.centre.z = 0;  // evaluated on the plane z_k itself
      kernel::SupportMaximizer<LocalShape::Slice> m{block, slice, Vec3(c.x(), c.y(), zk)};
      m.best = -std::numeric_limits<double>::max();
      Vec3 g = block.centralGradient(c.x(), c.y(), int(std::lround(zk)));
      g.z = 0;
      m.consider(dot(g, g) > 0 ? g : Vec3{1, 0, 0});
      if (!smooth) {
        static const Vec3 kSeeds[4] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
        for (const Vec3& d : kSeeds) m.consider(d);
      }
      m.refine(options_.maxIterations, !smooth);
      st.samples += m.samples;
      st.lineSearches += m.lineSearched;
      phi = std::min(phi, std::max(-m.best, gap));
    }
    return phi;
  }

  const FloatGrid& toolpath_;
  const CureShape& shape_;
  const MorphologyOptions& options_;
  kernel::KernelConstants k_;
  double layer_, firstLayer_;  ///< voxel units: z_k = firstLayer_ + k * layer_
};

}  // namespace

openvdb::FloatGrid::Ptr dilateLayered(const FloatGrid& toolpath, const CureShape& shape,
                                      double layerThickness, double firstLayer,
                                      const MorphologyOptions& options, MorphologyStats* stats) {
  checkUniform(toolpath, "dilateLayered");
  if (!(layerThickness > 0) || !std::isfinite(layerThickness) || !std::isfinite(firstLayer))
    throw BadInput("layer thickness must be a positive length");
  if (!shape.at(Vec3FromVdb(toolpath.transform().indexToWorld(openvdb::Coord(0, 0, 0)))).semiAxes())
    throw BadInput("the layered simulation needs an ellipsoid cure model (analytic galvo or a " +
                   shape.source() + "); sampled profiles support the continuous simulation");
  const LayerKernel layered(toolpath, shape, options, layerThickness, firstLayer);
  return kernel::cookLeaves(toolpath, std::cref(layered), options.progress,
                            {"dilate", "predicted", "cancelled during the layered simulation",
                             layered.constants().background},
                            stats);
}

void extendExteriorBand(FloatGrid& toolpath, const FloatGrid& part, const CureShape& shape,
                        double halfWidth, double exteriorVoxels) {
  checkUniform(toolpath, "extendExteriorBand");
  const double dx = toolpath.voxelSize()[0];
  if (!(exteriorVoxels >= halfWidth)) throw BadInput("extendExteriorBand: band too narrow");
  const float lo = float(halfWidth * dx), hi = float(exteriorVoxels * dx);
  // The part's band is the erosion's domain: bring its voxels back (settled ones are +-lo).
  toolpath.tree().topologyUnion(part.tree());
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(toolpath.tree());
  const openvdb::math::Transform& xform = toolpath.transform();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount(), 16),
                    [&](const tbb::blocked_range<size_t>& range) {
                      InputAccessor acc(part.tree());
                      for (size_t li = range.begin(); li != range.end(); ++li) {
                        LeafT& leaf = leaves.leaf(li);
                        // One shape per voxel column (as the kernel), so that the estimate is
                        // smooth across leaves: a shape per leaf jumps by about the kink tolerance
                        // at leaf faces.
                        std::array<LocalShape, 64> column;
                        std::array<bool, 64> have{};
                        const bool perVoxel = shape.dependsOnHeight();
                        for (auto it = leaf.beginValueOn(); it; ++it) {
                          const float v = *it;
                          if (v > -lo && v < lo) continue;  // exact
                          if (v <= -lo) {                   // settled inside: stays a clamp
                            it.setValue(-hi);
                            it.setValueOff();
                            continue;
                          }
                          const Coord c = it.getCoord();
                          const float f = acc.getValue(c);
                          const Vec3 g = centralDifference(acc, c);
                          // phi_F(v) + sigma_v(grad phi_F): grad in world units per world unit (2
                          // dx steps).
                          const int col = ((c.x() & 7) << 3) | (c.y() & 7);
                          if (perVoxel || !have[col]) {
                            column[col] = shape.at(Vec3FromVdb(xform.indexToWorld(c)));
                            have[col] = true;
                          }
                          const double est = f + column[col].support(g / (2 * dx));
                          it.setValue(std::clamp(float(est), lo, hi));
                        }
                      }
                    });
  openvdb::tools::changeLevelSetBackground(toolpath.tree(), hi);
  toolpath.setGridClass(openvdb::GRID_LEVEL_SET);
}

}  // namespace nuoffset
