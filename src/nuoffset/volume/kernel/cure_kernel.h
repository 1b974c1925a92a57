/// @file cure_kernel.h
/// @brief (internal, volume/) The per-leaf kernel of the erosion and the dilation by a
/// location-dependent cure shape, one class in two compile-time modes.
///
/// Erode computes max over u in E_v of phi(v + u); Dilate computes min over e in E_v of
/// phi(v - e) = -max over u in -E_v of -phi(v + u). The leaf block holds sign * phi (voxel
/// units, sign +1 / -1 by mode) and the shape is E or -E, so one maximiser serves both.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>

#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/kernel/cover_balls.h"
#include "nuoffset/volume/kernel/leaf_block.h"
#include "nuoffset/volume/kernel/leaf_driver.h"
#include "nuoffset/volume/kernel/normal_recorder.h"
#include "nuoffset/volume/kernel/support_maximizer.h"
#include "nuoffset/volume/morphology.h"

namespace nuoffset::kernel {

enum class Morphology { Erode, Dilate };

/// Constants of one run of a kernel, shared read-only by all threads.
struct KernelConstants {
  double voxelSize = 0;     ///< world units
  double invVoxelSize = 0;  ///< 1 / voxelSize
  double halfWidth = 0;     ///< the output band, voxels
  float background = 0;     ///< halfWidth * voxelSize, world units: every settled voxel's value
  float clampLo = 0, clampHi = 0;  ///< the input band's clamp values, block units (inputClamps)
  bool perVoxelShape = false;      ///< the shape depends on height: no sharing per column

  /// The constants for @a input (uniform voxels) and @a options.
  static KernelConstants of(const openvdb::FloatGrid& input, const CureShape& shape,
                            const MorphologyOptions& options) {
    KernelConstants k;
    k.voxelSize = input.voxelSize()[0];
    k.invVoxelSize = 1.0 / k.voxelSize;
    k.halfWidth = options.halfWidth;
    k.background = float(options.halfWidth * k.voxelSize);
    inputClamps(input, options, k.clampLo, k.clampHi);
    k.perVoxelShape = shape.dependsOnHeight();
    return k;
  }
};

/// Slack (voxel units) of CoverBalls' upper bound on the block's trilinear field over v + E:
/// sqrt(3) from a sampled point to the corners of its cell, sqrt(3) / 2 from the ball's
/// centre to the corners its trilinear value weighs, and a little for rounding.
constexpr double kCoverSlack = 1.7320508 + 0.8660254 + 1e-3;

/// Margin (voxel units) of the settling bound from a voxel's own value: v + E reaches at most
/// extent(E) from v, plus this for rounding.
constexpr double kExtentMargin = 0.05;

template <Morphology M>
class CureKernel {
 public:
  static constexpr double kSign = M == Morphology::Erode ? 1.0 : -1.0;

  CureKernel(const openvdb::FloatGrid& input, const CureShape& shape,
             const MorphologyOptions& options)
      : input_(input),
        shape_(shape),
        options_(options),
        k_(KernelConstants::of(input, shape, options)) {}

  const KernelConstants& constants() const { return k_; }

  /// Record the normal of the result's level set at every voxel it computes exactly (the
  /// input's gradient at the voxel's maximiser, times the mode's sign) into @a recorder.
  void recordNormals(NormalRecorder* recorder) { normals_ = recorder; }

  /// One leaf of the output (a copy of the input's leaf): every active voxel settled by a
  /// bound or maximised, then, in kinked leaves of the erosion, the neighbours' optima
  /// propagated.
  void operator()(LeafT& leaf, const InputAccessor& acc, LeafBlock& block,
                  MorphologyStats& st) const {
    LeafPass pass(*this, leaf, acc, block, st);
    for (auto it = leaf.beginValueOn(); it; ++it) pass.voxel(it);
    pass.propagateOptima();
    if (normals_) normals_->add(leaf.origin(), pass.normals());
  }

 private:
  using VoxelIter = typename LeafT::ValueOnIter;

  /// The shape the maximiser works with at world point @a p, in voxel units: E, or -E for
  /// the dilation.
  LocalShape shapeAt(const Vec3& p) const {
    const LocalShape E = shape_.at(p).scaled(k_.invVoxelSize);
    if constexpr (M == Morphology::Erode) return E;
    return E.reflected();
  }

  /// Whether a block value (sign * phi) of @a positive sign is outside the result.
  static bool outsideIfPositive(bool positive) { return positive == (kSign > 0); }

  /// Maximisers of one leaf's voxels, for the propagation.
  struct LeafOptima {
    std::array<uint8_t, 512> maximised;
    std::array<double, 512> best;
    std::array<Vec3, 512> u, dir;
  };

