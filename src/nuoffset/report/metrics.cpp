#include "nuoffset/report/metrics.h"

#include <algorithm>
#include <cmath>

namespace nuoffset {

void RangeStats::add(double v, double w) {
  if (count == 0) min = max = v;
  min = std::min(min, v);
  max = std::max(max, v);
  sum_ += v * w;
  area += w;
  ++count;
}

void RangeStats::finish() {
  mean = area > 0 ? sum_ / area : 0;
}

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

}  // namespace nuoffset
