#include "nuoffset/pipeline/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "nuoffset/detail/stage_clock.h"
#include "nuoffset/errors.h"
#include "nuoffset/pipeline/simulate.h"
#include "nuoffset/volume/probe.h"

namespace nuoffset {

void DeviationStats::add(double v, double w) {
  if (!std::isfinite(v)) return;
  if (count == 0) min = max = v;
  ++count;
  area += w;
  sum_ += v * w;
  sum2_ += v * v * w;
  min = std::min(min, v);
  max = std::max(max, v);
  maxAbs = std::max(maxAbs, std::fabs(v));
}

void DeviationStats::merge(const DeviationStats& o) {
  if (o.count == 0) return;
  if (count == 0) min = o.min, max = o.max;
  count += o.count;
  area += o.area;
  sum_ += o.sum_;
  sum2_ += o.sum2_;
  min = std::min(min, o.min);
  max = std::max(max, o.max);
  maxAbs = std::max(maxAbs, o.maxAbs);
}

void DeviationStats::finish() {
  if (area > 0) {
    mean = sum_ / area;
    rms = std::sqrt(sum2_ / area);
  }
}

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

}  // namespace

EvaluateResult evaluate(const TriangleMesh& part, const CureShape& trueShape,
                        const CureShape& uniformShape, const EvaluateOptions& o) {
  EvaluateResult r;
  detail::StageClock clock(r.timings);
  r.partVolume = part.signedVolume();

  CompensateOptions co = o.compensate;
  co.keepGrids = false;
  co.keepToolpathField = true;  // simulated straight from the erosion's field
  // The predictions may reach beyond the part by the uniform error: room for them in the
  // part's exterior band (the dilation's domain), plus a voxel.
  {
    const Box3 b = part.bounds();
    double worst = 0;
    for (int i = 0; i < 9; ++i)
      worst = std::max(worst, largestUniformError(trueShape, uniformShape,
                                                  b.min.x + (b.max.x - b.min.x) * (i % 3) / 2,
                                                  b.min.y + (b.max.y - b.min.y) * (i / 3) / 2));
    const double dxGuess = co.voxelSize > 0
                               ? co.voxelSize
                               : voxelSizeForTolerance(co.tolerance, trueShape.at(b.center()));
    co.extraExteriorBand = std::ceil(1.5 * worst / dxGuess) + 1;
  }
  // The target's level set comes with the first compensation (same lattice for both).
  CompensateResult uni = compensate(part, uniformShape, co);
  clock.stop("compensate uniform");
  r.voxelSize = uni.voxelSize;
  co.voxelSize = r.voxelSize;
  CompensateResult loc = compensate(part, trueShape, co);
  clock.stop("compensate " + trueShape.name());
  const openvdb::FloatGrid& target = *uni.part;

  const double dx = r.voxelSize;
  r.edgeZoneWidth =
      o.edgeZone > 0 ? o.edgeZone : trueShape.at(part.bounds().center()).extent() + 2 * dx;
  r.samples = sampleSurface(part, o.sampleSpacing > 0 ? o.sampleSpacing : dx, o.maxSamples);
  if (r.samples.empty()) throw BadInput("the part has no surface to sample");
  const std::vector<double> edgeDist = distanceToConvexEdges(part, r.samples, r.edgeZoneWidth);
  r.sampleInEdgeZone.resize(r.samples.size());
  for (size_t i = 0; i < r.samples.size(); ++i)
    r.sampleInEdgeZone[i] = edgeDist[i] < r.edgeZoneWidth;
  // Groups: by normal, and walls whose outward ray meets the part again are inner walls.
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
  clock.stop("sample");

  std::vector<Vec3> points, normals, inward;
  points.reserve(r.samples.size());
  for (const SurfacePoint& s : r.samples) {
    points.push_back(s.position);
    normals.push_back(s.normal);
  }
  SimulateOptions so;
  so.voxelSize = dx;
  so.memoryBudget = co.memoryBudget;
  so.progress = co.progress;
  so.extractMesh = false;
  so.halfWidth = 6;  // resolves the corner rounding within the edge zone at common voxels
  const double reach = trueShape.at(box.center()).extent() + 4 * dx;
  auto outcome = [&](CompensateResult& c, const std::string& model) {
    ModelOutcome m;
    m.model = model;
    SimulateResult sim = simulateCompensation(c, trueShape, so);
    m.toolpath = std::move(c.toolpath);
    // Deviation: the predicted surface along the target's normal (+ = beyond the target).
    m.sampleDeviation = zeroCrossingsAlong(*sim.predictedGrid, points, normals, so.halfWidth * dx);
    for (size_t i = 0; i < points.size(); ++i)
      if (std::isnan(m.sampleDeviation[i]))
        ++(r.sampleInEdgeZone[i] ? m.unresolvedEdgeZone : m.unresolved);
    m.deviation = group(r, m.sampleDeviation);
    // Offset: how far inside the target the toolpath surface lies.
    std::vector<double> off = zeroCrossingsAlong(*sim.toolpathGrid, points, normals, reach);
    for (double& v : off) v = -v;
    m.offset = group(r, off);
    if (o.keepDeviationGrids) {
      m.deviationGrid = fieldDifference(target, *sim.predictedGrid, 3 * dx);
      m.deviationGrid->setName("deviation_" + model);
    }
    m.toolpathVolume = m.toolpath.signedVolume();
    return m;
  };
  r.uniform = outcome(uni, "uniform");
  clock.stop("simulate uniform");
  r.compensated = outcome(loc, trueShape.name());
  clock.stop("simulate " + trueShape.name());
  return r;
}

}  // namespace nuoffset
