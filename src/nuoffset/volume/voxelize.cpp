// meshToVolume lives here and in voxelize_region.cpp (the tiles' exact voxelizer), with the
// renormalization it is followed by.
#include "nuoffset/volume/voxelize.h"

#include <tbb/parallel_for.h>

#include <openvdb/tools/MeshToVolume.h>

#include <algorithm>
#include <cmath>

#include "nuoffset/volume/kernel/voxelizer_lattice.h"

namespace nuoffset {

namespace {

using kernel::ProgressInterrupter;
using kernel::voxelizerTransform;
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
/// its neighbours' buffers directly instead of through an accessor per stencil point.
/// Renormalization mends the distances (world units) that the band expansion took from a
/// wrong triangle: one Godunov step of |grad phi| = 1 on the band lowered by 0.8 voxel, kept
/// where it is smaller. Trimming clamps values beyond the band's widths (world units) and
/// deactivates them.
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
  const openvdb::math::Transform::Ptr xform = voxelizerTransform(mesh, voxelSize, zOffset);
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

openvdb::FloatGrid::Ptr voxelizeMeshWithOpenVdb(const TriangleMesh& mesh, double voxelSize,
                                                const BandWidths& band) {
  const openvdb::math::Transform::Ptr xform = voxelizerTransform(mesh, voxelSize, 0);
  const ProgressFn noProgress;  // the interrupter holds a reference to it
  ProgressInterrupter none(noProgress, "voxelize");
  const IndexSpaceMesh adapter{mesh, 1.0 / voxelSize};
  return openvdb::tools::meshToVolume<openvdb::FloatGrid>(
      none, adapter, *xform, float(band.exterior), float(band.interior), 0);
}

}  // namespace nuoffset
