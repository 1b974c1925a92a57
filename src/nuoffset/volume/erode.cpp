// The erosion kernel. OpenVDB core + LeafManager only (no MeshToVolume here).
#include "nuoffset/volume/erode.h"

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
    const size_t sy = size_t(nz_), sx = size_t(ny_) * nz_;
    auto ok = [&](float a, float b, float c) {
      if (a >= hi || b >= hi || c >= hi || a <= lo || b <= lo || c <= lo) return true;
      return std::fabs(a + c - 2 * b) <= tol;
    };
    for (int x = 1; x + 1 < nx_; ++x)
      for (int y = 1; y + 1 < ny_; ++y) {
        const float* c = &data_[size_t(x) * sx + size_t(y) * sy];
        for (int z = 1; z + 1 < nz_; ++z) {
          if (!ok(c[z - 1], c[z], c[z + 1]) || !ok(c[z - sy], c[z], c[z + sy]) ||
              !ok(c[z - sx], c[z], c[z + sx]))
            return false;
        }
      }
    return true;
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
    const int i = int(std::floor(p.x)), j = int(std::floor(p.y)), k = int(std::floor(p.z));
    fx = p.x - i, fy = p.y - j, fz = p.z - k;
    const float* q = &data_[index(i, j, k)];
    const size_t sy = size_t(nz_), sx = size_t(ny_) * nz_;
    c[0][0][0] = q[0], c[0][0][1] = q[1], c[0][1][0] = q[sy], c[0][1][1] = q[sy + 1];
    c[1][0][0] = q[sx], c[1][0][1] = q[sx + 1], c[1][1][0] = q[sx + sy],
    c[1][1][1] = q[sx + sy + 1];
  }
  size_t index(int x, int y, int z) const {
    return (size_t(x - lo_.x()) * ny_ + size_t(y - lo_.y())) * nz_ + size_t(z - lo_.z());
  }
  Coord lo_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> data_;
};

/// Maximise phi_F over E_v for one voxel. All quantities in voxel units, relative to v.
struct VoxelMaximizer {
  const Block& block;
  const ClippedEllipsoid& E;  // voxel units
  Vec3 v;                     // index-space position of the voxel
  size_t samples = 0;
  bool lineSearched = false;

  double best = 0;
  Vec3 bestU{}, bestDir{};

  void consider(const Vec3& dir) {
    const Vec3 u = E.supportPoint(dir);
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

  void refine(int maxIterations) {
    Vec3 u = bestU, dir = normalize(bestDir);
    for (int it = 0; it < maxIterations; ++it) {
      Vec3 g;
      block.valueGrad(v + u, g);
      ++samples;
      const Vec3 gn = normalize(g);
      if (dot(gn, gn) == 0) return;
      const Vec3 u2 = E.supportPoint(gn);
      const Vec3 du = u2 - u;
      if (dot(du, du) < 1e-8) return;  // optimality: u is the support point of its gradient
      const double val = block.value(v + u2);
      ++samples;
      if (val > best + 1e-9) {
        best = val;
        bestU = u = u2;
        bestDir = dir = gn;
        continue;
      }
      // No ascent along the fixed-point step: the optimum lies between the two directions.
      if (dot(dir, gn) < 1 - 1e-12) searchBetween(dir, gn);
      return;
    }
  }
};

struct LeafReach {
  int xm, xp, ym, yp, zm;  // voxels E_v reaches toward -x, +x, -y, +y, -z
};

LeafReach reachOf(const ClippedEllipsoid& E) {
  auto up = [](double s) { return int(std::ceil(s + 0.05)); };
  return {up(E.support({-1, 0, 0})), up(E.support({1, 0, 0})), up(E.support({0, -1, 0})),
          up(E.support({0, 1, 0})), up(E.support({0, 0, -1}))};
}

ClippedEllipsoid scaled(const ClippedEllipsoid& E, double s) {
  const auto& a = E.axes();
  return ClippedEllipsoid({a[0] * s, a[1] * s, a[2] * s});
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

/// The per-leaf body of erodeByCureShape: constants of the run, shared read-only by all threads.
struct LeafEroder {
  const FloatGrid& part;
  const CureShape& shape;
  const ErodeOptions& options;
  double dx, invDx, wH;
  float bgOut;             // +-halfWidth in world units: the value of every settled voxel
  float clampLo, clampHi;  // the part band's clamp values, voxel units (with a margin)
  bool perVoxelShape;

  void operator()(LeafT& leaf, const openvdb::tree::ValueAccessor<const FloatTree>& acc,
                  Block& block, ErodeStats& st) const {
    const openvdb::math::Transform& xform = part.transform();
    const Coord o = leaf.origin();
    const ClippedEllipsoid centre =
        scaled(shape.at(Vec3FromVdb(xform.indexToWorld(o.offsetBy(4)))), invDx);
    const LeafReach r = reachOf(centre);
    // +1 for trilinear stencils and central differences; +1 for shape variation in the leaf.
    const Coord lo(o.x() - r.xm - 2, o.y() - r.ym - 2, o.z() - r.zm - 2);
    const Coord hi(o.x() + 7 + r.xp + 2, o.y() + 7 + r.yp + 2, o.z() + 7 + 1);
    block.fill(acc, lo, hi, float(invDx));
    const Block& B = block;
    std::array<ClippedEllipsoid, 64> columnShape;
    std::array<bool, 64> haveColumn{};
    const bool smooth = B.smooth(options.kinkTolerance, clampLo, clampHi);
    // |phi(v+u) - phi(v) - g.u| <= tol/2 * (|u_x| + |u_y| + |u_z|)^2 <= 1.5 tol |u|^2, plus
    // the shape's variation across the leaf and rounding.
    const double ext = centre.extent();
    const double curvatureMargin = 1.5 * options.kinkTolerance * ext * ext + 0.1;
    st.smoothLeaves += smooth;
    // Inactive voxels keep the part's +-background here; erodeByCureShape resets them.
    for (auto it = leaf.beginValueOn(); it; ++it) {
      auto settle = [&](bool outside) {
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
        columnShape[col] = scaled(shape.at(Vec3FromVdb(xform.indexToWorld(c))), invDx);
        haveColumn[col] = true;
      }
      const ClippedEllipsoid& E = columnShape[col];
      VoxelMaximizer m{B, E, Vec3(c.x(), c.y(), c.z())};
      m.best = f0;
      m.consider(g);
      if (m.best < wH && !smooth) {
        static const Vec3 kSeeds[5] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, -1}};
        for (const Vec3& d : kSeeds) m.consider(d);
        m.consider(-E.axes()[2]);  // deepest point along the beam
      }
      if (m.best < wH) m.refine(options.maxIterations);
      st.samples += m.samples;
      st.lineSearches += m.lineSearched;
      if (m.best >= wH || m.best <= -wH) {
        settle(m.best > 0);
      } else {
        it.setValue(float(m.best * dx));
        ++st.exact;
      }
    }
  }
};

}  // namespace