  /// One leaf's state: its block, its per-column shapes, bounds and seeds.
  class LeafPass {
   public:
    LeafPass(const CureKernel& kernel, LeafT& leaf, const InputAccessor& acc, LeafBlock& block,
             MorphologyStats& st)
        : K(kernel), k(kernel.k_), leaf_(leaf), B(block), st_(st) {
      const openvdb::math::Transform& xform = K.input_.transform();
      const openvdb::Coord o = leaf.origin();
      centre_ = K.shapeAt(Vec3FromVdb(xform.indexToWorld(o.offsetBy(4))));
      openvdb::Coord lo, hi;
      blockBounds(o, reachOf(centre_), lo, hi);
      block.fill(acc, lo, hi, float(kSign * k.invVoxelSize));
      // Erosion only (the dilation's maximiser, for simulations, is left as it was), and only
      // where a column shares one shape.
      propagate_ = M == Morphology::Erode && !k.perVoxelShape;
      if (propagate_) optima().maximised.fill(0);
      smooth_ = B.classify(K.options_.kinkTolerance, k.clampLo, k.clampHi, convexFree_);
      // |phi(v+u) - phi(v) - g.u| <= tol/2 * (|u_x| + |u_y| + |u_z|)^2 <= 1.5 tol |u|^2, plus
      // the shape's variation across the leaf and rounding.
      extent_ = centre_.extent();
      curvatureMargin_ = 1.5 * K.options_.kinkTolerance * extent_ * extent_ + 0.1;
      st_.smoothLeaves += smooth_;
      if (K.normals_) normals().clear();
    }

    /// The normals recorded in this leaf so far (with recordNormals).
    static LeafNormals& normals() {
      thread_local LeafNormals n;
      return n;
    }

    /// Settle by bounds, or seed, refine, record and store one active voxel.
    void voxel(VoxelIter& it) {
      const openvdb::Coord c = it.getCoord();
      const double f0 = B.at(c.x(), c.y(), c.z());
      ++st_.voxels;
      if (settledByOwnValue(it, f0)) return;
      Vec3 g = B.centralGradient(c.x(), c.y(), c.z());
      if (dot(g, g) == 0) g = {0, 0, -1};
      if (settledByLinearisation(it, f0, g)) return;
      const int col = columnOf(c);
      if (settledByCoverBalls(it, c, f0, col)) return;
      SupportMaximizer<LocalShape> m = seed(c, f0, g, col);
      if (m.best < k.halfWidth) m.refine(K.options_.maxIterations, false);
      st_.samples += m.samples;
      st_.lineSearches += m.lineSearched;
      record(it.pos(), m);
      store(it.pos(), m);
      count(m.best, +1);
    }

    /// PatchMatch-style propagation of the leaf's optima: in a forward and a backward sweep,
    /// every maximised voxel tries its three preceding (then following) neighbours' optimal
    /// points and refines from one that is higher. A neighbour in the same column shares the
    /// voxel's shape, so its point is tried as it is; one in the next column gives its
    /// optimal direction, whose support point in the voxel's own shape is tried. Both are
    /// points of v + E_v, so the result is still a lower bound of the maximum, and never
    /// lower than before. The seeds and the refinement from the best of them find a local
    /// maximum; on faceted parts (facets about as wide as E) or at the high edge of a tilted
    /// face the global one is often in another basin, which a neighbour found.
    /// Skipped: voxels settled more than a voxel inside, and neighbours whose optimal
    /// direction lies within kFacetStallCos of the voxel's own (one basin, already climbed).
    void propagateOptima() {
      if (!anyMaximised_) return;
      LeafOptima& L = optima();
      for (int pass = 0; pass < 2; ++pass) {
        const int step = pass == 0 ? -1 : 1;
        for (int n = 0; n < 512; ++n) {
          const int idx = pass == 0 ? n : 511 - n;
          if (!L.maximised[size_t(idx)]) continue;
          if (L.best[size_t(idx)] < -k.halfWidth - 1) continue;
          const Vec3 own = L.dir[size_t(idx)];
          const int x = idx >> 6, y = (idx >> 3) & 7, z = idx & 7;
          const openvdb::Coord c = leaf_.offsetToGlobalCoord(openvdb::Index(idx));
          const Vec3 p(c.x(), c.y(), c.z());
          const LocalShape& E = columnShape_[size_t((x << 3) | y)];
          double best = L.best[size_t(idx)];
          Vec3 bu{}, bd{};
          bool improved = false;
          auto tryPoint = [&](const Vec3& u, const Vec3& d) {
            const double val = B.value(p + u);
            ++st_.samples;
            if (val > best + 1e-9) best = val, bu = u, bd = d, improved = true;
          };
          if (z + step >= 0 && z + step < 8 && L.maximised[size_t(idx + step)] &&
              dot(own, L.dir[size_t(idx + step)]) < kFacetStallCos)
            tryPoint(L.u[size_t(idx + step)], L.dir[size_t(idx + step)]);
          for (int o : {8, 64}) {
            const int coord = o == 8 ? y : x;
            const int nb = idx + o * step;
            if (coord + step < 0 || coord + step >= 8 || !L.maximised[size_t(nb)]) continue;
            const Vec3 d = L.dir[size_t(nb)];
            if (dot(own, d) >= kFacetStallCos) continue;
            tryPoint(E.supportPoint(d), d);
          }
          if (!improved) continue;
          SupportMaximizer<LocalShape> m{B, E, p};
          m.facetShortcuts = M == Morphology::Erode;
          m.best = best;
          m.bestU = bu;
          m.bestDir = bd;
          if (m.best < k.halfWidth) m.refine(K.options_.maxIterations, false);
          st_.samples += m.samples;
          const double old = L.best[size_t(idx)];
          L.best[size_t(idx)] = m.best;
          L.u[size_t(idx)] = m.bestU;
          L.dir[size_t(idx)] = normalize(m.bestDir);
          count(old, -1);
          count(m.best, +1);
          ++st_.propagated;
          store(openvdb::Index(idx), m);
        }
      }
    }

