/// @file feature_voxels.h
/// @brief (internal, volume/) Where the Hermite normals of a level set turn sharply: the
/// voxels the bounded mesher keeps from merging and near which its measure leaves the bound to
/// the sharp-feature rule. Defined in volume/extract.cpp. OpenVDB core only.
#pragma once

#include <openvdb/openvdb.h>

namespace nuoffset::kernel {

/// The voxels whose Hermite normal differs from a face neighbour's by more than kFeatureCos
/// (hermite_cell.h): sharp edges and corners (and tightly curved regions), each grown by
/// @a grow voxels (a cube of side 2 grow + 1 around both voxels of each such pair). Only the
/// leaves of @a normals hold such voxels: a leaf-sized tile is one flat normal.
openvdb::BoolTree::Ptr featureVoxels(const openvdb::Vec3SGrid& normals, int grow = 0);

}  // namespace nuoffset::kernel
