/// @file read_mesh.h
/// @brief Read triangle meshes: ASCII STL, OBJ, PLY and OFF through OpenMesh's parsers,
///        binary STL with a bounded reader of our own.
#pragma once

#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Read a mesh file. Polygons are fan-triangulated; vertices with identical coordinates are
/// welded. The result is the raw soup as the file has it (no repair, no validation).
///
/// STL type is decided from the file itself, not from its first word: a file is binary when
/// its size is exactly 84 + 50 * (triangle count in the header), so binary files whose
/// 80-byte header starts with "solid" are read correctly.
/// Throws BadInput (naming the file) for unreadable, empty or malformed files.
TriangleMesh readMesh(const std::string& path);

}  // namespace nuoffset
