/// @file simplify_within_bound.h
/// @brief The bounded toolpath mesh simplified within its bound (simplifyMesh), kept only as
/// measured against the level set: extractSurface's last phase, and the tiles' own.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/probe.h"

namespace nuoffset {

struct ExtractOptions;

/// How many times extractSurface simplifies, at most, before it keeps the mesher's mesh
/// (each attempt frozen around where the last one failed). Keeping the mesher's mesh costs
/// about ten times the triangles: the Menger sponge at 0.002 in failed its third attempt
/// with 8 triangles beyond the bound (after 26, then 6, crossing) and was written with
/// 5,933,248 triangles, against 633,130 when an attempt is kept.
constexpr int kMaxSimplifyAttempts = 5;

/// What ExtractOptions::simplify did.
struct SimplifyReport {
  size_t trianglesBefore = 0;  ///< 0: not run
  size_t verticesRemoved = 0;  ///< by the attempt kept (0 when none was)
  int attempts = 0;
  bool kept = false;  ///< false: every attempt crossed or measured beyond the bound
};

/// Simplify @a mesh, extractSurface's mesh of @a grid or a tile's owned part of it (open at
/// the seams: the seams' vertices and edges stay), as ExtractOptions::simplify does, with
/// @a options' maxDeviation, normals and writtenScale; vertices in options.pinned are kept
/// and never collapsed onto. It measures @a mesh first (measureMeshDeviation).
/// \return the measured deviation of the mesh left in @a mesh: the simplified one if kept.
MeshDeviation simplifyWithinBound(TriangleMesh& mesh, const openvdb::FloatGrid& grid,
                                  const ExtractOptions& options, SimplifyReport& report);

/// The bounded mesher's last phase (ExtractOptions::simplify): @a mesh, measured
/// @a perTriangle (and @a deviation, replaced by the kept mesh's; @a nearFeatures: the
/// measure's near-feature voxels, @a kinks its kinked voxels, or null), simplified within the bound
/// and kept if it crosses nothing as written and measures within the bound (or the mesher's own
/// maximum, if that is larger); else the mesher's triangles around what crossed or measured beyond
/// are frozen and it is tried again.
void simplifyMeasured(TriangleMesh& mesh, const std::vector<float>& perTriangle,
                      const openvdb::FloatGrid& grid, const ExtractOptions& options,
                      const openvdb::BoolTree* nearFeatures, const openvdb::BoolTree* kinks,
                      std::optional<MeshDeviation>& deviation, SimplifyReport& report);

}  // namespace nuoffset
