/// @file support_maximizer.h
/// @brief (internal, volume/) The maximum of a leaf block's field over v + E for one voxel v:
/// seeds, the support-point iteration, and the searches that finish it where it stalls.
///
/// All quantities are in voxel units (block units for values), relative to the voxel v.
/// Every evaluated value is the field at a point of v + E, so @ref SupportMaximizer::best is
/// always a lower bound of the maximum and never decreases.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <type_traits>

#include "nuoffset/geometry.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/kernel/leaf_block.h"

namespace nuoffset::kernel {

/// cos(2 degrees): a stall of the support-point iteration between gradients closer than this
/// is treated as a facet crease (see SupportMaximizer::refine).
constexpr double kFacetStallCos = 0.99939;
/// An ascent step of the support-point iteration below this (voxel units) ends it.
constexpr double kNegligibleGain = 2e-4;

/// The last bracket of a golden-section search on [0, 1]: the two inner points and their values.
struct GoldenBracket {
  double t1, f1, t2, f2;
};

/// Golden-section search for the maximum of @a f on [0, 1] (@a iterations shrinking steps,
/// after two first evaluations at 1 - r and r, r = (sqrt 5 - 1) / 2).
template <class F>
GoldenBracket goldenSectionMax(F&& f, int iterations = 10) {
  const double r = 0.5 * (std::sqrt(5.0) - 1);
  double lo = 0, hi = 1;
  double t1 = hi - r * (hi - lo), t2 = lo + r * (hi - lo);
  double f1 = f(t1), f2 = f(t2);
  for (int i = 0; i < iterations; ++i) {
    if (f1 < f2) {
      lo = t1, t1 = t2, f1 = f2;
      t2 = lo + r * (hi - lo);
      f2 = f(t2);
    } else {
      hi = t2, t2 = t1, f2 = f1;
      t1 = hi - r * (hi - lo);
      f1 = f(t1);
    }
  }
  return {t1, f1, t2, f2};
}

/// Horizontal directions of the rim seeds, every 45 degrees from +x.
inline constexpr Vec3 kRimDirections[8] = {
    {1, 0, 0},  {M_SQRT1_2, M_SQRT1_2, 0},   {0, 1, 0},  {-M_SQRT1_2, M_SQRT1_2, 0},
    {-1, 0, 0}, {-M_SQRT1_2, -M_SQRT1_2, 0}, {0, -1, 0}, {M_SQRT1_2, -M_SQRT1_2, 0}};

/// The fixed seeds of kinked leaves for one shape (one voxel column): support points of E
/// (voxel units, relative to the voxel) and the directions they maximise. They are the same
/// for every voxel of the column, so they are computed once per column.
struct ColumnSeeds {
  int count = 0;
  std::array<Vec3, 14> point, dir;

  void add(const Vec3& u, const Vec3& d) {
    point[size_t(count)] = u;
    dir[size_t(count++)] = d;
  }
  /// Seeds of @a E: its extreme points along +-x and +-y; the far end of the bullet (straight
  /// down, and along the beam where the shape has axes; up for -E); for -E also the rim in
  /// eight directions: at the top edges of a toolpath every other seed's support point lies
  /// above the toolpath. (The rim is left out for E: where the lateral seeds miss the rim's
  /// maximum, at the high edge of a tilted face, the erosion's propagation of neighbours'
  /// optima recovers most of it.)
  void build(const LocalShape& E) {
    count = 0;
    static const Vec3 kSeeds[4] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
    for (const Vec3& d : kSeeds) add(E.supportPoint(d), d);
    const double s = E.keepsAbove() ? 1 : -1;
    add(E.supportPoint({0, 0, s}), {0, 0, s});
    if (const auto axes = E.semiAxes()) add(E.supportPoint((*axes)[2] * s), (*axes)[2] * s);
    if (E.keepsAbove()) {
      const LocalShape::Rim rim = E.rim();
      for (const Vec3& d : kRimDirections) add(rim.supportPoint(d), d);
    }
  }
};

/// Maximise a block's field over v + E for one voxel v. @a Shape is a LocalShape or one of
/// its horizontal slices: anything with supportPoint(direction).
template <class Shape>
struct SupportMaximizer {
  const LeafBlock& block;
  const Shape& E;  ///< voxel units
  Vec3 v;          ///< index-space position of the voxel
  size_t samples = 0;
  bool lineSearched = false;
  /// End the refinement early at facet creases and creeping ascents (see refine). On for the
  /// erosion of meshed parts; off for the dilation, whose field above a toolpath's convex
  /// edges is curved and concave, where the iteration creeps toward the optimum.
  bool facetShortcuts = false;