void ErodeStats::merge(const ErodeStats& o) {
  voxels += o.voxels;
  clampedOutside += o.clampedOutside;
  clampedInside += o.clampedInside;
  exact += o.exact;
  samples += o.samples;
  lineSearches += o.lineSearches;
  leaves += o.leaves;
  smoothLeaves += o.smoothLeaves;
}

openvdb::FloatGrid::Ptr erodeByCureShape(const FloatGrid& part, const CureShape& shape,
                                         const ErodeOptions& options, ErodeStats* statsOut) {
  checkUniform(part, "erodeByCureShape");
  const double dx = part.voxelSize()[0];
  const double invDx = 1.0 / dx;
  const LeafEroder eroder{part,
                          shape,
                          options,
                          dx,
                          invDx,
                          options.halfWidth,
                          float(options.halfWidth * dx),
                          options.interiorBand > 0 ? -float(options.interiorBand) + 0.25f
                                                   : -std::numeric_limits<float>::max(),
                          float(part.background() * invDx) - 0.25f,
                          shape.dependsOnHeight()};

  FloatGrid::Ptr out = part.deepCopy();
  out->setName("toolpath");
  openvdb::tree::LeafManager<FloatTree> leaves(out->tree());

  struct Local {
    Block block;
    ErodeStats stats;
  };
  tbb::enumerable_thread_specific<Local> locals;
  ParallelProgress progress(options.progress, "erode", leaves.leafCount());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount(), 8),
                    [&](const tbb::blocked_range<size_t>& range) {
                      if (progress.cancelled()) return;
                      Local& local = locals.local();
                      openvdb::tree::ValueAccessor<const FloatTree> acc(part.tree());
                      for (size_t li = range.begin(); li != range.end(); ++li)
                        eroder(leaves.leaf(li), acc, local.block, local.stats);
                      progress.advance(range.size());
                    });
  if (progress.cancelled()) throw Cancelled("cancelled during erosion");

  ErodeStats total;
  for (const Local& l : locals) total.merge(l.stats);
  total.leaves = leaves.leafCount();
  if (statsOut) *statsOut = total;

  // Every inactive value (settled voxels, the part's inactive voxels and tiles, the
  // background) becomes +-halfWidth by its sign: a level set with the output band.
  openvdb::tools::changeLevelSetBackground(out->tree(), eroder.bgOut);
  out->tree().prune();
  out->setGridClass(openvdb::GRID_LEVEL_SET);
  return out;
}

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
            const Vec3 g(acc.getValue(c.offsetBy(1, 0, 0)) - acc.getValue(c.offsetBy(-1, 0, 0)),
                         acc.getValue(c.offsetBy(0, 1, 0)) - acc.getValue(c.offsetBy(0, -1, 0)),
                         acc.getValue(c.offsetBy(0, 0, 1)) - acc.getValue(c.offsetBy(0, 0, -1)));
            const Vec3 n = normalize(g);
            it.setValue(float(shape.at(Vec3FromVdb(xform.indexToWorld(c))).support(n)));
          }
        }
      });
  out->tree().prune();
  out->setGridClass(openvdb::GRID_UNKNOWN);
  return out;
}

}  // namespace nuoffset
