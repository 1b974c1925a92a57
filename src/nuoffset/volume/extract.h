/// @file extract.h
/// @brief Level set -> watertight, outward-oriented triangle mesh.
#pragma once

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/progress.h"
#include "nuoffset/volume/level_set.h"

namespace nuoffset {

/// Options of extractSurface.
struct ExtractOptions {
  double adaptivity = 0.0;  ///< OpenVDB volumeToMesh adaptivity in [0, 1]
  /// Newton steps moving each vertex onto the zero of the trilinear field (removes the
  /// mesher's inward bias on curved surfaces; planar faces are unaffected). 0 disables.
  int projectionSteps = 3;
  ProgressFn progress;  ///< stage "mesh"
};

/// Mesh the zero iso-surface of @a grid (world units). Quads are split into triangles along
/// their shorter diagonal, and the winding is made outward (counter-clockwise seen from
/// outside, as STL wants; OpenVDB's own winding is the reverse).
TriangleMesh extractSurface(const openvdb::FloatGrid& grid, const ExtractOptions& options = {});

}  // namespace nuoffset
