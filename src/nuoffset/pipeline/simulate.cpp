#include "nuoffset/pipeline/simulate.h"

#include <chrono>
#include <cmath>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/errors.h"
#include "nuoffset/memory.h"
#include "nuoffset/volume/dilate.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/renormalize.h"
#include "nuoffset/volume/samples_off_zero.h"
#include "nuoffset/volume/voxelize.h"

namespace nuoffset {

BandWidths toolpathBandFor(const CureShape& shape, const TriangleMesh& toolpath, double voxelSize,
                           double halfWidth) {
  const BandWidths part = partBandFor(shape, toolpath, voxelSize, halfWidth);
  return {part.interior, part.exterior};  // the shape reaches outward now
}

namespace {
/// The cure shape's extent (world units) at the centre of @a grid's active voxels.
double extentAtCentre(const CureShape& shape, const openvdb::FloatGrid& grid) {
  return shape
      .at(Vec3FromVdb(grid.transform().indexToWorld(grid.evalActiveVoxelBoundingBox().getCenter())))
      .extent();
}

/// The dilation of r.toolpathGrid and the optional mesh: the common tail of both entries.
void dilateAndMesh(SimulateResult& r, const CureShape& shape, const SimulateOptions& o) {
  detail::StageClock clock(r.timings);
  MorphologyOptions eo;
  eo.halfWidth = o.halfWidth;
  eo.interiorBand = r.toolpathBand.exterior;  // the side the reflected shape reaches into
  eo.progress = o.progress;
  openvdb::Vec3SGrid::Ptr normals;
  r.predictedGrid =
      o.layerThickness > 0
          ? dilateLayered(*r.toolpathGrid, shape, o.layerThickness, o.firstLayer, eo, &r.dilate)
          : dilateByCureShape(*r.toolpathGrid, shape, eo, &r.dilate,
                              o.sharpFeatures && o.extractMesh ? &normals : nullptr);
  clock.stop("dilate");

  if (o.extractMesh) {
    ExtractOptions xo;
    xo.adaptivity = o.adaptivity;
    xo.normals = normals.get();
    xo.untangle = o.untangle || normals != nullptr;
    xo.writtenScale = o.writtenScale;
    xo.projectionSteps = o.projectionSteps;
    xo.progress = o.progress;
    {
      // Thinner-than-voxel walls and slits would mesh as sheets a float apart (see
      // SamplesOffZero); the grid returned keeps the dilation's values.
      const SamplesOffZero offZero(*r.predictedGrid, kSampleFloorVoxels * r.voxelSize);
      r.predicted = extractSurface(*r.predictedGrid, xo);
    }
    clock.stop("mesh");
    if (r.predicted.triangles.empty())
      throw BadInput("the simulated part is empty: the toolpath cures nothing");
  }
}
}  // namespace

SimulateResult simulate(const TriangleMesh& toolpath, const CureShape& shape,
                        const SimulateOptions& o) {
  initializeOpenVdb();
  SimulateResult r;
  r.voxelSize = o.voxelSize;
  if (!(r.voxelSize > 0) || !std::isfinite(r.voxelSize))
    throw BadInput("simulation voxel size must be > 0");
  if (!(o.halfWidth >= 1.5)) throw BadInput("half-width must be at least 1.5 voxels");
  if (toolpath.triangles.empty()) throw BadInput("the toolpath is empty");
  shape.checkCovers(toolpath.bounds(), "simulate");
  r.toolpathBand = toolpathBandFor(shape, toolpath, r.voxelSize, o.halfWidth);
  r.estimatedPeakBytes =
      estimatePeakBytes(toolpath, r.voxelSize, r.toolpathBand, 0,
                        o.sharpFeatures && o.extractMesh ? kNormalsBytesPerBandVoxel : 0);
  checkMemoryBudget(r.estimatedPeakBytes, o.memoryBudget, r.voxelSize);

  detail::StageClock clock(r.timings);
  // Layered: voxel rows halfway between the drawn planes. Each wall is a sawtooth with the
  // layer period, discontinuous at the planes; rows on a plane would sit on the step itself.
  const double zOffset =
      o.layerThickness > 0 ? std::fmod(o.firstLayer + 0.5 * r.voxelSize, r.voxelSize) : 0.0;
  r.toolpathGrid = voxelizeMesh(toolpath, r.voxelSize, r.toolpathBand, o.progress, zOffset);
  r.toolpathGrid->setName("toolpath");
  clock.stop("voxelize");

  dilateAndMesh(r, shape, o);
  return r;
}

SimulateResult simulateLevelSet(const openvdb::FloatGrid& toolpath, const CureShape& shape,
                                const SimulateOptions& o) {
  initializeOpenVdb();
  if (o.layerThickness > 0)
    throw BadInput("layered simulation needs the toolpath mesh (layer planes between voxel rows)");
  SimulateResult r;
  r.voxelSize = toolpath.voxelSize()[0];
  detail::StageClock clock(r.timings);
  const double extent = extentAtCentre(shape, toolpath);
  r.toolpathBand = {std::ceil(extent / r.voxelSize) + o.halfWidth + 1.0, o.halfWidth + 1.0};
  r.estimatedPeakBytes = estimateWidenedBytes(toolpath, r.toolpathBand);
  checkMemoryBudget(r.estimatedPeakBytes, o.memoryBudget, r.voxelSize);
  r.toolpathGrid = widenExteriorBand(toolpath, r.toolpathBand.exterior);
  r.toolpathGrid->setName("toolpath");
  clock.stop("widen");
  dilateAndMesh(r, shape, o);
  return r;
}

SimulateResult simulateCompensation(CompensateResult& c, const CureShape& shape,
                                    const SimulateOptions& o) {
  initializeOpenVdb();
  if (!c.toolpathField || !c.part)
    throw BadInput("simulateCompensation needs the compensation's field (keepToolpathField)");
  if (o.layerThickness > 0)
    throw BadInput("layered simulation needs the toolpath mesh (layer planes between voxel rows)");
  SimulateResult r;
  r.voxelSize = c.voxelSize;
  detail::StageClock clock(r.timings);
  const double extent = extentAtCentre(shape, *c.part);
  r.toolpathBand = {std::ceil(extent / r.voxelSize) + c.halfWidth + 1.0, c.halfWidth};
  r.estimatedPeakBytes = estimateExtendedFieldBytes(*c.part);
  checkMemoryBudget(r.estimatedPeakBytes, o.memoryBudget, r.voxelSize);
  r.toolpathGrid = std::move(c.toolpathField);
  extendExteriorBand(*r.toolpathGrid, *c.part, shape, c.halfWidth, r.toolpathBand.exterior);
  r.toolpathGrid->setName("toolpath");
  clock.stop("extend");
  dilateAndMesh(r, shape, o);
  return r;
}

}  // namespace nuoffset
