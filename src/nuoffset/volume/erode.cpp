// The erosion kernel. OpenVDB core + LeafManager only (no MeshToVolume here).
#include "nuoffset/volume/erode.h"
#include "nuoffset/volume/dilate.h"

#include "nuoffset/detail/cover_balls.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>
#include <vector>

#include "nuoffset/detail/progress_relay.h"
#include "nuoffset/detail/trilinear.h"
#include "nuoffset/errors.h"

namespace nuoffset {

namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using openvdb::FloatTree;
using LeafT = FloatTree::LeafNodeType;
using openvdb::Index;

/// A dense copy of phi_F (in voxel units) around one leaf, reaching as far as E_v does.
/// Layout matches OpenVDB leaves: z fastest, then y, then x.
class Block {
 public:
  void fill(const openvdb::tree::ValueAccessor<const FloatTree>& acc, const Coord& lo,
            const Coord& hi, float scale) {
    lo_ = lo;
    nx_ = hi.x() - lo.x() + 1;
    ny_ = hi.y() - lo.y() + 1;
    nz_ = hi.z() - lo.z() + 1;
    data_.resize(size_t(nx_) * ny_ * nz_);
    auto floor8 = [](int v) { return v & ~7; };
    for (int lx = floor8(lo.x()); lx <= hi.x(); lx += 8) {
      const int x0 = std::max(lx, lo.x()), x1 = std::min(lx + 7, hi.x());
      for (int ly = floor8(lo.y()); ly <= hi.y(); ly += 8) {
        const int y0 = std::max(ly, lo.y()), y1 = std::min(ly + 7, hi.y());
        for (int lz = floor8(lo.z()); lz <= hi.z(); lz += 8) {
          const int z0 = std::max(lz, lo.z()), z1 = std::min(lz + 7, hi.z());
          const Coord origin(lx, ly, lz);
          const LeafT* leaf = acc.probeConstLeaf(origin);
          if (leaf) {
            const float* src = leaf->buffer().data();
            for (int x = x0; x <= x1; ++x)
              for (int y = y0; y <= y1; ++y) {
                const float* s = src + (((x & 7) << 6) | ((y & 7) << 3) | (z0 & 7));
                float* d = &data_[index(x, y, z0)];
                for (int z = z0; z <= z1; ++z) *d++ = *s++ * scale;
              }
          } else {
            const float v = acc.getValue(origin) * scale;  // tile or background (signed)
            for (int x = x0; x <= x1; ++x)
              for (int y = y0; y <= y1; ++y) {
                float* d = &data_[index(x, y, z0)];
                for (int z = z0; z <= z1; ++z) *d++ = v;
              }
          }
        }
      }
    }
  }

  float at(int x, int y, int z) const { return data_[index(x, y, z)]; }

  /// True when phi_F has no kink in the block: every second difference along x, y and z is
  /// below @a tol (voxel units). Kinks (edges and corners of F, the medial axis inside it)
  /// are where phi_F over E_v can have several local maxima; elsewhere the support-point
  /// iteration from the gradient seed alone reaches the global maximum.
  /// Stencils touching the band's clamp values (>= hi or <= lo) are skipped: the clamp is
  /// not a feature of F, and values there never win the maximum for an unclamped voxel.
  bool smooth(float tol, float lo, float hi) const {
    bool convexFree = true;
    return classify(tol, lo, hi, convexFree);
  }

  /// As smooth(), and also whether no second difference exceeds +tol (@a convexFree): the
  /// field may bend down (concave: the support-point iteration's fixed point is the global
  /// maximum) but has no convex kink, where several local maxima need the extra seeds.
  bool classify(float tol, float lo, float hi, bool& convexFree) const {
    const size_t sy = size_t(nz_), sx = size_t(ny_) * nz_;
    // Branch-free over each z row (it vectorizes): a stencil counts when none of its three
    // values is a clamp value; it bends when |d2| > tol, and convexly when d2 > tol.
    int bends = 0, convex = 0;
    for (int x = 1; x + 1 < nx_ && !(bends && convex); ++x)
      for (int y = 1; y + 1 < ny_; ++y) {
        const float* c = &data_[size_t(x) * sx + size_t(y) * sy];
        int rowBends = 0, rowConvex = 0;
        for (int z = 1; z + 1 < nz_; ++z) {
          const float b = c[z];
          const float a[3] = {c[z - 1], c[z - sy], c[z - sx]};
          const float e[3] = {c[z + 1], c[z + sy], c[z + sx]};
          for (int k = 0; k < 3; ++k) {
            const float top = std::max(std::max(a[k], b), e[k]);
            const float bottom = std::min(std::min(a[k], b), e[k]);
            const int valid = int(top < hi) & int(bottom > lo);
            const float d2 = a[k] + e[k] - 2 * b;
            rowBends |= valid & int(std::fabs(d2) > tol);
            rowConvex |= valid & int(d2 > tol);
          }
        }
        bends |= rowBends;
        convex |= rowConvex;
      }
    convexFree = !convex;
    return !bends;
  }

