/// @file memory_estimate.h
/// @brief The peak memory of the pipeline's runs, estimated before any grid is allocated
/// (compared with a budget by checkMemoryBudget, memory.h).
#pragma once

#include <cstddef>

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Peak bytes per active voxel of a level set band that is voxelized (meshToVolume's index
/// and mask grids), then eroded or dilated (input and output grids side by side).
constexpr double kPeakBytesPerBandVoxel = 24.0;
/// The same for one tile of a tiled compensate(): voxelizeRegion grows its band to the wider
/// width on both sides and keeps meshToVolume's triangle index for the relaxation (38 bytes
/// per band voxel measured on a 1 in cube at 0.003 in, against voxelizeMesh's 22).
constexpr double kTiledPeakBytesPerBandVoxel = 40.0;
/// Peak bytes per active part voxel of simulateCompensation (the field extended in place).
constexpr double kExtendedFieldBytesPerVoxel = 12.0;

/// Peak bytes of voxelizing @a mesh (world units) at @a voxelSize (world units) with @a band
/// (voxels), then eroding or dilating it and meshing the result (about two triangles per
/// voxel face): compensate() and simulate().
size_t estimatePeakBytes(const TriangleMesh& mesh, double voxelSize, const BandWidths& band);

/// Bytes of the toolpath mesh of @a mesh (world units) at @a voxelSize (world units): about
/// two triangles per voxel face, with their vertices; part of estimatePeakBytes.
size_t estimateMeshBytes(const TriangleMesh& mesh, double voxelSize);

/// Peak bytes of widening @a toolpath (a level set) to @a band (voxels) and dilating it:
/// simulateLevelSet().
size_t estimateWidenedBytes(const openvdb::FloatGrid& toolpath, const BandWidths& band);

/// Peak bytes of simulateCompensation() on a compensation whose part grid is @a part.
size_t estimateExtendedFieldBytes(const openvdb::FloatGrid& part);

}  // namespace nuoffset
