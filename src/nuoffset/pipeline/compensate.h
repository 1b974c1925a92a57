/// @file compensate.h
/// @brief The whole compensation of one placed part: voxelize, erode, renormalize, mesh.
///
/// This is the library's main entry point for slicer developers:
/// @code
///   nuoffset::MachineProfile machine = nuoffset::loadMachineProfile("viper-pro-like");
///   auto shape = nuoffset::makeCureShape(machine, /*uniform=*/false);
///   nuoffset::TriangleMesh part = nuoffset::placeOnPlatform(nuoffset::readMesh("part.stl"),
///       nuoffset::Unit::Millimetre, {0, std::array<double, 2>{10, 8}}, machine, "part.stl");
///   nuoffset::CompensateOptions opt;
///   opt.voxelSize = 0.002;  // world units (the profile's: inches)
///   nuoffset::CompensateResult r = nuoffset::compensate(part, *shape, opt);
///   nuoffset::writeStl(r.toolpath, "toolpath.stl", 25.4);  // back to mm
/// @endcode
#pragma once

#include <optional>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/pipeline/memory_estimate.h"
#include "nuoffset/progress.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/morphology.h"
#include "nuoffset/volume/probe.h"

namespace nuoffset {

/// What a tiled compensate() hands out per tile (TileObserver).
struct TileOutput {
  /// The toolpath triangles the tile owns, with their own vertices (world units). Seam
  /// vertices are bit-identical to the neighbours', so the tiles' triangles weld.
  const TriangleMesh& owned;
  /// The part's level set on the tile and its halo (world units, negative inside; bit for
  /// bit the whole part's there).
  const openvdb::FloatGrid& part;
  /// XY boxes (world units, unbounded in z) holding the centroids of every later tile's
  /// triangles; empty after the last tile.
  std::vector<Box3> pending;
  /// How far (world units) a triangle's vertices may lie from its owner's tile.
  double reach = 0;
  /// With CompensateOptions::layersByTile: the tile's eroded field (world units, zero set =
  /// the toolpath; bit for bit the assembled field's in @a cells and its ring), else null.
  const openvdb::FloatGrid* toolpathField = nullptr;
  /// The tile's own cells (index space; leaf-aligned in x and y, the part's z range).
  openvdb::CoordBBox cells;
};

/// Called once per tile of a tiled compensate() (CompensateOptions::tileSize), in tile
/// order. What needs the part's level set at the toolpath (the report's offsets) is
/// measured here, since the whole grid never exists; a streamed toolpath is written here
/// (CompensateOptions::streamToolpath).
using TileObserver = std::function<void(const TileOutput& tile)>;

/// Spreads a tiled compensate()'s tiles over processes that all make the same call with
/// the same part and options (the CLI's MPI ranks): tile k of the plan (in tile order,
/// empty tiles included) is computed by process k % processes. Process 0 takes every tile
/// in order, its own and the others' (receive), and builds the result and calls onTile as
/// one process would: the same bytes. Every other process only computes its tiles and
/// hands each to process 0 (send); its result then holds the plan's figures only (no
/// mesh, no grids, tiles = 0) and its onTile is never called.
struct TileExchange {
  int processes = 1;  ///< >= 1
  int self = 0;       ///< this process, in [0, processes)
  /// Called on the process that computed tile @a k (not 0), in tile order.
  std::function<void(size_t k, const std::string& bytes)> send;
  /// Called on process 0, in tile order: what process @a from sent for tile @a k.
  std::function<std::string(size_t k, int from)> receive;
};

/// Options of compensate(). Lengths in world units (the machine profile's unit).
struct CompensateOptions {
  double voxelSize = 0;  ///< world units; 0 = derive from @ref tolerance
  double tolerance = 0;  ///< world units; used when voxelSize == 0 (see voxelSizeForTolerance)
  /// Bound (world units) on the toolpath mesh's distance to its level set's zero set, which
  /// sets how far the mesher may merge cells (adaptivityForDeviation, then refinement where
  /// a triangle is measured beyond it). 0: no bound, one vertex per surface cell (adaptivity
  /// 0). kDefaultMaxDeviationVoxels is the value the issue asks for as a default.
  double maxDeviation = 0;
  /// With maxDeviation: simplify the bounded mesh within the bound (ExtractOptions::
  /// simplify; in a tiled run each tile's owned triangles, its seams kept).
  bool simplify = true;
  /// Expert override: volumeToMesh adaptivity in [0, 1], used as it is (no bound; the
  /// deviation is still measured). Unset: derived from maxDeviation.
  std::optional<double> adaptivity;
  /// Place vertices on sharp edges and corners of the toolpath by the quadratic-error point
  /// of the erosion's Hermite normals (DESIGN section 7), instead of the mean of crossings.
  /// Off by default: see the README (its cost on parts made of voxel-sized features).
  bool sharpFeatures = false;
  /// Untangle the toolpath mesh (ExtractOptions::untangle): find its crossing triangles and
  /// move their vertices back toward the mesher's own points (a sharp vertex first to its
  /// projected position). In tiles, vertices within kOwnerReach + 1 voxels of a seam between
  /// tiles stay where they are (the neighbour places them too). Always done with sharpFeatures or a
  /// bound.
  bool untangle = true;
  /// The toolpath writer's scale from world units to the file's: untangling tests crossings
  /// on the points as the float file stores them (ExtractOptions::writtenScale).
  double writtenScale = 1.0;
  /// Band half-width (voxels) of the level set handed out (toolpathGrid). The erosion
  /// itself computes erosionHalfWidth(halfWidth) voxels, all the mesher needs.
  double halfWidth = 3;
  /// Voxels added to the part's exterior band (the erosion needs halfWidth + 1): room for a
  /// later simulateCompensation() whose predicted surface may lie outside the part.
  double extraExteriorBand = 0;
  int projectionSteps = 3;
  /// Measure the toolpath mesh's distance to the zero set of its level set
  /// (measureMeshDeviation on the eroded field, with its normals) into
  /// CompensateResult::deviation. Always done when the mesh is bounded (maxDeviation >= 0).
  bool measureDeviation = false;
  /// Also return the renormalized toolpath grid and the compensation field (for .vdb output).
  bool keepGrids = true;
  /// Also return the eroded field itself (zero set = the toolpath, not a distance field):
  /// what the layer slicer cuts.
  bool keepToolpathField = false;
  /// Tiled runs: also assemble the part's level set (CompensateResult::part; a whole-part
  /// run always returns it). keepGrids implies it.
  bool keepPart = false;
  /// Tiled runs whose layers are sliced tile by tile (TiledSlicer), at this layer thickness
  /// (world units; 0 = none): onTile gets each tile's eroded field (TileOutput::
  /// toolpathField) and keepToolpathField assembles nothing; the plan counts the layers'
  /// pieces held until the end (estimateSectionBytes) instead of the whole field. With
  /// layersWithReference, the part's sections too (the slicer's reference; keepPart is then
  /// not needed for them).
  double layersByTile = 0;
  bool layersWithReference = false;
  /// Refuse (ResourceLimit) when the estimated peak memory exceeds this many bytes;
  /// 0 = 90% of the memory available now.
  size_t memoryBudget = 0;
  /// Tiles: > 0 computes the toolpath in square XY tiles of this side (world units, rounded
  /// to whole leaves of 8 voxels), each voxelized with a halo of the cure shape's reach
  /// (voxelizeRegion), eroded, meshed and kept where it owns the triangles; only one tile's
  /// grids exist at a time. 0: one run over the whole part, unless tileWhenNeeded.
  double tileSize = 0;
  /// When the whole part's estimate exceeds the budget, tile it instead of refusing (the
  /// tile side then follows from the budget; ResourceLimit only when one tile cannot fit).
  bool tileWhenNeeded = false;
  TileObserver onTile;  ///< see TileObserver (tiled runs only)
  /// Tiled runs: the owned triangles go to onTile only, not into CompensateResult::toolpath,
  /// and the plan counts one tile's mesh (and a window of its neighbours') instead of the
  /// whole mesh. A whole-part run returns its mesh regardless.
  bool streamToolpath = false;
  /// Tiled runs: share the tiles with other processes (see TileExchange; null: all here).
  /// \pre every process's call tiles the part the same way: the same memoryBudget (not 0)
  /// or tileSize.
  const TileExchange* tileExchange = nullptr;
  ProgressFn progress;  ///< stages: voxelize, erode, renormalize, mesh (tiled: "tiles")
};

/// Output of compensate().
struct CompensateResult {
  /// Watertight, outward oriented, world units, platform coordinates (empty for a tiled run
  /// with streamToolpath: the tiles' triangles went to onTile).
  TriangleMesh toolpath;
  openvdb::FloatGrid::Ptr part;  ///< level set of F (always; tiled: with keepGrids or keepPart)
  openvdb::FloatGrid::Ptr toolpathGrid;   ///< renormalized level set of H (if keepGrids)
  openvdb::FloatGrid::Ptr compensation;   ///< local offset sigma_v(n), world units (if keepGrids)
  openvdb::FloatGrid::Ptr toolpathField;  ///< the eroded field (if keepToolpathField)
  double voxelSize = 0;                   ///< world units
  double halfWidth = 0;  ///< the erosion's band, voxels (erosionHalfWidth of the option)
  BandWidths partBand;   ///< voxels
  size_t partActiveVoxels = 0;
  size_t toolpathActiveVoxels = 0;
  size_t estimatedPeakBytes = 0;
  MorphologyStats erode;
  std::optional<MeshDeviation> deviation;  ///< of the toolpath mesh (if measured)
  double maxDeviation = 0;                 ///< the bound used, world units (0: none)
  double adaptivity = 0;                   ///< the adaptivity the mesher started from
  ExtractStats mesh;                       ///< sharp vertices, meshings, refined cells
  std::vector<StageTiming> timings;
  /// Tiled runs: the tiles that held part of the toolpath, their side (voxels) and halo
  /// (voxels). 0: a whole-part run.
  size_t tiles = 0;
  int tileVoxels = 0, tileHaloVoxels = 0;
};

/// The suggested mesh bound, voxels (a tenth of a voxel).
constexpr double kDefaultMaxDeviationVoxels = 0.1;

/// The bound (world units; 0 = none) and starting adaptivity the mesher uses for @a o at
/// voxel size @a voxelSize (world units). \throw BadInput for an adaptivity outside [0, 1]
/// or a non-finite bound.
void resolveMeshBound(const CompensateOptions& o, double voxelSize, double& maxDeviation,
                      double& adaptivity);

/// Voxel size (world units) for a requested accuracy @a tolerance (world units):
///     voxel = min(tolerance, min(beam radius, cure depth) / 2)
/// Every toolpath vertex lies within one voxel of the exact toolpath (faces within 0.1 voxel;
/// sharp edges are bevelled by up to one voxel), so a voxel of `tolerance` meets it
/// everywhere; the second term keeps at least two voxels across the smallest bullet
/// semi-axis, below which the cure shape is not resolved at all.
double voxelSizeForTolerance(double tolerance, const LocalShape& centreShape);

/// The voxel size (world units) compensate() works at for a part with XY bounds @a bounds:
/// options.voxelSize when > 0, else voxelSizeForTolerance(options.tolerance, the shape at the
/// centre of @a bounds). \throw BadInput when neither is a positive length.
double resolvedVoxelSize(const CompensateOptions& options, const CureShape& shape,
                         const Box3& bounds);

/// The half-width (voxels) of the band the erosion computes exactly for grids handed out with
/// @a outputHalfWidth (voxels): at most 2. The mesher only reads values within sqrt(3) voxels
/// of the surface (its sign changes and the vertex projection's cells), so the toolpath mesh
/// does not depend on it (the README's "where compensate saves time" has the figures).
double erosionHalfWidth(double outputHalfWidth);

/// Part band widths (voxels) for a cure shape and the erosion's @a halfWidth: the exterior
/// is halfWidth + 1 (interpolation); the interior reaches every voxel the erosion does not
/// settle by the Lipschitz bound, deeper than extent + halfWidth, plus half a voxel.
BandWidths partBandFor(const CureShape& shape, const TriangleMesh& part, double voxelSize,
                       double halfWidth);

/// The peak memory (bytes) compensate() needs for @a part with @a options: the whole-part
/// estimate, or, when it tiles (options.tileSize, or tileWhenNeeded with the whole part over
/// options.memoryBudget), one tile's run plus the whole toolpath mesh (one tile's with
/// options.streamToolpath). Allocates no grid.
/// \throw as compensate() for bad options; ResourceLimit when it tiles and not even a
/// 64-voxel tile fits the budget.
size_t estimateCompensateBytes(const TriangleMesh& part, const CureShape& shape,
                               const CompensateOptions& options);

/// Compensate one closed, validated, placed part (world units, platform coordinates).
/// \throw BadInput for bad options or a part outside the cure model's domain; ResourceLimit
/// when the estimate exceeds options.memoryBudget (before any grid is allocated); Cancelled
/// when options.progress cancels.
CompensateResult compensate(const TriangleMesh& part, const CureShape& shape,
                            const CompensateOptions& options);

}  // namespace nuoffset
