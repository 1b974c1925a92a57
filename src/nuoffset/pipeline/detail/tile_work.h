/// @file tile_work.h
/// @brief (internal, pipeline/) One tile of a tiled compensate() as computed, before the
/// result takes it in; and its bytes, for a tile computed by another process
/// (TileExchange).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/morphology.h"
#include "nuoffset/volume/probe.h"

namespace nuoffset::detail {

/// What computing one tile gives: the counters the result sums, the owned toolpath
/// triangles (world units) and the grids the result assembles or onTile reads. Grids not
/// asked for are null.
struct TileWork {
  bool empty = true;          ///< no part voxel in the tile: nothing else is set
  size_t partVoxels = 0;      ///< active part voxels in the tile's leaves
  size_t toolpathVoxels = 0;  ///< active eroded voxels in the tile's leaves
  MorphologyStats erode;
  int meshings = 0;
  size_t refinedCells = 0;
  size_t crossingTriangles = 0;
  size_t flippedQuads = 0;
  size_t splitEdges = 0;           ///< the tile's own (ExtractStats)
  size_t sharpVertices = 0;        ///< the tile's own (ExtractOptions::countedIn)
  size_t untangledVertices = 0;    ///< the tile's own
  size_t unprojectedVertices = 0;  ///< the tile's own; untangling's counters (ExtractStats)
  size_t foldTriangles = 0;
  size_t crossingPairsFound = 0;
  size_t crossingPairsLeft = 0;
  std::vector<StageTiming> meshPhases;  ///< ExtractStats::phases
  SimplifyReport simplification;        ///< of the owned triangles
  TriangleMesh owned;
  std::optional<MeshDeviation> deviation;  ///< when measured
  std::vector<StageTiming> timings;
  /// The part's level set on the tile and its halo (world units, negative inside).
  openvdb::FloatGrid::Ptr part;
  openvdb::FloatGrid::Ptr eroded;        ///< the eroded field on the tile and its ring
  openvdb::FloatGrid::Ptr compensation;  ///< the compensation field on the part tile
};

/// @a work as bytes (the same build reads them: counters are copied as they are in memory;
/// grids go through OpenVDB's stream format with every value, inactive ones included).
std::string tileWorkBytes(const TileWork& work);

/// The tile that tileWorkBytes() wrote. \throw std::runtime_error naming @a what when the
/// bytes are not one tile's.
TileWork tileWorkFromBytes(const std::string& bytes, const std::string& what);

}  // namespace nuoffset::detail
