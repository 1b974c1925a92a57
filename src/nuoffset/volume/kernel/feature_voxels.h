/// @file feature_voxels.h
/// @brief (internal, volume/) Where the Hermite normals of a level set turn sharply: the
/// voxels the bounded mesher keeps from merging and near which its measure leaves the bound to
/// the sharp-feature rule. Defined in volume/extract.cpp. OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

namespace nuoffset::kernel {

/// The voxels whose Hermite normal differs from a face neighbour's by more than kFeatureCos
/// (hermite_cell.h): sharp edges and corners (and tightly curved regions). Only the leaves
/// of @a normals hold such voxels: a leaf-sized tile is one flat normal.
openvdb::BoolTree::Ptr featureVoxels(const openvdb::Vec3SGrid& normals);

/// @a features (featureVoxels) grown by one voxel in the 26-neighbourhood: the corners of
/// the cells that hold a feature voxel at a corner, or next to one (cellNearFeature).
openvdb::BoolTree::Ptr nearFeatureVoxels(const openvdb::BoolTree& features);

/// Whether a corner of cell @a ijk (its lowest corner), or of a cell next to it, is a feature
/// voxel: whether one of its corners is in @a near (nearFeatureVoxels).
inline bool cellNearFeature(openvdb::tree::ValueAccessor<const openvdb::BoolTree>& near,
                            const openvdb::Coord& ijk) {
  for (int i = 0; i < 8; ++i)
    if (near.isValueOn(ijk.offsetBy(i >> 2, (i >> 1) & 1, i & 1))) return true;
  return false;
}

}  // namespace nuoffset::kernel
