#include "nuoffset/volume/probe.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include "nuoffset/detail/trilinear.h"
#include "nuoffset/volume/kernel/feature_voxels.h"
#include "nuoffset/volume/kernel/hermite_cell.h"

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

namespace nuoffset {

namespace {

/// The distance (world units) from a point to a level set's zero set: first order in the
/// trilinear field, or against the Hermite planes in sharp-feature cells (with normals).
/// @a nearFeatures (with normals; kernel::nearFeatureVoxels): the samples of a cell next to a
/// feature voxel (kernel::cellNearFeature) are feature samples too.
class SampleDistance {
 public:
  SampleDistance(const openvdb::FloatGrid& grid, const openvdb::Vec3SGrid* normals,
                 const openvdb::BoolTree* nearFeatures, const openvdb::BoolTree* kinks)
      : acc_(grid.getConstAccessor()),
        xform_(grid.transform()),
        dx_(grid.voxelSize()[0]),
        normals_(normals
                     ? std::optional<openvdb::Vec3SGrid::ConstAccessor>(normals->getConstAccessor())
                     : std::nullopt),
        cache_(normals ? 256 : 0) {
    if (nearFeatures) near_.emplace(*nearFeatures);
    if (kinks) kinks_.emplace(*kinks);
  }

  /// Distance of @a p (world units); @a feature tells whether it was measured in a
  /// sharp-feature cell against the Hermite planes, or in a cell next to one.
  double operator()(const Vec3& p, bool& feature) {
    return atIndex(xform_.worldToIndex(toVdb(p)), feature);
  }

  /// The same for the index-space point @a q.
  double atIndex(const openvdb::Vec3d& q, bool& feature) {
    feature = false;
    const openvdb::Coord ijk(int(std::floor(q.x())), int(std::floor(q.y())),
                             int(std::floor(q.z())));
    if (normals_) {
      // Neighbouring samples share cells: keep each cell's planes and sharp point.
      const uint32_t h = (uint32_t(ijk.x()) * 73856093u) ^ (uint32_t(ijk.y()) * 19349663u) ^
                         (uint32_t(ijk.z()) * 83492791u);
      Cached& e = cache_[h & (cache_.size() - 1)];
      if (!e.valid || e.ijk != ijk) {
        e.valid = true;
        e.ijk = ijk;
        e.feature = (!kinks_ || kernel::cellMayBeFeature(*kinks_, ijk)) &&
                    e.cell.gather(acc_, *normals_, ijk, 1.0 / dx_) && e.cell.feature() &&
                    e.cell.solve(ijk.asVec3d() + openvdb::Vec3d(0.5), e.sharp);
        e.nearFeature = near_ && kernel::cellNearFeature(*near_, ijk);
      }
      if (e.feature) {
        feature = true;
        return e.cell.planeDistance(q, e.sharp) * dx_;
      }
      feature = e.nearFeature;
    }
    detail::CellCorners c;
    corners(ijk, c);
    double g[3];
    const double f =
        detail::trilinearValueGrad(c, q.x() - ijk.x(), q.y() - ijk.y(), q.z() - ijk.z(), g);
    const double gl = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) / dx_;  // per world unit
    return std::fabs(f) / std::max(gl, 1e-3);
  }

 private:
  /// The grid's values at the corners of cell @a ijk: from one leaf's buffer when the cell
  /// lies inside it, else through the accessor.
  void corners(const openvdb::Coord& ijk, detail::CellCorners& c) {
    using Leaf = openvdb::FloatTree::LeafNodeType;
    if ((ijk.x() & 7) < 7 && (ijk.y() & 7) < 7 && (ijk.z() & 7) < 7)
      if (const Leaf* leaf = acc_.probeConstLeaf(ijk)) {
        const float* data = leaf->buffer().data();
        const openvdb::Index o = Leaf::coordToOffset(ijk);
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k) c[i][j][k] = data[o + (i << 6) + (j << 3) + k];
        return;
      }
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) c[i][j][k] = acc_.getValue(ijk.offsetBy(i, j, k));
  }

  openvdb::FloatGrid::ConstAccessor acc_;
  const openvdb::math::Transform& xform_;
  double dx_;
  std::optional<openvdb::Vec3SGrid::ConstAccessor> normals_;
  std::optional<openvdb::tree::ValueAccessor<const openvdb::BoolTree>> near_, kinks_;
  struct Cached {
    bool valid = false, feature = false, nearFeature = false;
    openvdb::Coord ijk;
    kernel::HermiteCell cell;
    openvdb::Vec3d sharp;
  };
  std::vector<Cached> cache_;  ///< a power of two entries (with normals only)
};

}  // namespace

/// Most sample steps along a triangle's row, or rows across it (a triangle of more than
/// 65,536 voxels a side is sampled more coarsely).
constexpr double kMaxSampleSteps = 65536;