  /// Trilinear value at index-space point p (must lie inside the block).
  double value(const Vec3& p) const {
    double c[2][2][2], fx, fy, fz;
    corners(p, c, fx, fy, fz);
    return detail::trilinearValue(c, fx, fy, fz);
  }

  /// Trilinear value and its gradient at p.
  double valueGrad(const Vec3& p, Vec3& g) const {
    double c[2][2][2], fx, fy, fz, d[3];
    corners(p, c, fx, fy, fz);
    const double v = detail::trilinearValueGrad(c, fx, fy, fz, d);
    g = {d[0], d[1], d[2]};
    return v;
  }

  /// Central-difference gradient at an integer voxel.
  Vec3 centralGradient(int x, int y, int z) const {
    return {0.5 * (at(x + 1, y, z) - at(x - 1, y, z)), 0.5 * (at(x, y + 1, z) - at(x, y - 1, z)),
            0.5 * (at(x, y, z + 1) - at(x, y, z - 1))};
  }

 private:
  void corners(const Vec3& p, double (&c)[2][2][2], double& fx, double& fy, double& fz) const {
    const int i = floorInt(p.x), j = floorInt(p.y), k = floorInt(p.z);
    fx = p.x - i, fy = p.y - j, fz = p.z - k;
    const float* q = &data_[index(i, j, k)];
    const size_t sy = size_t(nz_), sx = size_t(ny_) * nz_;
    c[0][0][0] = q[0], c[0][0][1] = q[1], c[0][1][0] = q[sy], c[0][1][1] = q[sy + 1];
    c[1][0][0] = q[sx], c[1][0][1] = q[sx + 1], c[1][1][0] = q[sx + sy],
    c[1][1][1] = q[sx + sy + 1];
  }
  /// floor(t) for |t| < 2^31: the same value as std::floor, without its handling of huge
  /// values (which made up a fifth of the erosion's time).
  static int floorInt(double t) {
    const int i = int(t);
    return i - int(t < double(i));
  }
  size_t index(int x, int y, int z) const {
    return (size_t(x - lo_.x()) * ny_ + size_t(y - lo_.y())) * nz_ + size_t(z - lo_.z());
  }
  Coord lo_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> data_;
};

/// cos(2 degrees): a stall of the support-point iteration between gradients closer than this
/// is treated as a facet crease (see VoxelMaximizer::refine).
constexpr double kFacetStallCos = 0.99939;
/// An ascent step of the support-point iteration below this (voxel units) ends it.
constexpr double kNegligibleGain = 2e-4;

const Vec3 kRimDirections[8] = {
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
  void build(const LocalShape& E) {
    count = 0;
    static const Vec3 kSeeds[4] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
    for (const Vec3& d : kSeeds) add(E.supportPoint(d), d);
    // The far end of the bullet: straight down and along the beam (up for -E).
    const double s = E.keepsAbove() ? 1 : -1;
    add(E.supportPoint({0, 0, s}), {0, 0, s});
    if (E.isEllipsoid()) add(E.supportPoint(E.axes()[2] * s), E.axes()[2] * s);
    // The rim (the drawn plane's level) in eight directions, for -E: at the top edges of a
    // toolpath every other seed's support point lies above the toolpath. (Left out for E:
    // where the lateral seeds miss the rim's maximum, at the high edge of a tilted face, the
    // erosion's propagation of neighbours' optima recovers most of it; see propagateOptima.)
    // A sampled shape's widest points along horizontal directions are its rim points.
    if (E.keepsAbove()) {
      if (E.isEllipsoid()) {
        const LocalShape::Slice rim = E.sliceAt(0);
        for (const Vec3& d : kRimDirections) add(rim.supportPoint(d), d);
      } else {
        for (const Vec3& d : kRimDirections) add(E.supportPoint(d), d);
      }
    }
  }
};

/// Maximise the block's field over v + E for one voxel. All quantities in voxel units,
/// relative to v. Shape is a LocalShape or one of its horizontal slices: anything with
/// supportPoint(direction).
template <class Shape>
struct VoxelMaximizer {
  const Block& block;
  const Shape& E;  // voxel units
  Vec3 v;          // index-space position of the voxel
  size_t samples = 0;
  bool lineSearched = false;
  /// End the refinement early at facet creases and creeping ascents (see refine). On for the
  /// erosion of meshed parts; off for the dilation, whose field above a toolpath's convex
  /// edges is curved and concave, where the iteration creeps toward the optimum.
  bool facetShortcuts = false;

  double best = 0;
  Vec3 bestU{}, bestDir{};

