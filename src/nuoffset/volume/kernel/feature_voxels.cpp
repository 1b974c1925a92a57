// Where the Hermite normals turn sharply (kernel/feature_voxels.h): the feature, kinked and
// near-feature voxels of the bounded mesher and its measure.
#include "nuoffset/volume/kernel/feature_voxels.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <openvdb/tools/Morphology.h>

#include <vector>

#include "nuoffset/volume/kernel/hermite_cell.h"

namespace nuoffset::kernel {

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
  return mask;
}

openvdb::BoolTree::Ptr nearFeatureVoxels(const openvdb::BoolTree& features) {
  openvdb::BoolTree::Ptr near(new openvdb::BoolTree(features));
  openvdb::tools::dilateActiveValues(*near, 1, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                     openvdb::tools::IGNORE_TILES);
  return near;
}

}  // namespace nuoffset::kernel
