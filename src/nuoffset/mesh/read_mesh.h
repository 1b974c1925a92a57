/// @file read_mesh.h
/// @brief Read triangle meshes by file extension: STL (binary and ASCII), PLY, OBJ and OFF.
///        Each format has its own reader (read_stl.h, read_ply.h, read_obj.h, read_off.h);
///        only ASCII STL's numbers are parsed by OpenMesh.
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
/// \throw BadInput naming the file for a missing, unreadable, empty or malformed file, an
///        unknown extension, or one that holds no triangles.
TriangleMesh readMesh(const std::string& path);

}  // namespace nuoffset
