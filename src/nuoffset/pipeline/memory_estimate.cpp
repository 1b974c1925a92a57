#include "nuoffset/pipeline/memory_estimate.h"

#include <algorithm>
#include <cmath>

namespace nuoffset {

namespace {

/// Triangles of the toolpath's mesh per voxel face its surface crosses: the mesher makes one
/// quad (two triangles) per crossed voxel edge. Measured 2.0 on plate_holes (105.8 M at
/// 0.002 in); the margin covers the erosion's rounder edges.
constexpr double kTrianglesPerCrossedFace = 2.15;

/// Voxel faces (grid faces, @a voxelSize world units square) that @a part's surface crosses:
/// each triangle's area projected on the three axis planes, |n_x| + |n_y| + |n_z| times its
/// area (1 on an axis-aligned face, 1.5 on average over a sphere, up to sqrt 3).
double crossedVoxelFaces(const TriangleMesh& part, double voxelSize) {
  double projected = 0;  // world units^2
  for (const auto& t : part.triangles) {
    const Vec3 n = cross(part.vertices[t[1]] - part.vertices[t[0]],
                         part.vertices[t[2]] - part.vertices[t[0]]);  // twice the area
    projected += 0.5 * (std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z));
  }
  return projected / (voxelSize * voxelSize);
}

/// Triangles of the toolpath mesh of @a part at @a voxelSize (world units).
double estimateTriangles(const TriangleMesh& part, double voxelSize) {
  return crossedVoxelFaces(part, voxelSize) * kTrianglesPerCrossedFace;
}

/// The toolpath mesh of @a triangles triangles, with vertices (about half as many).
double meshBytes(double triangles) {
  return triangles * (12 + 12 + 24);
}

}  // namespace

double estimateBandVoxels(const TriangleMesh& part, double voxelSize, const BandWidths& band) {
  const double area = part.area() / (voxelSize * voxelSize);  // voxel faces
  const double volume = std::fabs(part.signedVolume()) / std::pow(voxelSize, 3);
  return std::min(area * (band.exterior + band.interior), volume + area * band.exterior);
}

size_t estimatePeakBytes(const TriangleMesh& part, double voxelSize, const BandWidths& band,
                         double heldBytesPerBandVoxel, double bothStagesBytesPerBandVoxel) {
  const double triangles = estimateTriangles(part, voxelSize);
  const double active = estimateBandVoxels(part, voxelSize, band);
  const double grids =
      active * (kPeakBytesPerBandVoxel + bothStagesBytesPerBandVoxel) + meshBytes(triangles);
  const double mesh =
      active * (kMeshPhaseBytesPerBandVoxel + heldBytesPerBandVoxel + bothStagesBytesPerBandVoxel) +
      triangles * kWrittenMeshBytesPerTriangle;
  return size_t(std::max(grids, mesh) + kProcessBytes);
}

size_t estimateMeshBytes(const TriangleMesh& mesh, double voxelSize) {
  return size_t(meshBytes(estimateTriangles(mesh, voxelSize)) + 64e6);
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