   private:
    /// Per thread, reused by every leaf (haveSeeds_ says which columns are current).
    static std::array<ColumnSeeds, 64>& columnSeeds() {
      thread_local std::array<ColumnSeeds, 64> seeds;
      return seeds;
    }
    static LeafOptima& optima() {
      thread_local LeafOptima L;
      return L;
    }

    /// Settle @a it at the output band's clamp; @a positive is the sign of the block's value.
    void settle(VoxelIter& it, bool positive) {
      const bool outside = outsideIfPositive(positive);
      it.setValue(outside ? k.background : -k.background);
      it.setValueOff();
      ++(outside ? st_.clampedOutside : st_.clampedInside);
    }

    /// The bounds from the voxel's own value: v is in E_v, so the maximum is at least f0;
    /// the field is 1-Lipschitz, so it is at most f0 + extent.
    bool settledByOwnValue(VoxelIter& it, double f0) {
      if (f0 >= k.halfWidth) {
        settle(it, true);
        return true;
      }
      if (f0 + extent_ + kExtentMargin < -k.halfWidth) {
        settle(it, false);
        return true;
      }
      return false;
    }

    /// Kink-free leaves: the field over v + E_v is its linearisation within curvatureMargin_,
    /// so the first-order value (with the leaf's shape, which varies by far less than the
    /// margin across a leaf) settles voxels well outside the output band.
    bool settledByLinearisation(VoxelIter& it, double f0, const Vec3& g) {
      if (!smooth_) return false;
      const double est = f0 + centre_.support(g);
      if (est > k.halfWidth + curvatureMargin_ || est < -k.halfWidth - curvatureMargin_) {
        settle(it, est > 0);
        return true;
      }
      return false;
    }

    /// The column of @a c in the leaf, with its shape made current (one shape per voxel
    /// column unless the model depends on height).
    int columnOf(const openvdb::Coord& c) {
      const int col = ((c.x() & 7) << 3) | (c.y() & 7);
      if (k.perVoxelShape || !haveColumn_[col]) {
        columnShape_[col] = K.shapeAt(Vec3FromVdb(K.input_.transform().indexToWorld(c)));
        columnCover_[col].reset();
        haveColumn_[col] = true;
        haveSeeds_[col] = false;
      }
      return col;
    }

    /// Deep voxels of kinked leaves, where no first-order estimate holds: an upper bound of
    /// the field over v + E from a few samples. phi is 1-Lipschitz, so within each covering
    /// ball the trilinear field stays below its value at the centre plus the radius and
    /// kCoverSlack (also with the band's clamp values, which lie above phi inside and below
    /// it outside). A voxel it settles is one the maximiser would settle too, so the result
    /// does not change.
    bool settledByCoverBalls(VoxelIter& it, const openvdb::Coord& c, double f0, int col) {
      if (smooth_ || !(f0 < -k.halfWidth - kCoverSlack - 1.0)) return false;
      if (!columnCover_[col]) columnCover_[col].emplace(columnShape_[col]);
      const CoverBalls& cover = *columnCover_[col];
      if (!cover.count) return false;
      const Vec3 p(c.x(), c.y(), c.z());
      double bound = -std::numeric_limits<double>::infinity();
      for (int n = 0; n < cover.count; ++n)
        bound = std::max(bound, B.value(p + cover.centre[size_t(n)]) + cover.radius[size_t(n)]);
      if (!(bound + kCoverSlack < -k.halfWidth)) return false;
      ++st_.coverSettled;
      settle(it, false);
      return true;
    }

