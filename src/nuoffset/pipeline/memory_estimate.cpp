#include "nuoffset/pipeline/memory_estimate.h"

#include <algorithm>
#include <cmath>

namespace nuoffset {

namespace {

/// Triangles of a mesh of @a area voxel faces: about two per face.
constexpr double kTrianglesPerVoxelFace = 2.2;

/// The toolpath mesh for @a area voxel faces, with vertices.
double meshBytes(double area) {
  return area * kTrianglesPerVoxelFace * (12 + 12 + 24);
}

}  // namespace

double estimateBandVoxels(const TriangleMesh& part, double voxelSize, const BandWidths& band) {
  const double area = part.area() / (voxelSize * voxelSize);  // voxel faces
  const double volume = std::fabs(part.signedVolume()) / std::pow(voxelSize, 3);
  return std::min(area * (band.exterior + band.interior), volume + area * band.exterior);
}

size_t estimatePeakBytes(const TriangleMesh& part, double voxelSize, const BandWidths& band,
                         double heldBytesPerBandVoxel) {
  const double area = part.area() / (voxelSize * voxelSize);  // voxel faces
  const double active = estimateBandVoxels(part, voxelSize, band);
  const double grids = active * kPeakBytesPerBandVoxel + meshBytes(area);
  const double mesh = active * (kMeshPhaseBytesPerBandVoxel + heldBytesPerBandVoxel) +
                      area * kTrianglesPerVoxelFace * kWrittenMeshBytesPerTriangle;
  return size_t(std::max(grids, mesh) + kProcessBytes);
}

size_t estimateMeshBytes(const TriangleMesh& mesh, double voxelSize) {
  return size_t(meshBytes(mesh.area() / (voxelSize * voxelSize)) + 64e6);
}

size_t estimateSectionBytes(const TriangleMesh& mesh, double voxelSize, double layerThickness) {
  if (!(layerThickness > 0) || !(voxelSize > 0)) return 0;
  double walls = 0;  // world units^2
  for (const auto& t : mesh.triangles) {
    const Vec3 n = cross(mesh.vertices[t[1]] - mesh.vertices[t[0]],
                         mesh.vertices[t[2]] - mesh.vertices[t[0]]);  // twice the area
    walls += 0.5 * std::sqrt(n.x * n.x + n.y * n.y);
  }
  return size_t(walls / (layerThickness * voxelSize) * kSectionPiecesPerVoxelLength *
                kSectionBytesPerPiece);
}

size_t estimateWidenedBytes(const openvdb::FloatGrid& toolpath, const BandWidths& band) {
  const double given = std::max(1.0, 2 * toolpath.background() / toolpath.voxelSize()[0]);
  return size_t(double(toolpath.activeVoxelCount()) * (band.exterior + band.interior) / given *
                kPeakBytesPerBandVoxel);
}

size_t estimateExtendedFieldBytes(const openvdb::FloatGrid& part) {
  return size_t(double(part.activeVoxelCount()) * kExtendedFieldBytesPerVoxel);
}

}  // namespace nuoffset
