// The OpenVDB-heavy unit: meshToVolume and volumeToMesh live here and only here.
#include <tbb/parallel_sort.h>

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include "nuoffset/detail/progress_relay.h"
#include "nuoffset/detail/trilinear.h"
#include "nuoffset/errors.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/voxelize.h"

namespace nuoffset {

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

namespace {

/// Bridges OpenVDB's interrupter protocol to a ProgressFn (called from worker threads).
class ProgressInterrupter {
 public:
  ProgressInterrupter(const ProgressFn& fn, const char* stage) : relay_(fn, stage) {}
  void start(const char* = nullptr) { relay_.report(0.0); }
  void end() { relay_.report(1.0); }
  bool wasInterrupted(int percent = -1) {
    if (percent >= 0) relay_.report(percent / 100.0);
    return relay_.cancelled();
  }
  bool cancelled() const { return relay_.cancelled(); }

 private:
  detail::ProgressRelay relay_;
};

using FloatLeaf = openvdb::FloatTree::LeafNodeType;

/// The six face-neighbour values of the voxel at offset @a pos of a leaf, read straight from
/// the leaf's and its neighbours' buffers (a missing neighbour leaf is a tile: one value).
struct FaceNeighbours {
  const float* self;
  const float* next[3];  // leaf at +8 along x, y, z, or nullptr
  const float* prev[3];  // leaf at -8
  float nextTile[3], prevTile[3];

