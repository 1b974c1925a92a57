// Shared invariant checks on meshes, used across the test suite.
#pragma once

#include <functional>
#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace checks {

/// The message of the nuoffset::DefectiveOutput that @a write throws: a writer's refusal.
/// "" (and a test failure naming @a what) when it returns instead.
std::string refusal(const std::function<void()>& write, const std::string& what);

/// Closed and 2-manifold (every edge in exactly two triangles), consistently oriented,
/// with positive signed volume and @a shells edge-connected shells (0: any number; stray
/// bubbles inside a part are separate shells). Returns "" when all hold, else what failed.
std::string watertightOutward(const nuoffset::TriangleMesh& mesh, size_t shells = 1);

/// What a slicer finds in the binary STL file @a path, read here independently of the
/// library (own parser; vertices welded on exact float coordinates, as slicers do):
/// "" when it is a closed, consistently oriented 2-manifold (every edge in exactly two
/// triangles, in opposite directions; the triangles around every vertex one fan) without
/// zero-area triangles, else a list of the defects found. @a triangles gets the count.
/// With @a zeroArea false, zero-area triangles are not counted as defects.
std::string stlSlicerDefects(const std::string& path, size_t* triangles = nullptr,
                             bool zeroArea = true);

/// Append @a piece's vertices and triangles to @a mesh (its triangles renumbered after
/// @a mesh's vertices; nothing welded): several shells as one mesh.
void appendMesh(nuoffset::TriangleMesh& mesh, const nuoffset::TriangleMesh& piece);

/// A fresh build folder for one test's files (removed and recreated).
std::string scratchDir(const std::string& name);

/// Path of ../shared/models (relative to the source tree), or "" when absent.
std::string sharedModels();

}  // namespace checks