  void consider(const Vec3& dir) { considerPoint(E.supportPoint(dir), dir); }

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
  void addNormal(const Vec3& g, const Vec3& u) {
    const Vec3 n = normalize(g);
    if (dot(n, n) == 0 || normalCount == int(normals.size())) return;
    for (int i = 0; i < normalCount; ++i)
      if (dot(normals[i], n) > 0.95) return;
    normals[normalCount] = n;
    normalAt[normalCount++] = u;
  }
  /// The fixed seeds of the voxel's column, in order; @a g is the gradient at v.
  void considerSeeds(const ColumnSeeds& s, const Vec3& g) {
    for (int k = 0; k < s.count; ++k) considerPoint(s.point[size_t(k)], s.dir[size_t(k)]);
    seeds = &s;
    gradientAtV = g;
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

  /// Evaluate point u of the shape; @a dir is a direction whose support point it is (or
  /// nearly), where the refinement starts its direction search.
  void considerPoint(const Vec3& u, const Vec3& dir) {
    const double val = block.value(v + u);
    ++samples;
    if (val > best) {
      best = val;
      bestU = u;
      bestDir = dir;
    }
  }

  /// Golden-section search over directions between a and b (unit vectors) for the support
  /// point with the largest phi_F; for concave regions where the iteration oscillates.
  void searchBetween(const Vec3& a, const Vec3& b) {
    lineSearched = true;
    auto f = [&](double t) {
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
    };
    const double r = 0.5 * (std::sqrt(5.0) - 1);
    double lo = 0, hi = 1;
    double t1 = hi - r * (hi - lo), t2 = lo + r * (hi - lo);
    double f1 = f(t1), f2 = f(t2);
    for (int i = 0; i < 10; ++i) {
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
  }

  /// Pattern search over directions around bestDir: steps along two tangents, halved when
  /// no neighbour beats the current direction, from 0.4 rad down to 0.002 rad. It climbs
  /// from the current direction's own value, which may lie below the best found so far.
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
    const double r = 0.5 * (std::sqrt(5.0) - 1);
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
      double lo = 0, hi = 1, t1 = hi - r, t2 = r, f1 = f(t1), f2 = f(t2);
      for (int i = 0; i < 10; ++i) {
        if (f1 < f2) {
          lo = t1, t1 = t2, f1 = f2, t2 = lo + r * (hi - lo), f2 = f(t2);
        } else {
          hi = t2, t2 = t1, f2 = f1, t1 = hi - r * (hi - lo), f1 = f(t1);
        }
      }
      const double t = f1 > f2 ? t1 : t2, ft = std::max(f1, f2), f1end = f(1.0);
      const double tb = f1end > ft ? 1.0 : t, fb = std::max(f1end, ft);
      if (!(fb > best + 1e-9)) return;
      best = fb;
      bestU = x + d * tb;
    }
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
};

/// A value within rounding of zero (voxel units) as exactly zero, so that a surface lying on
/// a voxel row (a face at a multiple of the voxel size) has one sign there (zero counts as
/// outside for the mesher) instead of rounding noise, which makes ambiguous cells and pinched,
/// non-manifold vertices.
inline float snapToZero(double v) {
  return std::fabs(v) < 1e-6 ? 0.0f : float(v);
}

struct LeafReach {
  int xm, xp, ym, yp, zm, zp;  // voxels E_v reaches toward -x, +x, -y, +y, -z, +z
};

LeafReach reachOf(const LocalShape& E) {
  auto up = [](double s) { return s > 1e-9 ? int(std::ceil(s + 0.05)) : 0; };
  return {up(E.support({-1, 0, 0})), up(E.support({1, 0, 0})),  up(E.support({0, -1, 0})),
          up(E.support({0, 1, 0})),  up(E.support({0, 0, -1})), up(E.support({0, 0, 1}))};
}

/// The block around leaf origin @a o that a shape with reach @a r needs: +1 for trilinear
/// stencils and central differences, +1 for the shape's variation within the leaf.
void blockBounds(const Coord& o, const LeafReach& r, Coord& lo, Coord& hi) {
  lo = Coord(o.x() - r.xm - 2, o.y() - r.ym - 2, o.z() - r.zm - 2);
  hi = Coord(o.x() + 7 + r.xp + 2, o.y() + 7 + r.yp + 2, o.z() + 7 + (r.zp ? r.zp + 2 : 1));
}

/// Leaf-count progress from worker threads, throttled to one call every 0.2 s.
class ParallelProgress {
 public:
  ParallelProgress(const ProgressFn& fn, const char* stage, size_t total)
      : relay_(fn, stage), total_(total) {}
  /// Returns false when cancelled.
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

void checkUniform(const FloatGrid& g, const char* what) {
  if (!g.hasUniformVoxels()) throw BadInput(std::string(what) + ": the grid needs uniform voxels");
  if (!g.transform().isLinear())
    throw BadInput(std::string(what) + ": the grid needs a linear transform");
}

/// Slack (voxel units) of CoverBalls' upper bound on the block's trilinear field over v + E:
/// sqrt(3) from a sampled point to the corners of its cell, sqrt(3) / 2 from the ball's
/// centre to the corners its trilinear value weighs, and a little for rounding.
constexpr double kCoverSlack = 1.7320508 + 0.8660254 + 1e-3;

/// The per-leaf body of erodeByCureShape and dilateByCureShape: constants of the run, shared
/// read-only by all threads. With sign = +1 it computes max over E_v of phi (erosion); with
/// sign = -1 it computes -max over -E_v of -phi = min over e in E_v of phi(v - e) (dilation):
/// the block holds sign * phi, so one maximiser serves both.
struct LeafEroder {
  const FloatGrid& part;
  const CureShape& shape;
  const ErodeOptions& options;
  double sign;  // +1 erosion, -1 dilation
  double dx, invDx, wH;
  float bgOut;             // +-halfWidth in world units: the value of every settled voxel
  float clampLo, clampHi;  // the input band's clamp values in block units (with a margin)
  bool perVoxelShape;

