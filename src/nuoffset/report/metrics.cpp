#include "nuoffset/report/metrics.h"

#include <openvdb/tools/Interpolation.h>

#include <algorithm>
#include <cmath>

namespace nuoffset {

AngleRange beamAngleRange(const TriangleMesh& part, const CureShape& shape) {
  AngleRange r{HUGE_VAL, 0};
  auto visit = [&](const Vec3& p) {
    const double a = shape.beamAngle(p) * 180 / M_PI;
    r.minDegrees = std::min(r.minDegrees, a);
    r.maxDegrees = std::max(r.maxDegrees, a);
  };
  for (const auto& v : part.vertices) visit(v);
  const Box3 b = part.bounds();
  visit({std::clamp(0.0, b.min.x, b.max.x), std::clamp(0.0, b.min.y, b.max.y), b.min.z});
  if (part.vertices.empty()) r.minDegrees = 0;
  return r;
}

OffsetStats measureOffsets(const TriangleMesh& toolpath, const openvdb::FloatGrid& part) {
  OffsetStats s;
  addOffsets(s, toolpath, part);
  finishOffsets(s);
  return s;
}

void finishOffsets(OffsetStats& s) {
  s.upFacing.finish();
  s.downFacing.finish();
  s.walls.finish();
}

void addOffsets(OffsetStats& s, const TriangleMesh& toolpath, const openvdb::FloatGrid& part) {
  // The sampler keeps a reference to the accessor: it must outlive the sampler (a temporary
  // here was a use after scope, found by AddressSanitizer).
  const openvdb::FloatGrid::ConstAccessor accessor = part.getConstAccessor();
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler>
      sampler(accessor, part.transform());
  for (const auto& t : toolpath.triangles) {
    const Vec3 a = toolpath.vertices[t[0]], b = toolpath.vertices[t[1]],
               c = toolpath.vertices[t[2]];
    const Vec3 n2 = cross(b - a, c - a);
    const double area = 0.5 * length(n2);
    if (!(area > 0)) continue;
    const Vec3 centroid = (a + b + c) / 3.0;
    const double offset = -double(sampler.wsSample(toVdb(centroid)));
    const double nz = n2.z / (2 * area);
    (nz < -0.5 ? s.downFacing : nz > 0.5 ? s.upFacing : s.walls).add(offset, area);
  }
}

}  // namespace nuoffset
