/// @file write_stl.h
/// @brief Binary STL output (atomic).
#pragma once

#include <string>

#include "nuoffset/mesh/repair_mesh.h"
#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/mesh/write_3mf.h"

namespace nuoffset {

/// Write @a mesh as binary STL to @a path, coordinates multiplied by @a scale (to convert
/// world units back to the mesh file's unit). Written to a temporary file and renamed.
/// Throws IoError.
void writeStl(const TriangleMesh& mesh, const std::string& path, double scale = 1.0,
              const std::string& header = "vdb_nuoffset toolpath");

/// Write @a mesh as writeStl does, but only as a closed, oriented 2-manifold, as a slicer
/// checks it: the mesh is rounded as the file stores it (roundedAsWritten), repaired
/// (repairMesh; split copies parted by @a separation, in the file's unit), rounded again and
/// checked once more: a topological defect, a zero-area triangle or a self-intersecting pair
/// (counted only with @a countSelfIntersections) left refuses the mesh (requireWritable).
/// \return the defects found before the repair and those of the file (none).
/// \throw MeshRefused naming @a path and the defects left, with nothing written; IoError.
/// With @a threeMf, the valid mesh is written as 3MF (write3mf) with that unit and metadata
/// instead of STL.
MeshRepair writeValidStl(const TriangleMesh& mesh, const std::string& path, double scale,
                         const std::string& header, double separation,
                         bool countSelfIntersections = true, const ThreeMfInfo* threeMf = nullptr);

}  // namespace nuoffset
