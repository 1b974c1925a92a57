/// @file read_obj.h
/// @brief Wavefront OBJ files (geometry only).
#pragma once

#include <cstdint>
#include <string>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset {

/// Read an OBJ file: `v x y z [w]`; `f a b c ...` with a, a/t, a//n or a/t/n, 1-based or
/// negative (relative); polygons become fans; every other statement (vt, vn, g, o, s,
/// usemtl, l, ...) is ignored.
/// \throw BadInput naming @a path and the line for a malformed statement.
TriangleMesh readObj(const std::string& path);

}  // namespace nuoffset
