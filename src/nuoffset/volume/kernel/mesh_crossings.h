/// @file mesh_crossings.h
/// @brief (internal, volume/) The toolpath mesh's crossing triangles as a file stores them,
/// and the quad flip that undoes those the mesher's own points keep: what untangling and the
/// bounded mesher's refinement (volume/extract) test and mend. No OpenVDB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"

namespace nuoffset::kernel {

/// The triangles of @a mesh whose bounding box meets that of one of @a seeds (the seeds
/// included, sorted): every triangle a seed can cross.
std::vector<uint32_t> trianglesMeeting(const TriangleMesh& mesh,
                                       const std::vector<uint32_t>& seeds);

/// The triangles of @a mesh that cross another as the writer sees them (roundedAsWritten with
/// @a writtenScale, kWrittenCrossing), by index. Merged regions' polygons can cross where
/// single cells' do not: their vertices sit far from the sign changes the quads join, and
/// extract.cpp's untangling, which only looks near large moves, does not see them
/// (prusa_extruder_idler at 0.005 in with --max-deviation: 10 pairs, refused by the writer).
std::vector<uint32_t> crossingTriangles(const TriangleMesh& mesh, double writtenScale);

/// Crossings the mesher's own points keep (untangling moved every vertex of the pair back,
/// and fandisk at 2 in, 0.005 in, the -x edge, 30 degrees, --sharp-features --max-deviation
/// 0.1 voxel, still had one): where a crossing triangle is half of a quad, the quad's other
/// diagonal is tried, and kept when it leaves fewer crossing pairs among the triangles near
/// the quads (kUnroundedCrossing, the points as @a writtenScale and float store them) and
/// turns neither half over against the quad. No vertex moves; the quad's four edges stay.
/// Triangles from @a quadStart on are quad halves, two per quad (extract.cpp's triangulate).
/// \return the quads flipped.
size_t flipCrossingQuads(TriangleMesh& mesh, size_t quadStart, double writtenScale);

}  // namespace nuoffset::kernel
