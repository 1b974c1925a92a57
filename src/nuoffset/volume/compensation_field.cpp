#include "nuoffset/volume/compensation_field.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <openvdb/tree/LeafManager.h>

#include <cmath>

#include "nuoffset/volume/kernel/leaf_block.h"
#include "nuoffset/volume/kernel/leaf_driver.h"

namespace nuoffset {

using kernel::centralDifference;
using kernel::checkUniform;
using kernel::InputAccessor;
using kernel::LeafT;
using openvdb::Coord;
using openvdb::FloatGrid;

openvdb::FloatGrid::Ptr compensationField(const FloatGrid& part, const CureShape& shape,
                                          double bandVoxels) {
  checkUniform(part, "compensationField");
  const double dx = part.voxelSize()[0];
  const float band = float(bandVoxels * dx);
  FloatGrid::Ptr out = FloatGrid::create(0.0f);
  out->setTransform(part.transform().copy());
  out->setName("compensation");
  out->tree().topologyUnion(part.tree());
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(out->tree());
  const openvdb::math::Transform& xform = part.transform();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, leaves.leafCount(), 16),
      [&](const tbb::blocked_range<size_t>& range) {
        InputAccessor acc(part.tree());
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

}  // namespace nuoffset