  /// The shape the maximiser works with at world point @a p, in voxel units.
  LocalShape shapeAt(const Vec3& p) const {
    const LocalShape E = shape.at(p).scaled(invDx);
    return sign > 0 ? E : E.reflected();
  }

  void operator()(LeafT& leaf, const openvdb::tree::ValueAccessor<const FloatTree>& acc,
                  Block& block, ErodeStats& st) const {
    const openvdb::math::Transform& xform = part.transform();
    const Coord o = leaf.origin();
    const LocalShape centre = shapeAt(Vec3FromVdb(xform.indexToWorld(o.offsetBy(4))));
    Coord lo, hi;
    blockBounds(o, reachOf(centre), lo, hi);
    block.fill(acc, lo, hi, float(sign * invDx));
    const Block& B = block;
    std::array<LocalShape, 64> columnShape;
    std::array<std::optional<detail::CoverBalls>, 64> columnCover;
    std::array<bool, 64> haveColumn{}, haveSeeds{};
    // Per thread, reused by every leaf (haveSeeds says which columns are current).
    thread_local std::array<ColumnSeeds, 64> columnSeeds;
    // Erosion only (the dilation's maximiser, for simulations, is left as it was), and only
    // where a column shares one shape.
    const bool propagate = sign > 0 && !perVoxelShape;
    thread_local LeafOptima L;
    if (propagate) L.maximised.fill(0);
    bool anyMaximised = false;
    bool convexFree = true;
    const bool smooth = B.classify(options.kinkTolerance, clampLo, clampHi, convexFree);
    // |phi(v+u) - phi(v) - g.u| <= tol/2 * (|u_x| + |u_y| + |u_z|)^2 <= 1.5 tol |u|^2, plus
    // the shape's variation across the leaf and rounding.
    const double ext = centre.extent();
    const double curvatureMargin = 1.5 * options.kinkTolerance * ext * ext + 0.1;
    st.smoothLeaves += smooth;
    // Inactive voxels keep the part's +-background here; erodeByCureShape resets them.
    for (auto it = leaf.beginValueOn(); it; ++it) {
      // Settle at the band's clamp; @a positive is the sign of the block's value.
      auto settle = [&](bool positive) {
        const bool outside = positive == (sign > 0);
        it.setValue(outside ? bgOut : -bgOut);
        it.setValueOff();
        ++(outside ? st.clampedOutside : st.clampedInside);
      };
      const Coord c = it.getCoord();
      const double f0 = B.at(c.x(), c.y(), c.z());
      ++st.voxels;
      if (f0 >= wH) {  // v is in E_v, so phi_H >= phi_F(v)
        settle(true);
        continue;
      }
      if (f0 + ext + 0.05 < -wH) {  // phi_F is 1-Lipschitz
        settle(false);
        continue;
      }
      Vec3 g = B.centralGradient(c.x(), c.y(), c.z());
      if (dot(g, g) == 0) g = {0, 0, -1};
      if (smooth) {
        // Kink-free: phi_F over E_v is its linearisation within curvatureMargin, so the
        // first-order value (with the leaf's shape, which varies by far less than the margin
        // across a leaf) settles voxels well outside the output band.
        const double est = f0 + centre.support(g);
        if (est > wH + curvatureMargin || est < -wH - curvatureMargin) {
          settle(est > 0);
          continue;
        }
      }
      // One shape per voxel column unless the model depends on height.
      const int col = ((c.x() & 7) << 3) | (c.y() & 7);
      if (perVoxelShape || !haveColumn[col]) {
        columnShape[col] = shapeAt(Vec3FromVdb(xform.indexToWorld(c)));
        columnCover[col].reset();
        haveColumn[col] = true;
        haveSeeds[col] = false;
      }
      const LocalShape& E = columnShape[col];
      if (!smooth && f0 < -wH - kCoverSlack - 1.0) {
        // Deep voxels of kinked leaves, where no first-order estimate holds: an upper bound
        // of the field over v + E from a few samples. phi_F is 1-Lipschitz, so within each
        // covering ball the trilinear field stays below its value at the centre plus the
        // radius and kCoverSlack (also with the band's clamp values, which lie above phi_F
        // inside and below it outside). It settles voxels beside walls and under kinks that
        // the bound from the voxel alone (f0 + extent) leaves to the maximiser; a voxel it
        // settles is one the maximiser would settle too, so the result does not change.
        if (!columnCover[col]) columnCover[col].emplace(E);
        const detail::CoverBalls& cover = *columnCover[col];
        if (cover.count) {
          const Vec3 p(c.x(), c.y(), c.z());
          double bound = -std::numeric_limits<double>::infinity();
          for (int k = 0; k < cover.count; ++k)
            bound = std::max(bound, B.value(p + cover.centre[size_t(k)]) + cover.radius[size_t(k)]);
          if (bound + kCoverSlack < -wH) {
            ++st.coverSettled;
            settle(false);
            continue;
          }
        }
      }
      VoxelMaximizer<LocalShape> m{B, E, Vec3(c.x(), c.y(), c.z())};
      m.facetShortcuts = sign > 0;
      m.best = f0;
      m.bestDir = g;  // where the searches start if no seed beats v itself
      m.consider(g);
      if (m.best < wH && !convexFree) {
        if (!haveSeeds[col]) {
          columnSeeds[col].build(E);
          haveSeeds[col] = true;
        }
        m.considerSeeds(columnSeeds[col], g);
      }
      if (m.best < wH) m.refine(options.maxIterations, false);
      st.samples += m.samples;
      st.lineSearches += m.lineSearched;
      if (propagate) {
        const Index idx = it.pos();
        L.maximised[idx] = 1;
        L.best[idx] = m.best;
        L.u[idx] = m.bestU;
        L.dir[idx] = normalize(m.bestDir);
        anyMaximised = true;
      }
      store(leaf, it.pos(), m.best);
      count(m.best, +1, st);
    }
    if (anyMaximised) propagateOptima(leaf, B, columnShape, L, st);
  }

