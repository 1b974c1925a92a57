/// @file compensate_tiles.h
/// @brief (internal, pipeline/) compensate() tile by tile: the plan (tile side from the
/// memory budget) and the run. The public entry point is compensate() (compensate.h).
#pragma once

#include <cstddef>

#include "nuoffset/pipeline/compensate.h"

namespace nuoffset {

/// How a part is cut into tiles. Voxel units; boxes inclusive, leaf-aligned.
struct TilePlan {
  openvdb::CoordBBox box;         ///< the part's level set (levelSetBox)
  int side = 0;                   ///< tile side, voxels (a multiple of 8)
  int halo = 0;                   ///< voxelized beyond a tile's ring: the erosion's reach, voxels
  int nx = 0, ny = 0;             ///< tiles along x and y
  size_t estimatedPeakBytes = 0;  ///< one tile's run plus what is held whole
  /// Tile (ix, iy): its voxels, full height.
  openvdb::CoordBBox tile(int ix, int iy) const;
};

/// The widest tiles (side a power of two times 8 voxels, or @a tileSize world units when
/// > 0) whose run fits @a budget (bytes; 0 = memoryBudgetOrDefault), for @a part (world
/// units) at @a voxelSize (world units) with @a band (voxels) and an erosion reach of
/// @a reachVoxels (voxels). What is held whole besides one tile: the toolpath mesh and
/// @a assembledBytesPerVoxel bytes per band voxel of the whole part (the grids assembled
/// from the tiles for .vdb and layers; 0 when none is). With @a streamToolpath, the mesh is
/// not held whole: one tile's share of it is counted, four times over (the stream's window).
/// @a sectionBytes more are held until the end (a TiledSlicer's pieces), and each tile
/// holds @a tileExtraBytesPerBandVoxel more per band voxel of its own (the Hermite normals).
/// \throw ResourceLimit when not even a 64-voxel tile fits, naming both figures.
TilePlan planTiles(const TriangleMesh& part, double voxelSize, const BandWidths& band,
                   double reachVoxels, size_t budget, double tileSize,
                   double assembledBytesPerVoxel = 0, bool streamToolpath = false,
                   size_t sectionBytes = 0, double tileExtraBytesPerBandVoxel = 0);

/// Bytes per whole-part band voxel of the grids a tiled run with @a options assembles.
double assembledBytesPerVoxel(const CompensateOptions& options);

/// Whether a run with @a options untangles its toolpath mesh (ExtractOptions::untangle):
/// when asked, and always with sharp features or a bound (@a maxDeviation, world units,
/// > 0), whose moves can fold it. Whole-part and tiled runs alike.
bool untanglesToolpath(const CompensateOptions& options, double maxDeviation);

/// The body of a tiled compensate(): @a r holds the resolved voxel, bands and bound.
void compensateInTiles(const TriangleMesh& part, const CureShape& shape,
                       const CompensateOptions& options, const TilePlan& plan, CompensateResult& r);

}  // namespace nuoffset