  FaceNeighbours(const openvdb::tree::ValueAccessor<const openvdb::FloatTree>& acc,
                 const FloatLeaf& leaf) {
    self = leaf.buffer().data();
    const openvdb::Coord o = leaf.origin();
    for (int a = 0; a < 3; ++a) {
      openvdb::Coord up = o, down = o;
      up[a] += 8;
      down[a] -= 8;
      const FloatLeaf* u = acc.probeConstLeaf(up);
      const FloatLeaf* d = acc.probeConstLeaf(down);
      next[a] = u ? u->buffer().data() : nullptr;
      prev[a] = d ? d->buffer().data() : nullptr;
      nextTile[a] = u ? 0.f : acc.getValue(up);
      prevTile[a] = d ? 0.f : acc.getValue(down);
    }
  }
  /// Value at +1 (@a up) or -1 along axis @a a from offset @a pos.
  float at(openvdb::Index pos, int a, bool up) const {
    static constexpr openvdb::Index kStride[3] = {64, 8, 1};
    const openvdb::Index shift = a == 0 ? 6 : a == 1 ? 3 : 0;
    const openvdb::Index c = (pos >> shift) & 7;
    if (up) {
      if (c < 7) return self[pos + kStride[a]];
      return next[a] ? next[a][pos - 7 * kStride[a]] : nextTile[a];
    }
    if (c > 0) return self[pos - kStride[a]];
    return prev[a] ? prev[a][pos + 7 * kStride[a]] : prevTile[a];
  }
};

/// meshToVolume's last two steps, renormalization and narrow-band trimming, computed as it
/// does (same float arithmetic, same order, so the same values) but with each leaf reading
/// its neighbours' buffers directly instead of through an accessor per stencil point: about
/// a quarter of meshToVolume's time for a wide band went there. Renormalization mends the
/// distances that the band expansion took from a wrong triangle (up to 1.3 voxels on the
/// armadillo, even without self-intersections): one Godunov step of |grad phi| = 1 on the
/// band lowered by 0.8 voxel, kept where it is smaller.
void renormalizeAndTrim(openvdb::FloatTree& tree, float voxelSize, float exteriorWidth,
                        float interiorWidth) {
  std::vector<FloatLeaf*> nodes;
  nodes.reserve(tree.leafCount());
  tree.getNodes(nodes);
  const tbb::blocked_range<size_t> all(0, nodes.size(), 16);
  auto offsetValues = [&](float offset) {
    tbb::parallel_for(all, [&](const tbb::blocked_range<size_t>& r) {
      for (size_t n = r.begin(); n != r.end(); ++n)
        for (auto it = nodes[n]->beginValueOn(); it; ++it) it.setValue(*it + offset);
    });
  };
  const float offset = float(0.8 * voxelSize);
  offsetValues(-offset);
  std::unique_ptr<float[]> buffer{new float[FloatLeaf::SIZE * nodes.size()]};
  const float dx = voxelSize, invDx = 1.0f / voxelSize;
  tbb::parallel_for(all, [&](const tbb::blocked_range<size_t>& r) {
    openvdb::tree::ValueAccessor<const openvdb::FloatTree> acc(tree);
    for (size_t n = r.begin(); n != r.end(); ++n) {
      const FaceNeighbours nb(acc, *nodes[n]);
      float* out = &buffer[n * FloatLeaf::SIZE];
      for (auto it = nodes[n]->cbeginValueOn(); it; ++it) {
        const openvdb::Index pos = it.pos();
        const float phi0 = nb.self[pos];
        openvdb::math::Vec3<float> up, down;
        for (int a = 0; a < 3; ++a) {
          up[a] = nb.at(pos, a, true) - phi0;
          down[a] = phi0 - nb.at(pos, a, false);
        }
        const float normSqGradPhi = openvdb::math::GodunovsNormSqrd(phi0 > 0.0f, down, up);
        const float diff = openvdb::math::Sqrt(normSqGradPhi) * invDx - 1.0f;
        const float S = phi0 / (openvdb::math::Sqrt(openvdb::math::Pow2(phi0) + normSqGradPhi));
        out[pos] = phi0 - dx * S * diff;
      }
    }
  });
  // Keep the smaller value, then undo the offset (with meshToVolume's epsilon).
  const float back = offset - 1e-7f;
  tbb::parallel_for(all, [&](const tbb::blocked_range<size_t>& r) {
    for (size_t n = r.begin(); n != r.end(); ++n) {
      const float* b = &buffer[n * FloatLeaf::SIZE];
      for (auto it = nodes[n]->beginValueOn(); it; ++it)
        it.setValue(std::min(*it, b[it.pos()]) + back);
    }
  });
  buffer.reset();
  if (std::min(interiorWidth, exteriorWidth) < voxelSize * 4.0f) {
    const float inVal = -interiorWidth;
    tbb::parallel_for(all, [&](const tbb::blocked_range<size_t>& r) {
      for (size_t n = r.begin(); n != r.end(); ++n)
        for (auto it = nodes[n]->beginValueOn(); it; ++it) {
          const float val = *it;
          const bool inside = val < 0.0f;
          if (inside && !(val > inVal)) {
            it.setValue(inVal);
            it.setValueOff();
          } else if (!inside && !(val < exteriorWidth)) {
            it.setValue(exteriorWidth);
            it.setValueOff();
          }
        }
    });
    openvdb::tools::pruneLevelSet(tree, exteriorWidth, inVal);
  }
}

}  // namespace

openvdb::FloatGrid::Ptr voxelizeMesh(const TriangleMesh& mesh, double voxelSize,
                                     const BandWidths& band, const ProgressFn& progress,
                                     double zOffset) {
  initializeOpenVdb();
  if (!(voxelSize > 0) || !std::isfinite(voxelSize)) throw BadInput("voxel size must be > 0");
  const Box3 b = mesh.bounds();
  const double maxIndex = std::max({std::fabs(b.min.x), std::fabs(b.min.y), std::fabs(b.min.z),
                                    std::fabs(b.max.x), std::fabs(b.max.y), std::fabs(b.max.z)}) /
                          voxelSize;
  if (maxIndex > 1e9)
    throw ResourceLimit("the part spans more than 1e9 voxels from the origin; use a larger voxel");
  auto xform = openvdb::math::Transform::createLinearTransform(voxelSize);
  if (zOffset != 0) xform->postTranslate(openvdb::Vec3d(0, 0, zOffset));
  ProgressInterrupter interrupter(progress, "voxelize");
  IndexSpaceMesh adapter{mesh, 1.0 / voxelSize, zOffset};
  // meshToVolume without its last two steps, which renormalizeAndTrim does faster.
  openvdb::FloatGrid::Ptr grid = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
      interrupter, adapter, *xform, float(band.exterior), float(band.interior),
      openvdb::tools::DISABLE_RENORMALIZATION | openvdb::tools::DISABLE_NARROW_BAND_TRIMMING);
  if (interrupter.cancelled()) throw Cancelled("cancelled during voxelization");
  const float dx = float(xform->voxelSize()[0]);
  if (grid->tree().activeVoxelCount())
    renormalizeAndTrim(grid->tree(), dx, float(band.exterior) * dx, float(band.interior) * dx);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("part");
  return grid;
}

namespace {

/// Trilinear value and gradient of a grid at an index-space point.
struct TrilinearField {
  openvdb::FloatGrid::ConstAccessor acc;
  double valueGrad(const openvdb::Vec3d& p, openvdb::Vec3d& g) {
    const openvdb::Coord ijk(int(std::floor(p.x())), int(std::floor(p.y())),
                             int(std::floor(p.z())));
    double c[2][2][2], d[3];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) c[i][j][k] = acc.getValue(ijk.offsetBy(i, j, k));
    const double v =
        detail::trilinearValueGrad(c, p.x() - ijk.x(), p.y() - ijk.y(), p.z() - ijk.z(), d);
    g = openvdb::Vec3d(d[0], d[1], d[2]);
    return v;
  }
};

}  // namespace