  double best = 0;  ///< the largest value found (block units)
  Vec3 bestU{};     ///< where: a point of E (voxel units, relative to v)
  Vec3 bestDir{};   ///< a direction whose support point bestU is, or nearly

  /// Distinct gradient directions of the field seen at v and at the seeds (kinked leaves),
  /// with the points where they were seen. Near a kink they are the normals of the planes
  /// that meet there. Where the field is concave across the kink (a min of planes: (g_i -
  /// g_j) . (u_i - u_j) < 0), the optimum's direction lies between two of them and the
  /// support-point iteration can stall on the kink (see searchPairs); where it is convex (a
  /// max of planes) the optimum is an extreme point, which the seeds find. They are collected
  /// only when the iteration stalls: most voxels never need them.
  const ColumnSeeds* seeds = nullptr;  ///< set by considerSeeds: searchPairs when it stalls
  Vec3 gradientAtV{};
  std::array<Vec3, 6> normals{}, normalAt{};
  int normalCount = 0;
  bool concaveKink = false;

  /// Evaluate the support point of @a dir. \return the value there.
  double consider(const Vec3& dir) { return considerPoint(E.supportPoint(dir), dir); }

  /// The fixed seeds of the voxel's column, in order; @a g is the gradient at v.
  void considerSeeds(const ColumnSeeds& s, const Vec3& g) {
    for (int k = 0; k < s.count; ++k) considerPoint(s.point[size_t(k)], s.dir[size_t(k)]);
    seeds = &s;
    gradientAtV = g;
  }

  /// Evaluate point @a u of the shape; @a dir is a direction whose support point it is (or
  /// nearly), where the refinement starts its direction search. \return the value there.
  double considerPoint(const Vec3& u, const Vec3& dir) {
    const double val = block.value(v + u);
    ++samples;
    if (val > best) {
      best = val;
      bestU = u;
      bestDir = dir;
    }
    return val;
  }

  /// The support-point iteration u <- u*(grad f(v + u)) from the best seed; then, when it
  /// stalls (no ascent, or a flat field: it sits on a kink) or when @a thorough, the pair
  /// searches between the seeds' normals (if collected), Frank-Wolfe steps and a pattern
  /// search over directions. A fixed point that is reached is kept: where the field is
  /// concave over the shape it is the global maximum, and where it is convex the seeds have
  /// started the iteration at the best extreme point.
  void refine(int maxIterations, bool thorough) {
    Vec3 u = bestU, dir = normalize(bestDir);
    bool stalled = false;
    double stallCos = -1;  // cosine of the angle between the directions of the stall
    for (int it = 0; it < maxIterations; ++it) {
      Vec3 g;
      block.valueGrad(v + u, g);
      ++samples;
      const Vec3 gn = normalize(g);
      if (dot(gn, gn) == 0) {  // flat (clamped) field here
        stalled = true;
        break;
      }
      const Vec3 u2 = E.supportPoint(gn);
      const Vec3 du = u2 - u;
      if (dot(du, du) < 1e-8) break;  // optimality: u is the support point of its gradient
      const double val = block.value(v + u2);
      ++samples;
      if (val > best + 1e-9) {
        const double gain = val - best;
        best = val;
        bestU = u = u2;
        bestDir = dir = gn;
        // Creeping ascent (facet to facet on a meshed surface, each step a little higher):
        // what is left is about the last gain times a few, far below the result's accuracy.
        if (facetShortcuts && gain < kNegligibleGain) break;
        continue;
      }
      // No ascent along the fixed-point step: the optimum lies between the two directions.
      stallCos = dot(dir, gn);
      if (stallCos < 1 - 1e-12) searchBetween(dir, gn);
      stalled = true;
      break;
    }
    if (!stalled && !thorough) return;
    if (seeds) searchPairs();
    // A stall between nearly parallel gradients is a facet crease of a meshed surface: the
    // search between them has found the optimum's direction to within the crease angle
    // theta, and Frank-Wolfe and the pattern search are local refinements around it, which
    // could still gain about extent * theta^2 (under 0.01 voxel for theta < 2 degrees and
    // extents below 8 voxels). They are kept for real edges and corners.
    if (facetShortcuts && stalled && !thorough && stallCos > kFacetStallCos) return;
    frankWolfe(8);
    // Near a vertex of the field (three or more planes meet) the optimal direction is a
    // two-parameter family: finish with a pattern search on the sphere of directions.
    if constexpr (std::is_same_v<Shape, LocalShape>) searchAround();
  }