  /// Maximisers of one leaf's voxels, for propagateOptima.
  struct LeafOptima {
    std::array<uint8_t, 512> maximised;
    std::array<double, 512> best;
    std::array<Vec3, 512> u, dir;
  };

  /// PatchMatch-style propagation of the leaf's optima: in a forward and a backward sweep,
  /// every maximised voxel tries its three preceding (then following) neighbours' optimal
  /// points and refines from one that is higher. A neighbour in the same column shares the
  /// voxel's shape, so its point is tried as it is; one in the next column gives its optimal
  /// direction, whose support point in the voxel's own shape is tried. Both are points of
  /// v + E_v, so the result is still a lower bound of the maximum, and never lower than
  /// before.
  ///
  /// Why: the seeds and the refinement from the best of them find a local maximum, and on
  /// faceted parts (facets about as wide as E) or at the high edge of a tilted face the
  /// global one is often in another basin, which a neighbour found. On a 320-facet sphere
  /// this takes the largest miss against brute force from 0.51 to 0.016 voxel
  /// (tests/volume/test_erode_brute.cpp); on the armadillo at 0.003 in it raises 384,000
  /// voxels, 43,700 of them by more than 0.05 voxel and at most by 0.52.
  ///
  /// A neighbour whose optimal direction lies within 2 degrees of the voxel's own is skipped:
  /// the two points lie in one basin, where the iteration has already climbed (the same bound
  /// as kFacetStallCos). That and skipping voxels settled more than a voxel inside cut the
  /// cost from 35% to 15% of the erosion's time; against trying every neighbour, 45 voxels
  /// of the armadillo end lower by more than 0.05 voxel (at most 0.13).
  void propagateOptima(LeafT& leaf, const Block& B, const std::array<LocalShape, 64>& columnShape,
                       LeafOptima& L, ErodeStats& st) const {
    for (int pass = 0; pass < 2; ++pass) {
      const int step = pass == 0 ? -1 : 1;
      for (int k = 0; k < 512; ++k) {
        const int idx = pass == 0 ? k : 511 - k;
        if (!L.maximised[size_t(idx)]) continue;
        // Settled more than a voxel inside: on the armadillo no neighbour's optimum raised a
        // voxel by more than 0.52 voxel, so these stay settled.
        if (L.best[size_t(idx)] < -wH - 1) continue;
        const Vec3 own = L.dir[size_t(idx)];
        const int x = idx >> 6, y = (idx >> 3) & 7, z = idx & 7;
        const Coord c = leaf.offsetToGlobalCoord(Index(idx));
        const Vec3 p(c.x(), c.y(), c.z());
        const LocalShape& E = columnShape[size_t((x << 3) | y)];
        double best = L.best[size_t(idx)];
        Vec3 bu{}, bd{};
        bool improved = false;
        auto tryPoint = [&](const Vec3& u, const Vec3& d) {
          const double val = B.value(p + u);
          ++st.samples;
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
        VoxelMaximizer<LocalShape> m{B, E, p};
        m.facetShortcuts = sign > 0;
        m.best = best;
        m.bestU = bu;
        m.bestDir = bd;
        if (m.best < wH) m.refine(options.maxIterations, false);
        st.samples += m.samples;
        const double old = L.best[size_t(idx)];
        L.best[size_t(idx)] = m.best;
        L.u[size_t(idx)] = m.bestU;
        L.dir[size_t(idx)] = normalize(m.bestDir);
        count(old, -1, st);
        count(m.best, +1, st);
        ++st.propagated;
        store(leaf, Index(idx), m.best);
      }
    }
  }

  /// Write a maximised voxel's result, @a best (block units, max over E_v of sign * phi):
  /// settled at the band's clamp and inactive, or exact.
  void store(LeafT& leaf, Index idx, double best) const {
    const bool outside = (best > 0) == (sign > 0);
    if (best >= wH || best <= -wH)
      leaf.setValueOff(idx, outside ? bgOut : -bgOut);
    else
      leaf.setValueOn(idx, snapToZero(sign * best) * float(dx));
  }

  /// Count that result in @a st: @a delta is +1, or -1 to take back an earlier count.
  void count(double best, int delta, ErodeStats& st) const {
    const bool outside = (best > 0) == (sign > 0);
    size_t& n =
        best >= wH || best <= -wH ? (outside ? st.clampedOutside : st.clampedInside) : st.exact;
    n = delta > 0 ? n + 1 : n - 1;
  }
};

/// Length of the vertical segment from the centre of an ellipsoid to its surface: for axes
/// a_i, 1 / |A^-1 e_z| with (A^-1 e_z)_i = a_i.z / |a_i|^2.
double verticalChord(const LocalShape& E) {
  double s = 0;
  for (const Vec3& a : E.axes()) {
    const double q = a.z / dot(a, a);
    s += q * q;
  }
  return s > 0 ? 1 / std::sqrt(s) : 0;
}

/// The per-leaf body of dilateLayered: for voxel p and every drawn layer z_k within reach,
/// psi_k(p) = max(g_k, -h, h - top) with h = z_k - p_z, hc = clamp(h, 0, top of -E) and
/// g_k = min over the slice of E at depth hc of phi_H on the plane z_k; phi_P = min_k psi_k.
/// The block holds -phi_H (voxel units), so g_k is a maximisation over the slice of -E.
struct LeafLayerDilator {
  const FloatGrid& toolpath;
  const CureShape& shape;
  const ErodeOptions& options;
  double dx, invDx, wH;
  double layer, firstLayer;  // voxel units: z_k = firstLayer + k * layer
  float bgOut;
  float clampLo, clampHi;
  bool perVoxelShape;

