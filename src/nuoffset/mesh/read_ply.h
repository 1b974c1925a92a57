/// @file read_ply.h
/// @brief PLY files, ASCII and binary (either byte order).
#pragma once

#include <cstdint>
#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Read a PLY file of @a size bytes. The vertex element must have x, y, z; the face
/// element's first list property holds the vertex indices (polygons become fans); every
/// other element and property is read and skipped. Declared counts are checked against the
/// file's size before anything is allocated.
/// \throw BadInput naming @a path and the problem for a malformed or truncated file.
TriangleMesh readPly(const std::string& path, uintmax_t size);

}  // namespace nuoffset
