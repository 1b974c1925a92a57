/// @file read_stl.h
/// @brief STL files, binary and ASCII.
#pragma once

#include <cstdint>
#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Read an STL file of @a size bytes (> 0). It is binary when its size is exactly 84 + 50 *
/// (the triangle count in its header), so binary files whose 80-byte header starts with
/// "solid" are read correctly; otherwise it must be ASCII STL (keyword structure checked
/// here, numbers parsed by OpenMesh). The raw triangle soup, one vertex per corner.
/// \throw BadInput naming @a path for a truncated, inconsistent or malformed file.
TriangleMesh readStl(const std::string& path, uintmax_t size);

}  // namespace nuoffset