TriangleMesh extractSurface(const openvdb::FloatGrid& grid, const ExtractOptions& options) {
  initializeOpenVdb();
  reportProgress(options.progress, "mesh", 0.0);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0,
                               std::clamp(options.adaptivity, 0.0, 1.0),
                               /*relaxDisorientedTriangles=*/true);
  reportProgress(options.progress, "mesh", 0.6);
  const openvdb::math::Transform& xform = grid.transform();
  TriangleMesh out;
  out.vertices.resize(points.size());
  // Index-space vertices, projected onto the trilinear zero crossing in double precision.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      TrilinearField field{grid.getConstAccessor()};
                      for (size_t i = r.begin(); i != r.end(); ++i) {
                        openvdb::Vec3d p = xform.worldToIndex(openvdb::Vec3d(points[i]));
                        const openvdb::Vec3d p0 = p;
                        for (int s = 0; s < options.projectionSteps; ++s) {
                          openvdb::Vec3d g;
                          const double f = field.valueGrad(p, g);
                          const double gg = g.lengthSqr();
                          if (gg < 1e-6) break;
                          openvdb::Vec3d q = p - g * (f / gg);
                          if ((q - p0).length() > 0.75) break;  // stay near the mesher's vertex
                          p = q;
                        }
                        const openvdb::Vec3d w = xform.indexToWorld(p);
                        out.vertices[i] = {w.x(), w.y(), w.z()};
                      }
                    });
  // Projection may pull two vertices onto one point at a sharp crease; STL stores float32 and
  // readers weld equal coordinates, which would make the mesh non-manifold. Such vertices go
  // back to the mesher's own (distinct) positions.
  for (int pass = 0; pass < 3; ++pass) {
    struct Key {
      float x, y, z;
      uint32_t id;
    };
    std::vector<Key> keys(out.vertices.size());
    for (uint32_t i = 0; i < keys.size(); ++i) {
      const Vec3& v = out.vertices[i];
      keys[i] = {float(v.x), float(v.y), float(v.z), i};
    }
    tbb::parallel_sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
      return a.x != b.x ? a.x < b.x : a.y != b.y ? a.y < b.y : a.z != b.z ? a.z < b.z : a.id < b.id;
    });
    size_t restored = 0;
    for (size_t i = 0; i + 1 < keys.size(); ++i) {
      const Key &a = keys[i], &b = keys[i + 1];
      if (a.x != b.x || a.y != b.y || a.z != b.z) continue;
      for (uint32_t id : {a.id, b.id}) {
        out.vertices[id] = {points[id].x(), points[id].y(), points[id].z()};
        ++restored;
      }
    }
    if (!restored) break;
  }
  std::vector<openvdb::Vec3s>().swap(points);  // the peak is the triangle list being filled
  out.triangles.reserve(tris.size() + 2 * quads.size());
  // OpenVDB winds its polygons clockwise seen from outside; reverse for STL's convention.
  for (const auto& t : tris) out.triangles.push_back({t[0], t[2], t[1]});
  for (const auto& q : quads) {
    const double d02 = length(out.vertices[q[0]] - out.vertices[q[2]]);
    const double d13 = length(out.vertices[q[1]] - out.vertices[q[3]]);
    if (d02 <= d13) {
      out.triangles.push_back({q[0], q[2], q[1]});
      out.triangles.push_back({q[0], q[3], q[2]});
    } else {
      out.triangles.push_back({q[0], q[3], q[1]});
      out.triangles.push_back({q[1], q[3], q[2]});
    }
  }
  reportProgress(options.progress, "mesh", 1.0);
  return out;
}

}  // namespace nuoffset

// ---- measurements that sample grids (kept here, where the interpolation headers are) ----
#include "nuoffset/report/metrics.h"

namespace nuoffset {

OffsetStats measureOffsets(const TriangleMesh& toolpath, const openvdb::FloatGrid& part) {
  OffsetStats s;
  // The sampler keeps a reference to the accessor: it must outlive the sampler (a temporary
  // here was a use after scope, found by AddressSanitizer).
  const openvdb::FloatGrid::ConstAccessor accessor = part.getConstAccessor();
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler>
      sampler(accessor, part.transform());
  for (const auto& t : toolpath.triangles) {
    const Vec3 a = toolpath.vertices[t[0]], b = toolpath.vertices[t[1]],
               c = toolpath.vertices[t[2]];
    const Vec3 n2 = cross(b - a, c - a);
    const double area = 0.5 * length(n2);
    if (!(area > 0)) continue;
    const Vec3 centroid = (a + b + c) / 3.0;
    const double offset = -double(sampler.wsSample(toVdb(centroid)));
    const double nz = n2.z / (2 * area);
    (nz < -0.5 ? s.downFacing : nz > 0.5 ? s.upFacing : s.walls).add(offset, area);
  }
  s.upFacing.finish();
  s.downFacing.finish();
  s.walls.finish();
  return s;
}

}  // namespace nuoffset
