// Where the Hermite normals turn sharply (kernel/feature_voxels.h): the feature, kinked and
// near-feature voxels of the bounded mesher and its measure.
#include "nuoffset/volume/kernel/feature_voxels.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/Morphology.h>

#include <array>
#include <vector>

#include "nuoffset/volume/kernel/hermite_cell.h"

namespace nuoffset::kernel {
namespace {

/// An active tile of a normals grid (NormalRecorder's flat leaves): its voxels and their one
/// normal.
struct NormalTile {
  openvdb::CoordBBox box;
  openvdb::Vec3d normal;
};

/// The active tiles of @a normals, at every level.
std::vector<NormalTile> normalTiles(const openvdb::Vec3SGrid& normals) {
  std::vector<NormalTile> tiles;
  auto it = normals.tree().cbeginValueOn();
  it.setMaxDepth(openvdb::Vec3STree::ValueOnCIter::LEAF_DEPTH - 1);  // tiles, not voxels
  for (; it; ++it) {
    NormalTile t;
    it.getBoundingBox(t.box);
    t.normal = openvdb::Vec3d(*it);
    tiles.push_back(t);
  }
  return tiles;
}

/// In @a out, both voxels of every pair (a, a + d) that differs by more than kFeatureCos,
/// with a in @a tile, a + d outside it and active in @a acc, d in @a offsets (the leaf
/// scans' neighbours ahead: a pair with its first voxel in a leaf is the leaf scan's, one
/// between two tiles the first tile's). The leaf scans visit leaves only, so without this a
/// tile pairs with nothing ahead of it: two flat leaves 19 degrees apart met without
/// a feature voxel on spot at 0.002 in, and its measure read the cells between them, whose
/// vertices sit at quadratic-error points, in the bevelled trilinear field (0.15 voxel).
/// Around a leaf-sized tile, a neighbouring node that is a tile (or inactive) within
/// kFeatureCos of it pairs with nothing: one comparison, not one per voxel.
void markKinksAcrossTile(const openvdb::Vec3SGrid::ConstAccessor& acc, const NormalTile& tile,
                         const std::vector<openvdb::Coord>& offsets,
                         openvdb::tree::ValueAccessor<openvdb::BoolTree>& out) {
  constexpr int kDim = int(openvdb::Vec3STree::LeafNodeType::DIM);
  const openvdb::Coord &lo = tile.box.min(), &hi = tile.box.max();
  // Which of the 27 nodes around (-1, 0, 1 per axis; the tile itself in the middle) may
  // hold a voxel that differs from the tile: all of them around a larger tile.
  std::array<bool, 27> differs;
  differs.fill(true);
  if (tile.box.dim() == openvdb::Coord(kDim)) {
    bool any = false;
    for (int n = 0; n < 27; ++n) {
      const openvdb::Coord nb =
          lo.offsetBy((n / 9 - 1) * kDim, (n / 3 % 3 - 1) * kDim, (n % 3 - 1) * kDim);
      openvdb::Vec3f m;
      differs[size_t(n)] =
          acc.probeConstLeaf(nb) ||
          (acc.probeValue(nb, m) && tile.normal.dot(openvdb::Vec3d(m)) < kFeatureCos);
      any = any || differs[size_t(n)];
    }
    if (!any) return;
  }
  auto side = [&](const openvdb::Coord& b, int axis) {
    return b[axis] < lo[axis] ? 0 : b[axis] > hi[axis] ? 2 : 1;
  };
  auto onBoundary = [&](const openvdb::Coord& a) {
    for (int axis = 0; axis < 3; ++axis)
      if (a[axis] == lo[axis] || a[axis] == hi[axis]) return true;
    return false;
  };
  for (auto a = tile.box.begin(); a; ++a) {
    if (!onBoundary(*a)) continue;
    for (const openvdb::Coord& d : offsets) {
      const openvdb::Coord b = *a + d;
      if (tile.box.isInside(b) || !differs[size_t(side(b, 0) * 9 + side(b, 1) * 3 + side(b, 2))])
        continue;
      openvdb::Vec3f m;
      if (acc.probeValue(b, m) && tile.normal.dot(openvdb::Vec3d(m)) < kFeatureCos) {
        out.setValueOn(*a);
        out.setValueOn(b);
      }
    }
  }
}

/// Every tile's kinks (markKinksAcrossTile) added to @a mask.
void addKinksAcrossTiles(const openvdb::Vec3SGrid& normals,
                         const std::vector<openvdb::Coord>& offsets, openvdb::BoolTree& mask) {
  const std::vector<NormalTile> tiles = normalTiles(normals);
  tbb::enumerable_thread_specific<openvdb::BoolTree> locals(openvdb::BoolTree(false));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tiles.size(), 64),
                    [&](const tbb::blocked_range<size_t>& r) {
                      openvdb::tree::ValueAccessor<openvdb::BoolTree> out(locals.local());
                      openvdb::Vec3SGrid::ConstAccessor acc = normals.getConstAccessor();
                      for (size_t i = r.begin(); i != r.end(); ++i)
                        markKinksAcrossTile(acc, tiles[i], offsets, out);
                    });
  for (openvdb::BoolTree& local : locals) mask.topologyUnion(local);
}

}  // namespace

