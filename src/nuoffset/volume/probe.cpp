#include "nuoffset/volume/probe.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>
#include <cmath>
#include <limits>

namespace nuoffset {

namespace {
using Sampler =
    openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler>;

double sampleAt(const Sampler& s, const Vec3& p) {
  return s.wsSample(toVdb(p));
}

/// Zero of f on [a, b] with f(a) < 0 <= f(b) (Illinois regula falsi, then bisection guard).
template <class F>
double refineRoot(F f, double a, double fa, double b, double fb) {
  int side = 0;
  for (int it = 0; it < 60 && b - a > 1e-12; ++it) {
    double t = (a * fb - b * fa) / (fb - fa);
    if (!(t > a && t < b)) t = 0.5 * (a + b);
    const double ft = f(t);
    if (ft < 0) {
      a = t, fa = ft;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      b = t, fb = ft;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
    if (std::fabs(ft) < 1e-9) return t;
  }
  return 0.5 * (a + b);
}
}  // namespace

std::vector<double> zeroCrossingsAlong(const openvdb::FloatGrid& grid,
                                       const std::vector<Vec3>& points,
                                       const std::vector<Vec3>& directions, double reach) {
  std::vector<double> out(points.size(), std::numeric_limits<double>::quiet_NaN());
  const double dx = grid.voxelSize()[0];
  const double step = 0.25 * dx;
  const int n = int(std::ceil(reach / step));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& range) {
                      openvdb::FloatGrid::ConstAccessor acc = grid.getConstAccessor();
                      Sampler s(acc, grid.transform());
                      for (size_t i = range.begin(); i != range.end(); ++i) {
                        const Vec3 p = points[i], d = directions[i];
                        auto f = [&](double t) { return sampleAt(s, p + d * t); };
                        // Walk outward and inward from t = 0 in quarter voxels; the first
                        // inside-to-outside sign change either way, the nearer one wins.
                        double best = std::numeric_limits<double>::quiet_NaN();
                        double prevT = 0, prevF = f(0);
                        for (int k = 1; k <= n; ++k) {
                          const double t = k * step, ft = f(t);
                          if (prevF < 0 && ft >= 0) {
                            best = refineRoot(f, prevT, prevF, t, ft);
                            break;
                          }
                          prevT = t, prevF = ft;
                        }
                        double nextT = 0, nextF = f(0);
                        const double limit = std::isnan(best) ? reach : best;
                        for (int k = 1; k * step <= limit + step; ++k) {
                          const double t = -k * step, ft = f(t);
                          if (ft < 0 && nextF >= 0) {
                            const double r = refineRoot(f, t, ft, nextT, nextF);
                            if (std::isnan(best) || -r < best) best = r;
                            break;
                          }
                          nextT = t, nextF = ft;
                        }
                        out[i] = best;
                      }
                    });
  return out;
}

bool rayEntersInside(const openvdb::FloatGrid& grid, const Vec3& p, const Vec3& d, double t0,
                     double t1) {
  const openvdb::FloatGrid::ConstAccessor acc = grid.getConstAccessor();
  const double dx = grid.voxelSize()[0];
  for (double t = t0; t <= t1;) {
    const openvdb::Coord c = grid.transform().worldToIndexNodeCentered(toVdb(p + d * t));
    const float v = acc.getValue(c);
    if (v < 0) return true;
    t += std::max(dx, double(v) * 0.9);
  }
  return false;
}

openvdb::FloatGrid::Ptr fieldDifference(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b,
                                        double band) {
  openvdb::FloatGrid::Ptr out = openvdb::FloatGrid::create(0.0f);
  out->setTransform(a.transform().copy());
  out->setName("deviation");
  out->setGridClass(openvdb::GRID_UNKNOWN);
  out->tree().topologyUnion(a.tree());
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(out->tree());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.leafCount(), 16),
                    [&](const tbb::blocked_range<size_t>& range) {
                      auto accA = a.getConstAccessor();
                      auto accB = b.getConstAccessor();
                      Sampler sb(accB, b.transform());
                      for (size_t li = range.begin(); li != range.end(); ++li) {
                        for (auto it = leaves.leaf(li).beginValueAll(); it; ++it) {
                          const openvdb::Coord c = it.getCoord();
                          const float fa = accA.getValue(c);
                          if (!it.isValueOn() || std::fabs(fa) >= band) {
                            it.setValue(0.0f);
                            it.setValueOff();
                            continue;
                          }
                          const double fb = sb.wsSample(a.transform().indexToWorld(c));
                          it.setValue(float(fa - fb));
                        }
                      }
                    });
  out->tree().prune();
  return out;
}

}  // namespace nuoffset
