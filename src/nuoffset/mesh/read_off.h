/// @file read_off.h
/// @brief Object File Format (ASCII OFF, COFF, NOFF).
#pragma once

#include <cstdint>
#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Read an ASCII OFF file (COFF and NOFF too: numbers after x y z are ignored); the
/// declared counts are checked against what the file holds; polygons become fans.
/// \throw BadInput naming @a path and the line for a malformed or truncated file.
TriangleMesh readOff(const std::string& path);

}  // namespace nuoffset
