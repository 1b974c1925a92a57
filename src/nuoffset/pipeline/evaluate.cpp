#include "nuoffset/pipeline/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/errors.h"
#include "nuoffset/pipeline/simulate.h"
#include "nuoffset/volume/probe.h"

namespace nuoffset {

const char* surfaceGroupName(SurfaceGroup g) {
  switch (g) {
    case SurfaceGroup::UpFacing:
      return "up_facing";
    case SurfaceGroup::DownFacing:
      return "down_facing";
    case SurfaceGroup::Walls:
      return "walls";
    case SurfaceGroup::Holes:
      return "holes";
  }
  return "?";
}

namespace {

const char* directionOf(const Vec3& n) {
  static const char* names[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  const double c10 = std::cos(10 * M_PI / 180);
  for (int a = 0; a < 3; ++a) {
    if (n[a] > c10) return names[2 * a];
    if (n[a] < -c10) return names[2 * a + 1];
  }
  return nullptr;
}

GroupedStats group(const EvaluateResult& r, const std::vector<double>& values) {
  GroupedStats g;
  for (size_t i = 0; i < values.size(); ++i) {
    const SurfacePoint& s = r.samples[i];
    if (r.sampleInEdgeZone[i]) {
      g.edgeZone.add(values[i], s.area);
      continue;
    }
    g.faces.add(values[i], s.area);
    g.groups[surfaceGroupName(r.sampleGroup[i])].add(values[i], s.area);
    if (const char* d = directionOf(s.normal)) g.directions[d].add(values[i], s.area);
  }
  g.faces.finish();
  g.edgeZone.finish();
  for (auto& [k, v] : g.groups) v.finish();
  for (auto& [k, v] : g.directions) v.finish();
  return g;
}

/// Voxels to add to the part's exterior band so that the predictions, which may reach beyond
/// the part by the uniform shape's error, stay inside the dilation's domain: the largest
/// error over a 3 x 3 grid of the part's XY bounds, times 1.5, plus a voxel.
double predictionRoom(const TriangleMesh& part, const CureShape& trueShape,
                      const CureShape& uniformShape, const CompensateOptions& co) {
  const Box3 b = part.bounds();
  double worst = 0;
  for (int i = 0; i < 9; ++i)
    worst = std::max(worst, largestUniformError(trueShape, uniformShape,
                                                b.min.x + (b.max.x - b.min.x) * (i % 3) / 2,
                                                b.min.y + (b.max.y - b.min.y) * (i / 3) / 2));
  return std::ceil(1.5 * worst / resolvedVoxelSize(co, trueShape, b)) + 1;
}

/// Samples of the target's surface every @a spacing (world units), each marked as in the
/// edge zone or not and grouped by its normal; walls whose outward ray meets the part again
/// (in the level set @a target) are inner walls.
void sampleTarget(EvaluateResult& r, const TriangleMesh& part, const openvdb::FloatGrid& target,
                  double spacing, size_t maxSamples) {
  const double dx = r.voxelSize;
  r.samples = sampleSurface(part, spacing, maxSamples);
  if (r.samples.empty()) throw BadInput("the part has no surface to sample");
  const std::vector<double> edgeDist = distanceToConvexEdges(part, r.samples, r.edgeZoneWidth);
  r.sampleInEdgeZone.resize(r.samples.size());
  for (size_t i = 0; i < r.samples.size(); ++i)
    r.sampleInEdgeZone[i] = edgeDist[i] < r.edgeZoneWidth;
  std::vector<int> triangleIsHole(part.triangles.size(), -1);
  const Box3 box = part.bounds();
  const double diag = length(box.max - box.min);
  r.sampleGroup.resize(r.samples.size());
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const SurfacePoint& s = r.samples[i];
    if (s.normal.z > 0.5) {
      r.sampleGroup[i] = SurfaceGroup::UpFacing;
    } else if (s.normal.z < -0.5) {
      r.sampleGroup[i] = SurfaceGroup::DownFacing;
    } else {
      int& hole = triangleIsHole[s.triangle];
      if (hole < 0) {
        const auto& t = part.triangles[s.triangle];
        const Vec3 c = (part.vertices[t[0]] + part.vertices[t[1]] + part.vertices[t[2]]) / 3.0;
        const Vec3 d = normalize(Vec3{s.normal.x, s.normal.y, 0});
        hole = rayEntersInside(target, c, d, 2 * dx, diag) ? 1 : 0;
      }
      r.sampleGroup[i] = hole ? SurfaceGroup::Holes : SurfaceGroup::Walls;
    }
  }
}

/// Simulate compensation @a c with the true shape and measure, at every sample along the
/// target's normal, the predicted surface's deviation (+ = beyond the target) and the
/// toolpath's offset (+ = inside the target), world units.
ModelOutcome simulateAndMeasure(CompensateResult& c, const std::string& model,
                                const EvaluateResult& r, const CureShape& trueShape,
                                const openvdb::FloatGrid& target, const SimulateOptions& so,
                                double reach, bool keepDeviationGrid) {
  const double dx = r.voxelSize;
  std::vector<Vec3> points, normals;
  points.reserve(r.samples.size());
  for (const SurfacePoint& s : r.samples) {
    points.push_back(s.position);
    normals.push_back(s.normal);
  }
  ModelOutcome m;
  m.model = model;
  SimulateResult sim = simulateCompensation(c, trueShape, so);
  m.toolpath = std::move(c.toolpath);
  m.sampleDeviation = zeroCrossingsAlong(*sim.predictedGrid, points, normals, so.halfWidth * dx);
  for (size_t i = 0; i < points.size(); ++i)
    if (std::isnan(m.sampleDeviation[i]))
      ++(r.sampleInEdgeZone[i] ? m.unresolvedEdgeZone : m.unresolved);
  m.deviation = group(r, m.sampleDeviation);
  std::vector<double> off = zeroCrossingsAlong(*sim.toolpathGrid, points, normals, reach);
  for (double& v : off) v = -v;
  m.offset = group(r, off);
  if (keepDeviationGrid) {
    m.deviationGrid = fieldDifference(target, *sim.predictedGrid, 3 * dx);
    m.deviationGrid->setName("deviation_" + model);
  }
  m.toolpathVolume = m.toolpath.signedVolume();
  return m;
}

}  // namespace

EvaluateResult evaluate(const TriangleMesh& part, const CureShape& trueShape,
                        const CureShape& uniformShape, const EvaluateOptions& o) {
  EvaluateResult r;
  detail::StageClock clock(r.timings);
  r.partVolume = part.signedVolume();

  // Both compensations on one lattice; the target's level set comes with the first.
  CompensateOptions co = o.compensate;
  co.keepGrids = false;
  co.keepToolpathField = true;  // simulated straight from the erosion's field
  co.extraExteriorBand = predictionRoom(part, trueShape, uniformShape, co);
  CompensateResult uni = compensate(part, uniformShape, co);
  clock.stop("compensate uniform");
  r.voxelSize = uni.voxelSize;
  co.voxelSize = r.voxelSize;
  CompensateResult loc = compensate(part, trueShape, co);
  clock.stop("compensate " + trueShape.name());
  const openvdb::FloatGrid& target = *uni.part;

  const double dx = r.voxelSize;
  const Vec3 centre = part.bounds().center();
  r.edgeZoneWidth = o.edgeZone > 0 ? o.edgeZone : trueShape.at(centre).extent() + 2 * dx;
  sampleTarget(r, part, target, o.sampleSpacing > 0 ? o.sampleSpacing : dx, o.maxSamples);
  clock.stop("sample");

  SimulateOptions so;
  so.voxelSize = dx;
  so.memoryBudget = co.memoryBudget;
  so.progress = co.progress;
  so.extractMesh = false;
  so.halfWidth = 6;  // resolves the corner rounding within the edge zone at common voxels
  const double reach = trueShape.at(centre).extent() + 4 * dx;
  r.uniform =
      simulateAndMeasure(uni, "uniform", r, trueShape, target, so, reach, o.keepDeviationGrids);
  clock.stop("simulate uniform");
  r.compensated = simulateAndMeasure(loc, trueShape.name(), r, trueShape, target, so, reach,
                                     o.keepDeviationGrids);
  clock.stop("simulate " + trueShape.name());
  return r;
}

}  // namespace nuoffset
