// Checks on grids for the tests: OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace checks {

/// The bits of @a v (so -0 differs from +0).
inline uint32_t floatBits(float v) {
  uint32_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

/// Voxels (of either grid's leaves) whose value differs bit for bit (floatBits) or whose
/// active state differs.
inline size_t differingVoxels(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
  size_t n = 0;
  auto check = [&](const openvdb::FloatGrid& x, const openvdb::FloatGrid& y) {
    auto acc = y.getConstAccessor();
    for (auto leaf = x.tree().cbeginLeaf(); leaf; ++leaf)
      for (openvdb::Index i = 0; i < openvdb::FloatTree::LeafNodeType::SIZE; ++i) {
        const openvdb::Coord c = leaf->offsetToGlobalCoord(i);
        n += floatBits(leaf->getValue(i)) != floatBits(acc.getValue(c)) ||
             leaf->isValueOn(i) != acc.isValueOn(c);
      }
  };
  check(a, b);
  check(b, a);
  return n;
}

}  // namespace checks
