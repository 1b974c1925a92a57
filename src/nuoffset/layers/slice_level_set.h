/// @file slice_level_set.h
/// @brief Horizontal slices of a level set: closed contours by marching squares.
#pragma once

#include <vector>

#include "nuoffset/layers/contour.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// The zero contours of @a grid (negative inside) in the plane at height @a z (world units).
/// The field in the plane is the trilinear interpolation of the grid (linear between the two
/// voxel rows around z, bilinear across a cell), and crossings are placed on cell edges by
/// linear interpolation: sub-voxel accurate, independent of any mesh. Saddle cells are
/// resolved by the cell-centre value. Loops are closed and oriented with the inside on the
/// left: outer boundaries counter-clockwise, holes clockwise, seen from +z. World units.
/// Regions that vanish in the plane give no contour. Deterministic (sorted by the loops'
/// first edges).
std::vector<Contour> sliceLevelSet(const openvdb::FloatGrid& grid, double z);

}  // namespace nuoffset
