/// @file feature_voxels.h
/// @brief (internal, volume/) Where the Hermite normals of a level set turn sharply: the
/// voxels the bounded mesher keeps from merging and near which its measure leaves the bound to
/// the sharp-feature rule. OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

namespace nuoffset::kernel {

/// Whether a corner of cell @a ijk (its lowest corner) is on in @a mask: read from one leaf
/// when the cell lies inside it, else corner by corner.
inline bool anyCellCornerOn(openvdb::tree::ValueAccessor<const openvdb::BoolTree>& mask,
                            const openvdb::Coord& ijk) {
  using Leaf = openvdb::BoolTree::LeafNodeType;
  if ((ijk.x() & 7) < 7 && (ijk.y() & 7) < 7 && (ijk.z() & 7) < 7) {
    const Leaf* leaf = mask.probeConstLeaf(ijk);
    if (!leaf) return mask.isValueOn(ijk);  // a tile: all its voxels alike
    const openvdb::Index o = Leaf::coordToOffset(ijk);
    for (openvdb::Index i = 0; i < 8; ++i)
      if (leaf->isValueOn(o + ((i >> 2) << 6) + (((i >> 1) & 1) << 3) + (i & 1))) return true;
    return false;
  }
  for (int i = 0; i < 8; ++i)
    if (mask.isValueOn(ijk.offsetBy(i >> 2, (i >> 1) & 1, i & 1))) return true;
  return false;
}

/// The voxels whose Hermite normal differs from a face neighbour's by more than kFeatureCos
/// (hermite_cell.h): sharp edges and corners (and tightly curved regions). A tile of
/// @a normals (one flat normal) holds such voxels only on its boundary, where a neighbour
/// differs from it (another tile's, or a leaf's).
openvdb::BoolTree::Ptr featureVoxels(const openvdb::Vec3SGrid& normals);

/// The voxels whose Hermite normal differs from one of its 26 neighbours' by more than
/// kFeatureCos, compared as HermiteCell::feature() compares a cell's corners (in double):
/// every pair of corners that makes a cell a feature cell lies in it, so a cell none of
/// whose corners is in it is not one (cellMayBeFeature), and its corners need no gathering.
openvdb::BoolTree::Ptr kinkedVoxels(const openvdb::Vec3SGrid& normals);

/// Whether cell @a ijk (its lowest corner) has a corner in @a kinks (kinkedVoxels): unless
/// it does, HermiteCell::feature() is false there.
inline bool cellMayBeFeature(openvdb::tree::ValueAccessor<const openvdb::BoolTree>& kinks,
                             const openvdb::Coord& ijk) {
  return anyCellCornerOn(kinks, ijk);
}

/// @a features (featureVoxels) grown by one voxel in the 26-neighbourhood: the corners of
/// the cells that hold a feature voxel at a corner, or next to one (cellNearFeature).
openvdb::BoolTree::Ptr nearFeatureVoxels(const openvdb::BoolTree& features);

/// Whether a corner of cell @a ijk (its lowest corner), or of a cell next to it, is a feature
/// voxel: whether one of its corners is in @a near (nearFeatureVoxels).
inline bool cellNearFeature(openvdb::tree::ValueAccessor<const openvdb::BoolTree>& near,
                            const openvdb::Coord& ijk) {
  return anyCellCornerOn(near, ijk);
}

}  // namespace nuoffset::kernel
