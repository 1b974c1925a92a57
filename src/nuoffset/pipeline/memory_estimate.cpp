#include "nuoffset/pipeline/memory_estimate.h"

#include <algorithm>
#include <cmath>

namespace nuoffset {

namespace {

/// The toolpath mesh for @a area voxel faces: about two triangles per face, with vertices.
double meshBytes(double area) {
  return area * 2.2 * (12 + 12 + 24);
}

}  // namespace

size_t estimatePeakBytes(const TriangleMesh& part, double voxelSize, const BandWidths& band) {
  const double area = part.area() / (voxelSize * voxelSize);  // voxel faces
  const double volume = std::fabs(part.signedVolume()) / std::pow(voxelSize, 3);
  // Active voxels: a shell of the band's thickness, but never more than the part's volume
  // plus its exterior shell (thin parts).
  const double active =
      std::min(area * (band.exterior + band.interior), volume + area * band.exterior);
  return size_t(active * kPeakBytesPerBandVoxel + meshBytes(area) + 64e6);
}

size_t estimateMeshBytes(const TriangleMesh& mesh, double voxelSize) {
  return size_t(meshBytes(mesh.area() / (voxelSize * voxelSize)) + 64e6);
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
