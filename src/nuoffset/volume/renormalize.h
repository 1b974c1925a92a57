/// @file renormalize.h
/// @brief Restore the distance property of a level set whose zero crossing is right.
#pragma once

#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Return a true signed distance field (world units, negative inside) with the same zero
/// crossing as @a grid and a band of @a halfWidth voxels on each side.
/// Voxels next to the zero crossing get their distance from the crossings along the three
/// axes (exact for planes); the rest by fast sweeping (OpenVDB's sdfToSdf).
openvdb::FloatGrid::Ptr renormalizeLevelSet(const openvdb::FloatGrid& grid, double halfWidth,
                                            const ProgressFn& progress = {});

/// Widen the exterior band of @a grid (a level set, negative inside, whose band values are
/// kept as they are) to @a exteriorVoxels by fast sweeping outward (OpenVDB's dilateSdf):
/// the new voxels get eikonal distances from the existing band. Inactive values become
/// +-exteriorVoxels voxels (world units). Used to simulate a toolpath straight from the
/// erosion's field instead of re-voxelizing its mesh.
openvdb::FloatGrid::Ptr widenExteriorBand(const openvdb::FloatGrid& grid, double exteriorVoxels);

}  // namespace nuoffset