openvdb::BoolTree::Ptr featureVoxels(const openvdb::Vec3SGrid& normals) {
  openvdb::BoolTree::Ptr mask(new openvdb::BoolTree(false));
  std::vector<const openvdb::Vec3STree::LeafNodeType*> leaves;
  for (auto it = normals.tree().cbeginLeaf(); it; ++it) leaves.push_back(&*it);
  tbb::enumerable_thread_specific<openvdb::BoolTree> locals(openvdb::BoolTree(false));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 16),
                    [&](const tbb::blocked_range<size_t>& r) {
                      openvdb::BoolTree& local = locals.local();
                      openvdb::tree::ValueAccessor<openvdb::BoolTree> out(local);
                      openvdb::Vec3SGrid::ConstAccessor acc = normals.getConstAccessor();
                      for (size_t i = r.begin(); i != r.end(); ++i)
                        for (auto v = leaves[i]->cbeginValueOn(); v; ++v) {
                          const openvdb::Coord c = v.getCoord();
                          for (int axis = 0; axis < 3; ++axis) {
                            openvdb::Coord nb = c;
                            nb[axis] += 1;
                            openvdb::Vec3f n;
                            if (acc.probeValue(nb, n) && n.dot(*v) < kFeatureCos) {
                              out.setValueOn(c);
                              out.setValueOn(nb);
                            }
                          }
                        }
                    });
  for (openvdb::BoolTree& local : locals) mask->topologyUnion(local);
  addKinksAcrossTiles(normals, {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, *mask);
  return mask;
}

openvdb::BoolTree::Ptr kinkedVoxels(const openvdb::Vec3SGrid& normals) {
  openvdb::BoolTree::Ptr mask(new openvdb::BoolTree(false));
  std::vector<const openvdb::Vec3STree::LeafNodeType*> leaves;
  for (auto it = normals.tree().cbeginLeaf(); it; ++it) leaves.push_back(&*it);
  // Half of the 26 neighbours (the other half compare from the other side).
  std::vector<openvdb::Coord> ahead;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      for (int k = -1; k <= 1; ++k)
        if (i > 0 || (i == 0 && (j > 0 || (j == 0 && k > 0)))) ahead.emplace_back(i, j, k);
  tbb::enumerable_thread_specific<openvdb::BoolTree> locals(openvdb::BoolTree(false));
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, leaves.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
        openvdb::tree::ValueAccessor<openvdb::BoolTree> out(locals.local());
        openvdb::Vec3SGrid::ConstAccessor acc = normals.getConstAccessor();
        for (size_t i = r.begin(); i != r.end(); ++i)
          for (auto v = leaves[i]->cbeginValueOn(); v; ++v) {
            const openvdb::Coord c = v.getCoord();
            const openvdb::Vec3d n(*v);
            for (const openvdb::Coord& d : ahead) {
              openvdb::Vec3f m;
              if (acc.probeValue(c + d, m) && n.dot(openvdb::Vec3d(m)) < kFeatureCos) {
                out.setValueOn(c);
                out.setValueOn(c + d);
              }
            }
          }
      });
  for (openvdb::BoolTree& local : locals) mask->topologyUnion(local);
  addKinksAcrossTiles(normals, ahead, *mask);
  return mask;
}

openvdb::BoolTree::Ptr nearFeatureVoxels(const openvdb::BoolTree& features) {
  openvdb::BoolTree::Ptr near(new openvdb::BoolTree(features));
  openvdb::tools::dilateActiveValues(*near, 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                     openvdb::tools::IGNORE_TILES);
  return near;
}

}  // namespace nuoffset::kernel
