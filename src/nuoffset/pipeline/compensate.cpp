#include "nuoffset/pipeline/compensate.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/errors.h"
#include "nuoffset/memory.h"
#include "nuoffset/pipeline/compensate_tiles.h"
#include "nuoffset/volume/compensation_field.h"
#include "nuoffset/volume/erode.h"
#include "nuoffset/volume/extract.h"
#include "nuoffset/volume/renormalize.h"
#include "nuoffset/volume/voxelize.h"

namespace nuoffset {

double voxelSizeForTolerance(double tolerance, const LocalShape& centre) {
  if (!(tolerance > 0) || !std::isfinite(tolerance))
    throw BadInput("tolerance must be a positive length");
  return std::min(tolerance, centre.smallestReach() / 2);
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

double resolvedVoxelSize(const CompensateOptions& o, const CureShape& shape, const Box3& bounds) {
  return o.voxelSize > 0 ? o.voxelSize
                         : voxelSizeForTolerance(o.tolerance, shape.at(bounds.center()));
}

void resolveMeshBound(const CompensateOptions& o, double voxelSize, double& maxDeviation,
                      double& adaptivity) {
  if (o.adaptivity) {
    if (!(*o.adaptivity >= 0 && *o.adaptivity <= 1))
      throw BadInput("adaptivity must lie in [0, 1]");
    maxDeviation = 0;
    adaptivity = *o.adaptivity;
    return;
  }
  if (!std::isfinite(o.maxDeviation) || o.maxDeviation < 0)
    throw BadInput("max deviation must be a positive length");
  maxDeviation = o.maxDeviation;
  adaptivity = maxDeviation > 0 ? adaptivityForDeviation(maxDeviation / voxelSize) : 0;
}

namespace {

/// Bytes per part band voxel of the grids a whole-part run hands back besides the part's
/// level set (held while its mesh is written): the renormalized toolpath grid (a thinner
/// band) and the compensation field for .vdb output, the eroded field (on the part's leaves)
/// for layers.
double heldBytesPerBandVoxel(const CompensateOptions& o) {
  return (o.keepGrids ? kRenormalizedBytesPerBandVoxel + kFieldBytesPerBandVoxel : 0) +
         (o.keepToolpathField ? kFieldBytesPerBandVoxel : 0);
}

/// The pieces a tiled run's TiledSlicer holds (CompensateOptions::layersByTile), for the
/// toolpath and, with layersWithReference, the part.
size_t tiledSectionBytes(const TriangleMesh& part, double voxelSize, const CompensateOptions& o) {
  if (!(o.layersByTile > 0)) return 0;
  return estimateSectionBytes(part, voxelSize, o.layersByTile) * (o.layersWithReference ? 2 : 1);
}

/// compensate()'s checks and resolved figures before any grid: voxel, bands, the estimate
/// and, when it tiles, the plan.
struct Resolved {
  double voxelSize = 0, halfWidth = 0;
  BandWidths partBand;
  size_t estimatedPeakBytes = 0;
  std::optional<TilePlan> tiles;
};

Resolved resolve(const TriangleMesh& part, const CureShape& shape, const CompensateOptions& o) {
  Resolved r;
  const Box3 box = part.bounds();
  shape.checkCovers(box, "compensate");
  r.voxelSize = resolvedVoxelSize(o, shape, box);
  if (!std::isfinite(r.voxelSize) || r.voxelSize <= 0) throw BadInput("voxel size must be > 0");
  if (!(o.halfWidth >= 1.5)) throw BadInput("half-width must be at least 1.5 voxels");
  if (!(o.extraExteriorBand >= 0) || !std::isfinite(o.extraExteriorBand))
    throw BadInput("extra exterior band must be >= 0 voxels");
  if (!(o.tileSize >= 0) || !std::isfinite(o.tileSize))
    throw BadInput("tile size must be a positive length");
  r.halfWidth = erosionHalfWidth(o.halfWidth);
  r.partBand = partBandFor(shape, part, r.voxelSize, r.halfWidth);
  r.partBand.exterior += std::ceil(o.extraExteriorBand);
  const double normals = o.sharpFeatures ? kNormalsBytesPerBandVoxel : 0;
  r.estimatedPeakBytes =
      estimatePeakBytes(part, r.voxelSize, r.partBand, heldBytesPerBandVoxel(o), normals);
  if (o.tileSize > 0 ||
      (o.tileWhenNeeded && r.estimatedPeakBytes > memoryBudgetOrDefault(o.memoryBudget))) {
    // The erosion reads the part within its reach: the interior band (partBandFor).
    r.tiles = planTiles(part, r.voxelSize, r.partBand, r.partBand.interior, o.memoryBudget,
                        o.tileSize, assembledBytesPerVoxel(o), o.streamToolpath,
                        tiledSectionBytes(part, r.voxelSize, o), normals);
    r.estimatedPeakBytes = r.tiles->estimatedPeakBytes;
  }
  return r;
}

}  // namespace

size_t estimateCompensateBytes(const TriangleMesh& part, const CureShape& shape,
                               const CompensateOptions& options) {
  return resolve(part, shape, options).estimatedPeakBytes;
}

CompensateResult compensate(const TriangleMesh& part, const CureShape& shape,
                            const CompensateOptions& o) {
  initializeOpenVdb();
  CompensateResult r;
  const Resolved plan = resolve(part, shape, o);
  r.voxelSize = plan.voxelSize;
  r.halfWidth = plan.halfWidth;
  r.partBand = plan.partBand;
  r.estimatedPeakBytes = plan.estimatedPeakBytes;
  if (plan.tiles) {
    resolveMeshBound(o, r.voxelSize, r.maxDeviation, r.adaptivity);
    compensateInTiles(part, shape, o, *plan.tiles, r);
    return r;
  }
  checkMemoryBudget(r.estimatedPeakBytes, o.memoryBudget, r.voxelSize);

  detail::StageClock clock(r.timings);
  openvdb::FloatGrid::Ptr partGrid = voxelizeMesh(part, r.voxelSize, r.partBand, o.progress);
  r.partActiveVoxels = partGrid->activeVoxelCount();
  clock.stop("voxelize");

  MorphologyOptions eo;
  eo.halfWidth = r.halfWidth;
  eo.interiorBand = r.partBand.interior;
  eo.progress = o.progress;
  openvdb::Vec3SGrid::Ptr normals;
  openvdb::FloatGrid::Ptr eroded =
      erodeByCureShape(*partGrid, shape, eo, &r.erode, o.sharpFeatures ? &normals : nullptr);
  clock.stop("erode");

  // The mesher and the vertex projection only use zero crossings along voxel edges and
  // f / |grad f|, both unchanged by a smooth positive rescaling of phi_H, and phi_H is
  // 1-Lipschitz, so the eroded field is meshed as it is. Renormalization (a true distance
  // field) is done only for the grids handed out.
  ExtractOptions xo;
  resolveMeshBound(o, r.voxelSize, r.maxDeviation, r.adaptivity);
  xo.adaptivity = r.adaptivity;
  xo.maxDeviation = r.maxDeviation;
  xo.normals = normals.get();
  xo.untangle = untanglesToolpath(o, r.maxDeviation);
  xo.writtenScale = o.writtenScale;
  xo.projectionSteps = o.projectionSteps;
  xo.simplify = o.simplify;
  xo.progress = o.progress;
  r.toolpath = extractSurface(*eroded, xo, &r.mesh);
  r.toolpathActiveVoxels = eroded->activeVoxelCount();
  r.deviation = r.mesh.deviation;
  clock.stop("mesh");
  if (o.measureDeviation && !r.deviation) {
    r.deviation = measureMeshDeviation(r.toolpath, *eroded, normals.get());
    clock.stop("measure");
  }
  normals.reset();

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
