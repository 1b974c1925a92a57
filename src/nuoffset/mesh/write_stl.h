/// @file write_stl.h
/// @brief Binary STL output (atomic).
#pragma once

#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Write @a mesh as binary STL to @a path, coordinates multiplied by @a scale (to convert
/// world units back to the mesh file's unit). Written to a temporary file and renamed.
/// Throws IoError.
void writeStl(const TriangleMesh& mesh, const std::string& path, double scale = 1.0,
              const std::string& header = "vdb_nuoffset toolpath");

}  // namespace nuoffset
