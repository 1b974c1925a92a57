#include "nuoffset/pipeline/compensate.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/errors.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/renormalize.h"
#include "nuoffset/volume/voxelize.h"

namespace nuoffset {

double voxelSizeForTolerance(double tolerance, const LocalShape& centre) {
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw BadInput("tolerance must be a positive length");
  double smallest;
  if (centre.isEllipsoid()) {
    const auto& a = centre.axes();
    smallest = std::min({length(a[0]), length(a[1]), length(a[2])});
  } else {  // sampled: the smallest reach along the axes (half-widths and depth)
    smallest = centre.depth();
    for (const Vec3& n : {Vec3{1, 0, 0}, Vec3{-1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, -1, 0}})
      smallest = std::min(smallest, centre.support(n));
  }
  return std::min(tolerance, smallest / 2);
}

BandWidths partBandFor(const CureShape& shape, const TriangleMesh& part, double voxelSize,
                       double halfWidth) {
  // The extent is the longest semi-axis, the same everywhere for the built-in models; sample
  // the part's corners to be safe for models whose size varies.
  const Box3 b = part.bounds();
  double extent = 0;
  for (int i = 0; i < 4; ++i) {
    const Vec3 p{i & 1 ? b.max.x : b.min.x, i & 2 ? b.max.y : b.min.y, b.min.z};
    extent = std::max(extent, shape.at(p).extent());
  }
  extent = std::max(extent, shape.at(b.center()).extent());
  return {halfWidth + 1.0, std::ceil(extent / voxelSize + halfWidth + 0.5)};
}

double erosionHalfWidth(double outputHalfWidth) {
  return std::min(outputHalfWidth, 2.0);
}

size_t estimatePeakBytes(const TriangleMesh& part, double voxelSize, const BandWidths& band) {
  const double area = part.area() / (voxelSize * voxelSize);  // voxel faces
  const double volume = std::fabs(part.signedVolume()) / std::pow(voxelSize, 3);
  // Active voxels: a shell of the band's thickness, but never more than the part's volume
  // plus its exterior shell (thin parts).
  const double active =
      std::min(area * (band.exterior + band.interior), volume + area * band.exterior);
  // Measured peak on this pipeline: about 24 bytes per active part voxel (meshToVolume's
  // index and mask grids, then part + toolpath grids side by side), plus the output mesh.
  const double meshBytes = area * 2.2 * (12 + 12 + 24);  // ~2 triangles per voxel face
  return size_t(active * 24.0 + meshBytes + 64e6);
}

size_t availableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  size_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? size_t(pages) * size_t(page) : size_t(8) << 30;
}

namespace {

std::string gib(size_t bytes) {
  std::ostringstream os;
  os.precision(3);
  os << double(bytes) / double(size_t(1) << 30) << " GiB";
  return os.str();
}
}  // namespace

void checkMemoryBudget(size_t estimate, size_t budget, double voxelSize) {
  if (!budget) budget = size_t(0.9 * double(availableMemoryBytes()));
  if (estimate <= budget) return;
  std::ostringstream os;
  os << "the job needs about " << gib(estimate) << " at voxel " << voxelSize
     << " but the memory budget is " << gib(budget)
     << "; use a larger --voxel (memory grows as 1/voxel^2) or raise --memory-budget";
  throw ResourceLimit(os.str());
}

CompensateResult compensate(const TriangleMesh& part, const CureShape& shape,
                            const CompensateOptions& o) {
  initializeOpenVdb();
  CompensateResult r;
  const Box3 box = part.bounds();
  shape.checkCovers(box, "compensate");
  r.voxelSize =
      o.voxelSize > 0 ? o.voxelSize : voxelSizeForTolerance(o.tolerance, shape.at(box.center()));
  if (!std::isfinite(r.voxelSize) || r.voxelSize <= 0) throw BadInput("voxel size must be > 0");
  if (!(o.halfWidth >= 1.5)) throw BadInput("half-width must be at least 1.5 voxels");
  if (!(o.extraExteriorBand >= 0) || !std::isfinite(o.extraExteriorBand))
    throw BadInput("extra exterior band must be >= 0 voxels");
  r.halfWidth = erosionHalfWidth(o.halfWidth);
  r.partBand = partBandFor(shape, part, r.voxelSize, r.halfWidth);
  r.partBand.exterior += std::ceil(o.extraExteriorBand);
  r.estimatedPeakBytes = estimatePeakBytes(part, r.voxelSize, r.partBand);
  checkMemoryBudget(r.estimatedPeakBytes, o.memoryBudget, r.voxelSize);

  detail::StageClock clock(r.timings);
  openvdb::FloatGrid::Ptr partGrid = voxelizeMesh(part, r.voxelSize, r.partBand, o.progress);
  r.partActiveVoxels = partGrid->activeVoxelCount();
  clock.stop("voxelize");

  ErodeOptions eo;
  eo.halfWidth = r.halfWidth;
  eo.interiorBand = r.partBand.interior;
  eo.progress = o.progress;
  openvdb::FloatGrid::Ptr eroded = erodeByCureShape(*partGrid, shape, eo, &r.erode);
  clock.stop("erode");

  // The mesher and the vertex projection only use zero crossings along voxel edges and
  // f / |grad f|, both unchanged by a smooth positive rescaling of phi_H, and phi_H is
  // 1-Lipschitz, so the eroded field is meshed as it is. Renormalization (a true distance
  // field) is done only for the grids handed out.
  ExtractOptions xo;
  xo.adaptivity = o.adaptivity;
  xo.projectionSteps = o.projectionSteps;
  xo.progress = o.progress;
  r.toolpath = extractSurface(*eroded, xo);
  r.toolpathActiveVoxels = eroded->activeVoxelCount();
  clock.stop("mesh");

  if (o.keepGrids) {
    r.toolpathGrid = renormalizeLevelSet(*eroded, o.halfWidth, o.progress);
    r.toolpathGrid->setName("toolpath");
    if (o.keepToolpathField) r.toolpathField = eroded;
    eroded.reset();
    clock.stop("renormalize");
    // Where the part's band has central differences: the erosion's half-width.
    r.compensation = compensationField(*partGrid, shape, r.halfWidth);
    clock.stop("compensation");
  }
  if (o.keepToolpathField && !r.toolpathField) r.toolpathField = eroded;
  r.part = partGrid;
  return r;
}

}  // namespace nuoffset