    /// How far below v's own value (voxels) the gradient's support point must lie to count as
    /// lower (seed): more than rounding.
    static constexpr double kRidgeDrop = 1e-4;

    /// The maximiser of voxel @a c started at v itself, the support point of the gradient
    /// @a g and, in leaves with convex kinks or where the field at that support point lies
    /// below v's own value, the column's fixed seeds. The field falls from v to the support
    /// point of its gradient only across a ridge between them (a concave kink, such as the
    /// medial plane of a gap between two plates), and the iteration from v then stalls at
    /// once, while the maximum lies on the ridge in another direction.
    SupportMaximizer<LocalShape> seed(const openvdb::Coord& c, double f0, const Vec3& g, int col) {
      const LocalShape& E = columnShape_[col];
      SupportMaximizer<LocalShape> m{B, E, Vec3(c.x(), c.y(), c.z())};
      m.facetShortcuts = M == Morphology::Erode;
      m.best = f0;
      m.bestDir = g;  // where the searches start if no seed beats v itself
      const double along = m.consider(g);
      if (m.best < k.halfWidth && (!convexFree_ || along < f0 - kRidgeDrop)) {
        if (!haveSeeds_[col]) {
          columnSeeds()[col].build(E);
          haveSeeds_[col] = true;
        }
        m.considerSeeds(columnSeeds()[col], g);
      }
      return m;
    }

    /// Keep the voxel's optimum for the propagation.
    void record(openvdb::Index idx, const SupportMaximizer<LocalShape>& m) {
      if (!propagate_) return;
      LeafOptima& L = optima();
      L.maximised[idx] = 1;
      L.best[idx] = m.best;
      L.u[idx] = m.bestU;
      L.dir[idx] = normalize(m.bestDir);
      anyMaximised_ = true;
    }

    /// Write a maximised voxel's result, m.best (block units, max over the shape of
    /// sign * phi): settled at the band's clamp and inactive, or exact (world units), with its
    /// normal sign * m.bestDir (the envelope theorem's gradient) when normals are recorded.
    void store(openvdb::Index idx, const SupportMaximizer<LocalShape>& m) {
      const double best = m.best;
      const bool outside = outsideIfPositive(best > 0);
      if (best >= k.halfWidth || best <= -k.halfWidth) {
        leaf_.setValueOff(idx, outside ? k.background : -k.background);
        if (K.normals_) normals().set.reset(idx);
        return;
      }
      leaf_.setValueOn(idx, snapToZero(kSign * best) * float(k.voxelSize));
      if (K.normals_) normals().record(idx, hermiteNormal(m));
    }

    /// The normal of the result at a maximised voxel: sign * grad(sign * phi) at the optimum
    /// v + u*. Off the rim, u* is the support point of bestDir, whose optimality condition
    /// makes bestDir that gradient (exact also where phi has a kink at the optimum). On the
    /// rim (the clip plane z = v_z) a whole cone of directions has the same support point, so
    /// the field's own trilinear gradient there is taken instead.
    Vec3 hermiteNormal(const SupportMaximizer<LocalShape>& m) const {
      Vec3 d = m.bestDir;
      if (std::fabs(m.bestU.z) < 1e-9) {
        Vec3 g;
        B.valueGrad(m.v + m.bestU, g);
        if (dot(g, g) > 0) d = g;
      }
      return normalize(d) * kSign;
    }

    /// Count a result in the statistics: @a delta is +1, or -1 to take back an earlier count.
    void count(double best, int delta) {
      const bool outside = outsideIfPositive(best > 0);
      size_t& n = best >= k.halfWidth || best <= -k.halfWidth
                      ? (outside ? st_.clampedOutside : st_.clampedInside)
                      : st_.exact;
      n = delta > 0 ? n + 1 : n - 1;
    }

    const CureKernel& K;
    const KernelConstants& k;
    LeafT& leaf_;
    LeafBlock& B;
    MorphologyStats& st_;
    LocalShape centre_;
    double extent_ = 0, curvatureMargin_ = 0;
    bool smooth_ = false, convexFree_ = true, propagate_ = false, anyMaximised_ = false;
    std::array<LocalShape, 64> columnShape_;
    std::array<std::optional<CoverBalls>, 64> columnCover_;
    std::array<bool, 64> haveColumn_{}, haveSeeds_{};
  };

  const openvdb::FloatGrid& input_;
  const CureShape& shape_;
  const MorphologyOptions& options_;
  KernelConstants k_;
  NormalRecorder* normals_ = nullptr;
};

}  // namespace nuoffset::kernel