MeshDeviation measureMeshDeviation(const TriangleMesh& mesh, const openvdb::FloatGrid& grid,
                                   const openvdb::Vec3SGrid* normals,
                                   std::vector<float>* perTriangle,
                                   const openvdb::BoolTree* nearFeatures,
                                   const openvdb::BoolTree* kinks) {
  const double dx = grid.voxelSize()[0];
  struct Part {
    double max = 0, sum2 = 0, featureMax = 0;
    size_t n = 0, features = 0;
    /// Count a sample; \return its distance if it bounds the mesh (not a feature's), else 0.
    double add(double d, bool feature) {
      if (feature) {
        featureMax = std::max(featureMax, d), ++features;
        return 0;
      }
      max = std::max(max, d), sum2 += d * d, ++n;
      return d;
    }
  };
  // Samples within a voxel of a feature cell are the sharp-feature rule's too: the trilinear
  // field is bevelled there (0.55 voxel on the rotated box at 0.002 in), and against the
  // exact erosion that box's mesh is beyond the bound only within two voxels of an edge
  // (meshing those cells again unmerged did not move it).
  openvdb::BoolTree::Ptr found;
  if (normals && !nearFeatures) {
    found = kernel::nearFeatureVoxels(*kernel::featureVoxels(*normals));
    nearFeatures = found.get();
  }
  openvdb::BoolTree::Ptr kinked;
  if (normals && !kinks) {
    kinked = kernel::kinkedVoxels(*normals);
    kinks = kinked.get();
  }
  std::vector<float> vertexDistance(perTriangle ? mesh.vertices.size() : 0);
  if (perTriangle) perTriangle->assign(mesh.triangles.size(), 0.f);
  const size_t items = mesh.vertices.size() + mesh.triangles.size();
  const size_t chunks = std::max<size_t>(1, std::min<size_t>(256, items / 4096));
  std::vector<Part> parts(chunks);
  // Vertices first (every chunk of them), then triangles, which read the vertices' values.
  auto run = [&](size_t from, size_t to) {
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
      SampleDistance distance(grid, normals, nearFeatures, kinks);
      Part& out = parts[c];
      const size_t n = to - from;
      for (size_t i = from + n * c / chunks, end = from + n * (c + 1) / chunks; i < end; ++i) {
        bool feature = false;
        if (i < mesh.vertices.size()) {
          // (Two statements: distance() sets feature, which add() reads.)
          const double at = distance(mesh.vertices[i], feature);
          const double d = out.add(at, feature);
          if (perTriangle) vertexDistance[i] = float(d);
          continue;
        }
        const size_t ti = i - mesh.vertices.size();
        const auto& t = mesh.triangles[ti];
        const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &e = mesh.vertices[t[2]];
        double worst = 0;
        // Rows parallel to the longest edge, at most a voxel apart, each sampled at most a
        // voxel apart (the corners left out): about two samples per voxel of area, however
        // thin the triangle.
        const openvdb::math::Transform& xform = grid.transform();
        const std::array<openvdb::Vec3d, 3> p{xform.worldToIndex(toVdb(a)),
                                              xform.worldToIndex(toVdb(b)),
                                              xform.worldToIndex(toVdb(e))};
        const std::array<double, 3> edge{length(b - a), length(e - b), length(a - e)};
        const int base = int(std::max_element(edge.begin(), edge.end()) - edge.begin());
        const double longest = edge[size_t(base)];
        if (longest <= dx) {
          const double d = distance.atIndex((p[0] + p[1] + p[2]) * (1.0 / 3), feature);
          worst = out.add(d, feature);
        } else {
          const openvdb::Vec3d &p0 = p[size_t(base)], &p1 = p[size_t((base + 1) % 3)],
                               &apex = p[size_t((base + 2) % 3)];
          const double heightVoxels = (p1 - p0).cross(apex - p0).length() * dx / longest;
          const int rows = int(std::min(kMaxSampleSteps, std::max(1.0, std::ceil(heightVoxels))));
          for (int k = 0; k < rows; ++k) {  // row `rows` is the apex alone
            const double t = double(k) / rows;
            const openvdb::Vec3d s0 = p0 + (apex - p0) * t, s1 = p1 + (apex - p1) * t;
            const int n =
                int(std::min(kMaxSampleSteps, std::max(1.0, std::ceil(longest * (1 - t) / dx))));
            for (int j = k ? 0 : 1, last = k ? n : n - 1; j <= last; ++j) {
              const double d = distance.atIndex(s0 + (s1 - s0) * (double(j) / n), feature);
              worst = std::max(worst, out.add(d, feature));
            }
          }
        }
        if (perTriangle)
          (*perTriangle)[ti] = std::max(
              {float(worst), vertexDistance[t[0]], vertexDistance[t[1]], vertexDistance[t[2]]});
      }
    });
  };
  run(0, mesh.vertices.size());
  run(mesh.vertices.size(), items);
  MeshDeviation r;
  double sum2 = 0;
  for (const Part& p : parts) {
    r.max = std::max(r.max, p.max), sum2 += p.sum2, r.samples += p.n;
    r.featureMax = std::max(r.featureMax, p.featureMax), r.featureSamples += p.features;
  }
  r.rms = r.samples ? std::sqrt(sum2 / double(r.samples)) : 0;
  return r;
}

}  // namespace nuoffset
