#include "nuoffset/weighted_stats.h"

#include <algorithm>
#include <cmath>

namespace nuoffset {

void WeightedStats::add(double v, double w) {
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

void WeightedStats::merge(const WeightedStats& o) {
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

void WeightedStats::finish() {
  if (area > 0) {
    mean = sum_ / area;
    rms = std::sqrt(sum2_ / area);
  }
}

}  // namespace nuoffset