  LocalShape shapeAt(const Vec3& p) const { return shape.at(p).scaled(invDx).reflected(); }

  void operator()(LeafT& leaf, const openvdb::tree::ValueAccessor<const FloatTree>& acc,
                  Block& block, ErodeStats& st) const {
    const openvdb::math::Transform& xform = toolpath.transform();
    const Coord o = leaf.origin();
    const LocalShape centre = shapeAt(Vec3FromVdb(xform.indexToWorld(o.offsetBy(4))));
    LeafReach r = reachOf(centre);
    r.zp += int(std::ceil(wH)) + 1;  // layers up to the output band above the shape's top
    Coord lo, hi;
    blockBounds(o, r, lo, hi);
    block.fill(acc, lo, hi, float(-invDx));
    const Block& B = block;
    const bool smooth = B.smooth(options.kinkTolerance, clampLo, clampHi);
    st.smoothLeaves += smooth;
    std::array<LocalShape, 64> columnShape;
    std::array<bool, 64> haveColumn{};
    for (auto it = leaf.beginValueOn(); it; ++it) {
      auto settle = [&](bool outside) {
        it.setValue(outside ? bgOut : -bgOut);
        it.setValueOff();
        ++(outside ? st.clampedOutside : st.clampedInside);
      };
      const Coord c = it.getCoord();
      const double f0 = -B.at(c.x(), c.y(), c.z());  // phi_H(p), voxel units
      ++st.voxels;
      const int col = ((c.x() & 7) << 3) | (c.y() & 7);
      if (perVoxelShape || !haveColumn[col]) {
        columnShape[col] = shapeAt(Vec3FromVdb(xform.indexToWorld(c)));
        haveColumn[col] = true;
      }
      const LocalShape& E = columnShape[col];
      const double top = E.height();  // how far above p a drawn point can cure p
      // psi_k >= max(f0 - extent - |gap|, gap): >= (f0 - extent) / 2 (phi_H is 1-Lipschitz).
      if (f0 - E.extent() - 0.05 > 2 * wH) {
        settle(true);
        continue;
      }
      // Straight above p, within one layer and within the bullet's vertical chord, lies a
      // drawn point of H when p is deeper inside H than a layer: p is cured.
      const double chord = verticalChord(E);
      if (layer < chord && f0 + layer + 0.05 < -wH) {
        settle(false);
        continue;
      }
      const double z = c.z();
      const int k0 = int(std::ceil((z - wH - firstLayer) / layer));
      const int k1 = int(std::floor((z + top + wH - firstLayer) / layer));
      double phi = wH;  // min over layers of psi_k, voxel units
      for (int k = k0; k <= k1; ++k) {
        const double zk = firstLayer + k * layer;
        const double h = zk - z, hc = std::clamp(h, 0.0, top);
        // Signed distance to the heights this layer reaches (negative within them). The
        // drawn plane itself belongs to the layer (its rim cures there): 0.01 voxel of slack
        // keeps voxels on the plane inside rather than on a zero plateau.
        const double gap = std::max(-h - 0.01, h - top);
        if (gap >= phi) continue;
        LocalShape::Slice slice = E.sliceAt(hc);
        if (slice.empty) continue;
        slice.centre.z = 0;  // evaluated on the plane z_k itself
        VoxelMaximizer<LocalShape::Slice> m{B, slice, Vec3(c.x(), c.y(), zk)};
        m.best = -std::numeric_limits<double>::max();
        Vec3 g = B.centralGradient(c.x(), c.y(), int(std::lround(zk)));
        g.z = 0;
        m.consider(dot(g, g) > 0 ? g : Vec3{1, 0, 0});
        if (!smooth) {
          static const Vec3 kSeeds[4] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
          for (const Vec3& d : kSeeds) m.consider(d);
        }
        m.refine(options.maxIterations, !smooth);
        st.samples += m.samples;
        st.lineSearches += m.lineSearched;
        phi = std::min(phi, std::max(-m.best, gap));
      }
      if (phi >= wH || phi <= -wH) {
        settle(phi > 0);
      } else {
        it.setValue(snapToZero(phi) * float(dx));
        ++st.exact;
      }
    }
  }
};

}  // namespace

void ErodeStats::merge(const ErodeStats& o) {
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

namespace {
/// Run a per-leaf @a body over a copy of @a input in parallel (no shared writes), then make
/// every inactive value +-bgOut by its sign: a level set with the output band.
template <class Body>
FloatGrid::Ptr runOverLeaves(const FloatGrid& input, const Body& body, const ProgressFn& fn,
                             const char* stage, const char* name, const char* cancelMessage,
                             float bgOut, ErodeStats* statsOut) {
  FloatGrid::Ptr out = input.deepCopy();
  out->setName(name);
  openvdb::tree::LeafManager<FloatTree> leaves(out->tree());
  struct Local {
    Block block;
    ErodeStats stats;
  };
  tbb::enumerable_thread_specific<Local> locals;
  ParallelProgress progress(fn, stage, leaves.leafCount());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount(), 8),
                    [&](const tbb::blocked_range<size_t>& range) {
                      if (progress.cancelled()) return;
                      Local& local = locals.local();
                      openvdb::tree::ValueAccessor<const FloatTree> acc(input.tree());
                      for (size_t li = range.begin(); li != range.end(); ++li)
                        body(leaves.leaf(li), acc, local.block, local.stats);
                      progress.advance(range.size());
                    });
  if (progress.cancelled()) throw Cancelled(cancelMessage);

  ErodeStats total;
  for (const Local& l : locals) total.merge(l.stats);
  total.leaves = leaves.leafCount();
  if (statsOut) *statsOut = total;
  // Settled voxels, the input's inactive voxels and tiles, the background: +-bgOut by sign.
  openvdb::tools::changeLevelSetBackground(out->tree(), bgOut);
  out->tree().prune();
  out->setGridClass(openvdb::GRID_LEVEL_SET);
  return out;
}

/// Clamp values of the input band in block units (with a margin of a quarter voxel): the
/// side the shape reaches into (options.interiorBand deep) and the grid's background.
void inputClamps(const FloatGrid& input, const ErodeOptions& options, float& reach, float& far) {
  reach = options.interiorBand > 0 ? -float(options.interiorBand) + 0.25f
                                   : -std::numeric_limits<float>::max();
  far = float(input.background() / input.voxelSize()[0]) - 0.25f;
}

/// Erosion (sign +1) or dilation (sign -1) by the cure shape (see LeafEroder).
FloatGrid::Ptr runKernel(const FloatGrid& input, const CureShape& shape,
                         const ErodeOptions& options, double sign, const char* what,
                         ErodeStats* statsOut) {
  checkUniform(input, what);
  const double dx = input.voxelSize()[0];
  float reach, far;
  inputClamps(input, options, reach, far);
  const LeafEroder eroder{input,
                          shape,
                          options,
                          sign,
                          dx,
                          1.0 / dx,
                          options.halfWidth,
                          float(options.halfWidth * dx),
                          reach,
                          far,
                          shape.dependsOnHeight()};
  return sign > 0 ? runOverLeaves(input, eroder, options.progress, "erode", "toolpath",
                                  "cancelled during erosion", eroder.bgOut, statsOut)
                  : runOverLeaves(input, eroder, options.progress, "dilate", "predicted",
                                  "cancelled during the simulation", eroder.bgOut, statsOut);
}
}  // namespace

openvdb::FloatGrid::Ptr erodeByCureShape(const FloatGrid& part, const CureShape& shape,
                                         const ErodeOptions& options, ErodeStats* statsOut) {
  return runKernel(part, shape, options, +1.0, "erodeByCureShape", statsOut);
}

openvdb::FloatGrid::Ptr dilateByCureShape(const FloatGrid& toolpath, const CureShape& shape,
                                          const ErodeOptions& options, ErodeStats* statsOut) {
  return runKernel(toolpath, shape, options, -1.0, "dilateByCureShape", statsOut);
}

openvdb::FloatGrid::Ptr dilateLayered(const FloatGrid& toolpath, const CureShape& shape,
                                      double layerThickness, double firstLayer,
                                      const ErodeOptions& options, ErodeStats* statsOut) {
  checkUniform(toolpath, "dilateLayered");
  const double dx = toolpath.voxelSize()[0];
  if (!(layerThickness > 0) || !std::isfinite(layerThickness) || !std::isfinite(firstLayer))
    throw BadInput("layer thickness must be a positive length");
  if (!shape.at(Vec3FromVdb(toolpath.transform().indexToWorld(openvdb::Coord(0, 0, 0))))
           .isEllipsoid())
    throw BadInput("the layered simulation needs an ellipsoid cure model (analytic galvo or a " +
                   shape.source() + "); sampled profiles support the continuous simulation");
  float reach, far;
  inputClamps(toolpath, options, reach, far);
  const LeafLayerDilator dilator{toolpath,
                                 shape,
                                 options,
                                 dx,
                                 1.0 / dx,
                                 options.halfWidth,
                                 layerThickness / dx,
                                 toolpath.transform().worldToIndex({0, 0, firstLayer}).z(),
                                 float(options.halfWidth * dx),
                                 reach,
                                 far,
                                 shape.dependsOnHeight()};
  return runOverLeaves(toolpath, dilator, options.progress, "dilate", "predicted",
                       "cancelled during the layered simulation", dilator.bgOut, statsOut);
}

namespace {
/// Twice the central-difference gradient of @a acc's grid at voxel @a c (grid values per voxel).
Vec3 centralDifference(const openvdb::tree::ValueAccessor<const FloatTree>& acc, const Coord& c) {
  return {acc.getValue(c.offsetBy(1, 0, 0)) - acc.getValue(c.offsetBy(-1, 0, 0)),
          acc.getValue(c.offsetBy(0, 1, 0)) - acc.getValue(c.offsetBy(0, -1, 0)),
          acc.getValue(c.offsetBy(0, 0, 1)) - acc.getValue(c.offsetBy(0, 0, -1))};
}
}  // namespace

openvdb::FloatGrid::Ptr compensationField(const FloatGrid& part, const CureShape& shape,
                                          double bandVoxels) {
  checkUniform(part, "compensationField");
  const double dx = part.voxelSize()[0];
  const float band = float(bandVoxels * dx);
  FloatGrid::Ptr out = FloatGrid::create(0.0f);
  out->setTransform(part.transform().copy());
  out->setName("compensation");
  out->tree().topologyUnion(part.tree());
  openvdb::tree::LeafManager<FloatTree> leaves(out->tree());
  const openvdb::math::Transform& xform = part.transform();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, leaves.leafCount(), 16),
      [&](const tbb::blocked_range<size_t>& range) {
        openvdb::tree::ValueAccessor<const FloatTree> acc(part.tree());
        for (size_t li = range.begin(); li != range.end(); ++li) {
          LeafT& leaf = leaves.leaf(li);
          for (auto it = leaf.beginValueAll(); it; ++it) {
            const Coord c = it.getCoord();
            const float f = acc.getValue(c);
            if (!it.isValueOn() || std::fabs(f) > band) {
              it.setValue(0.0f);
              it.setValueOff();
              continue;
            }
            const Vec3 g = centralDifference(acc, c);
            const Vec3 n = normalize(g);
            it.setValue(float(shape.at(Vec3FromVdb(xform.indexToWorld(c))).support(n)));
          }
        }
      });
  out->tree().prune();
  out->setGridClass(openvdb::GRID_UNKNOWN);
  return out;
}

void extendExteriorBand(FloatGrid& toolpath, const FloatGrid& part, const CureShape& shape,
                        double halfWidth, double exteriorVoxels) {
  checkUniform(toolpath, "extendExteriorBand");
  const double dx = toolpath.voxelSize()[0];
  if (!(exteriorVoxels >= halfWidth)) throw BadInput("extendExteriorBand: band too narrow");
  const float lo = float(halfWidth * dx), hi = float(exteriorVoxels * dx);
  // The part's band is the erosion's domain: bring its voxels back (settled ones are +-lo).
  toolpath.tree().topologyUnion(part.tree());
  openvdb::tree::LeafManager<FloatTree> leaves(toolpath.tree());
  const openvdb::math::Transform& xform = toolpath.transform();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount(), 16),
                    [&](const tbb::blocked_range<size_t>& range) {
                      openvdb::tree::ValueAccessor<const FloatTree> acc(part.tree());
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
