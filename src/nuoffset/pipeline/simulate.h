/// @file simulate.h
/// @brief Forward cure simulation of a toolpath: the part the machine will build.
///
/// @code
///   auto shape = nuoffset::makeCureShape(machine, /*uniform=*/false);  // the true beam
///   nuoffset::SimulateOptions so;
///   so.voxelSize = 0.002;  // world units
///   nuoffset::SimulateResult p = nuoffset::simulate(toolpathMesh, *shape, so);
/// @endcode
#pragma once

#include <string>
#include <vector>

#include "nuoffset/mesh/triangle_mesh.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/progress.h"
#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/volume/level_set.h"
#include "nuoffset/volume/morphology.h"

namespace nuoffset {

/// Options of simulate(). Lengths in world units.
struct SimulateOptions {
  double voxelSize = 0;  ///< world units, > 0
  double halfWidth = 4;  ///< output band half-width, voxels
  /// 0 = continuous dilation; > 0 = only the planes z = firstLayer + k * layerThickness are
  /// drawn (world units), see dilateLayered.
  double layerThickness = 0;
  double firstLayer = 0;
  double adaptivity = 0;
  /// Place the predicted mesh's vertices on sharp edges and corners by the dilation's Hermite
  /// normals (continuous dilation only; the layered prediction has none).
  bool sharpFeatures = false;
  /// Untangle the predicted mesh (ExtractOptions::untangle; always done with sharpFeatures).
  bool untangle = true;
  /// The predicted part writer's scale from world units to the file's
  /// (ExtractOptions::writtenScale).
  double writtenScale = 1.0;
  int projectionSteps = 3;
  bool extractMesh = true;  ///< also mesh the prediction
  size_t memoryBudget = 0;  ///< bytes; 0 = 90% of the memory available now
  ProgressFn progress;      ///< stages: voxelize, dilate, mesh
};

/// Output of simulate().
struct SimulateResult {
  TriangleMesh predicted;                 ///< if extractMesh: watertight, outward, world units
  openvdb::FloatGrid::Ptr predictedGrid;  ///< level set "predicted" (zero set exact, not a
                                          ///< distance field away from faces)
  openvdb::FloatGrid::Ptr toolpathGrid;   ///< signed distance of the toolpath, wide exterior band
  double voxelSize = 0;
  BandWidths toolpathBand;  ///< voxels
  size_t estimatedPeakBytes = 0;
  MorphologyStats dilate;
  std::vector<StageTiming> timings;
};

/// Band widths (voxels) of a toolpath's level set for simulating it: the exterior reaches
/// the shape's extent plus the output band and one voxel.
BandWidths toolpathBandFor(const CureShape& shape, const TriangleMesh& toolpath, double voxelSize,
                           double halfWidth);

/// Simulate the cure of a closed, outward toolpath mesh (world units, platform coordinates)
/// with @a shape, the true cure-shape model. Throws BadInput, ResourceLimit, Cancelled.
SimulateResult simulate(const TriangleMesh& toolpath, const CureShape& shape,
                        const SimulateOptions& options);

/// The same from a level set of the toolpath (world units, negative inside; e.g. the
/// erosion's field, CompensateResult::toolpathField): its exterior band is widened by fast
/// sweeping instead of voxelizing a mesh, which is several times faster for fine toolpath
/// meshes. The voxel size is the grid's; layered mode needs the mesh entry point (the layer
/// planes must fall between voxel rows).
SimulateResult simulateLevelSet(const openvdb::FloatGrid& toolpath, const CureShape& shape,
                                const SimulateOptions& options);

/// The cheapest entry: straight from a compensation that kept its field and part grid
/// (CompensateOptions::keepToolpathField). The field gets its exterior band from the part's
/// level set (extendExteriorBand: a first-order estimate where the erosion settled, no fast
/// sweeping, no voxelization), and the dilation covers the part's band, so give the
/// compensation an extraExteriorBand of at least the expected prediction error (voxels) plus
/// one. The predicted zero set is exact; values beyond the erosion's half-width are bounds.
/// Consumes (moves) @a compensation.toolpathField; the voxel size is the compensation's.
SimulateResult simulateCompensation(CompensateResult& compensation, const CureShape& shape,
                                    const SimulateOptions& options);

}  // namespace nuoffset
