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
/// After the grids' stage of a whole-part run: bytes per active part voxel of the grids
/// still held while the mesh is checked and written (the part's level set and the
/// result's field), and bytes per output triangle of the mesh with the writer's checks
/// (edge maps, weld and self-intersection grids). Fitted to plate_holes whole at 0.004 and
/// 0.002 in (peak RSS 6.07 and 24.7 GB; 117 M and 622 M part voxels, 26.5 M and 105.8 M
/// triangles).
constexpr double kMeshPhaseBytesPerBandVoxel = 5.0;
constexpr double kWrittenMeshBytesPerTriangle = 200.0;
/// Bytes per part band voxel of each grid a run keeps for its caller (whole-part runs hand
/// them back; tiled runs assemble them from the tiles): the part's level set; the eroded
/// field (on the part's leaves, whose topology the erosion keeps: plate_holes at 0.002 in
/// took 3.8) and the compensation field; the renormalized toolpath grid (a thin band).
constexpr double kPartGridBytesPerBandVoxel = 6.0;
constexpr double kFieldBytesPerBandVoxel = 4.5;
constexpr double kRenormalizedBytesPerBandVoxel = 2.0;
/// The process itself, counted in every estimate: code, OpenVDB's and TBB's set-up and the
/// input mesh of a usual part (about 0.15 GB resident before the first grid).
constexpr double kProcessBytes = 128e6;
/// Bytes per part band voxel of the Hermite normals (--sharp-features) that the erosion or
/// dilation records and the mesher reads: held from the morphology's stage through the
/// mesh's. A leaf of normals is 6 KB, or one tile where they agree (flat faces). Fitted with
/// a margin to the armadillo at 0.002 in and the bunny at 0.0025 in (7.5 and 11.5 measured).
constexpr double kNormalsBytesPerBandVoxel = 14.0;
/// Peak bytes per active part voxel of simulateCompensation (the field extended in place).
constexpr double kExtendedFieldBytesPerVoxel = 12.0;

/// Active voxels of the level set of @a mesh (world units) at @a voxelSize (world units)
/// with @a band (voxels): a shell of the band's thickness, never more than the part's volume
/// plus its exterior shell (thin parts).
double estimateBandVoxels(const TriangleMesh& mesh, double voxelSize, const BandWidths& band);

/// Peak bytes of voxelizing @a mesh (world units) at @a voxelSize (world units) with @a band
/// (voxels), then eroding or dilating it, meshing the result (two triangles per voxel face
/// its surface crosses, |n_x| + |n_y| + |n_z| per unit of area) and checking and writing that
/// mesh whole: compensate() and simulate(). The larger of the grids' stage and the mesh's
/// stage; @a heldBytesPerBandVoxel more per band voxel in the mesh's stage for grids kept for
/// the caller (.vdb, layers), and @a bothStagesBytesPerBandVoxel more in both (the Hermite
/// normals).
size_t estimatePeakBytes(const TriangleMesh& mesh, double voxelSize, const BandWidths& band,
                         double heldBytesPerBandVoxel = 0, double bothStagesBytesPerBandVoxel = 0);

/// Bytes of the toolpath mesh of @a mesh (world units) at @a voxelSize (world units): about
/// two triangles per voxel face its surface crosses, with their vertices (held, not checked or
/// written).
size_t estimateMeshBytes(const TriangleMesh& mesh, double voxelSize);

/// A TiledSlicer's pieces: about 1.5 per voxel of contour length (marching squares crosses
/// between 1 and sqrt(2) cells per voxel, diagonals most), 32 bytes each and 48 with the
/// growth of the vectors that hold them.
constexpr double kSectionPiecesPerVoxelLength = 1.5;
constexpr double kSectionBytesPerPiece = 48.0;

/// Bytes a TiledSlicer holds for @a mesh's sections (world units) at @a voxelSize, every
/// @a layerThickness (world units): one piece per cell a contour crosses; the contours'
/// length over all layers is the walls' area (each triangle's area times its normal's
/// horizontal part) over the thickness.
size_t estimateSectionBytes(const TriangleMesh& mesh, double voxelSize, double layerThickness);

/// Peak bytes of widening @a toolpath (a level set) to @a band (voxels) and dilating it:
/// simulateLevelSet().
size_t estimateWidenedBytes(const openvdb::FloatGrid& toolpath, const BandWidths& band);

/// Peak bytes of simulateCompensation() on a compensation whose part grid is @a part.
size_t estimateExtendedFieldBytes(const openvdb::FloatGrid& part);

}  // namespace nuoffset