 private:
  void addNormal(const Vec3& g, const Vec3& u) {
    const Vec3 n = normalize(g);
    if (dot(n, n) == 0 || normalCount == int(normals.size())) return;
    for (int i = 0; i < normalCount; ++i)
      if (dot(normals[i], n) > 0.95) return;
    normals[normalCount] = n;
    normalAt[normalCount++] = u;
  }

  /// Golden-section searches between every concave pair of the normals at v and at the seeds.
  void searchPairs() {
    addNormal(gradientAtV, {});
    for (int k = 0; k < seeds->count; ++k) {
      Vec3 g;
      block.valueGrad(v + seeds->point[size_t(k)], g);
      ++samples;
      addNormal(g, seeds->point[size_t(k)]);
    }
    for (int i = 0; i < normalCount; ++i)
      for (int j = i + 1; j < normalCount; ++j)
        if (dot(normals[i] - normals[j], normalAt[i] - normalAt[j]) < 0) {
          concaveKink = true;
          searchBetween(normals[i], normals[j]);
        }
  }

  /// Golden-section search over directions between @a a and @a b (unit vectors) for the
  /// support point with the largest value; for concave regions where the iteration
  /// oscillates.
  void searchBetween(const Vec3& a, const Vec3& b) {
    lineSearched = true;
    goldenSectionMax([&](double t) {
      const Vec3 d = normalize(a * (1 - t) + b * t);
      const Vec3 u = E.supportPoint(d);
      ++samples;
      const double val = block.value(v + u);
      if (val > best) {
        best = val;
        bestU = u;
        bestDir = d;
      }
      return val;
    });
  }

  /// Pattern search over directions around bestDir: steps along two tangents, halved when
  /// no neighbour beats the current direction, from 0.4 rad down to 0.002 rad (at most 160
  /// samples). It climbs from the current direction's own value, which may lie below the
  /// best found so far.
  void searchAround() {
    const Vec3 d = normalize(bestDir);
    if (dot(d, d) == 0) return;
    const Vec3 t1 = normalize(std::fabs(d.x) < 0.9 ? cross(d, {1, 0, 0}) : cross(d, {0, 1, 0}));
    const Vec3 t2 = cross(d, t1);
    auto valueAt = [&](double x, double y) {
      const Vec3 dir = normalize(d + t1 * x + t2 * y);
      const Vec3 u = E.supportPoint(dir);
      const double val = block.value(v + u);
      ++samples;
      if (val > best) best = val, bestU = u, bestDir = dir;
      return val;
    };
    double a = 0, b = 0, cur = valueAt(0, 0);
    const size_t budget = samples + 160;
    for (double step = 0.4; step > 0.002 && samples < budget;) {
      bool moved = false;
      for (int k = 0; k < 4 && !moved; ++k) {
        const double x = a + (k == 0 ? step : k == 1 ? -step : 0);
        const double y = b + (k == 2 ? step : k == 3 ? -step : 0);
        const double val = valueAt(x, y);
        if (val > cur + 1e-12) a = x, b = y, cur = val, moved = true;
      }
      if (!moved) step *= 0.5;
    }
  }

  /// Frank-Wolfe steps from bestU: toward the support point of the gradient, with a golden-
  /// section line search on the segment (inside the convex shape). Converges to the global
  /// maximum where the field is concave over the shape (near convex features of a
  /// toolpath, for the dilation), where the support-point iteration can stall on a kink.
  void frankWolfe(int iterations) {
    Vec3 previous{};
    for (int it = 0; it < iterations; ++it) {
      Vec3 g;
      block.valueGrad(v + bestU, g);
      ++samples;
      if (dot(g, g) == 0) return;
      // The gradient flipped: bestU sits on a kink (two planes of the field meet), where
      // Frank-Wolfe zig-zags; the optimum's direction lies between the two gradients.
      g = normalize(g);
      if (dot(previous, previous) > 0 && dot(previous, g) < 0.95) searchBetween(previous, g);
      previous = g;
      const Vec3 x = bestU, d = E.supportPoint(g) - x;
      if (dot(d, d) < 1e-10) return;
      auto f = [&](double t) {
        const Vec3 u = x + d * t;
        const double val = block.value(v + u);
        ++samples;
        return val;
      };
      const GoldenBracket s = goldenSectionMax(f);
      const double t = s.f1 > s.f2 ? s.t1 : s.t2, ft = std::max(s.f1, s.f2), f1end = f(1.0);
      const double tb = f1end > ft ? 1.0 : t, fb = std::max(f1end, ft);
      if (!(fb > best + 1e-9)) return;
      best = fb;
      bestU = x + d * tb;
    }
  }
};

}  // namespace nuoffset::kernel
