#include "nuoffset/shape/sampled_profiles.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "nuoffset/detail/csv.h"
#include "nuoffset/detail/grid_cell.h"
#include "nuoffset/errors.h"

namespace nuoffset {

namespace {
constexpr size_t kMaxRows = 2000000;
constexpr size_t kMinPerNode = 4, kMaxPerNode = 10000;
}  // namespace

SampledProfiles parseSampledProfiles(const std::string& text, const std::string& origin,
                                     Unit unit) {
  detail::CsvTable csv = detail::parseCsv(text, origin, kMaxRows);
  const double scale = csv.unit ? unitScale(*csv.unit, unit) : 1.0;
  csv.requireExactly({"x", "y", "px", "py", "pz"});
  if (csv.rows.empty()) throw BadInput(origin + ": no samples");
  std::map<std::pair<double, double>, std::vector<Vec3>> byNode;
  std::map<std::pair<double, double>, size_t> firstLine;
  double largest = 0;
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    const Vec3 p{csv.value(r, "px") * scale, csv.value(r, "py") * scale,
                 csv.value(r, "pz") * scale};
    largest = std::max(largest, length(p));
    const std::pair<double, double> node{csv.value(r, "x") * scale, csv.value(r, "y") * scale};
    auto& set = byNode[node];
    firstLine.emplace(node, csv.lines[r]);
    if (set.size() >= kMaxPerNode)
      throw BadInput(origin + ": line " + std::to_string(csv.lines[r]) + ": more than " +
                     std::to_string(kMaxPerNode) + " samples at node (x " +
                     detail::formatNumber(node.first) + ", y " + detail::formatNumber(node.second) +
                     ")");
    set.push_back(p);
  }
  SampledProfiles s;
  s.origin = origin;
  for (const auto& [node, set] : byNode) {
    s.xs.push_back(node.first);
    s.ys.push_back(node.second);
  }
  detail::gridAxes(s.xs, s.ys, origin);
  auto sets = std::make_shared<SampleSets>(s.xs.size() * s.ys.size());
  // Samples above the drawn surface beyond rounding are refused: the resin cures below it.
  const double above = 1e-9 * std::max(largest, 1e-300);
  for (size_t j = 0; j < s.ys.size(); ++j)
    for (size_t i = 0; i < s.xs.size(); ++i) {
      const auto it = byNode.find({s.xs[i], s.ys[j]});
      const std::string node =
          "node (x " + detail::formatNumber(s.xs[i]) + ", y " + detail::formatNumber(s.ys[j]) + ")";
      if (it == byNode.end())
        throw BadInput(origin + ": the nodes do not form a full grid: " + node + " is missing");
      std::vector<Vec3>& set = (*sets)[j * s.xs.size() + i];
      set = it->second;
      const std::string where = origin + ": " + node + " (first sample on line " +
                                std::to_string(firstLine.at(it->first)) + "): ";
      if (set.size() < kMinPerNode)
        throw BadInput(where + "needs at least " + std::to_string(kMinPerNode) + " samples, got " +
                       std::to_string(set.size()));
      double deepest = 0, widest = 0;
      for (Vec3& p : set) {
        if (p.z > above)
          throw BadInput(where + "sample (" + detail::formatNumber(p.x) + ", " +
                         detail::formatNumber(p.y) + ", " + detail::formatNumber(p.z) +
                         ") lies above the drawn surface (pz must be <= 0)");
        p.z = std::min(p.z, 0.0);
        deepest = std::max(deepest, -p.z);
        widest = std::max(widest, std::hypot(p.x, p.y));
      }
      if (!(deepest > 0) || !(widest > 0))
        throw BadInput(where +
                       "the samples span no volume (all at the surface or on the "
                       "vertical line)");
    }
  s.sets = std::move(sets);
  return s;
}

SampledProfiles readSampledProfiles(const std::string& path, Unit unit) {
  return parseSampledProfiles(detail::readTextFile(path, "sampled profiles"), path, unit);
}

std::string formatSampledProfiles(const CureShape& model, const PlatformSize& platform,
                                  double spacing, int rings, int perRing) {
  if (rings < 1 || perRing < 3 || rings * perRing > 10000)
    throw BadInput("profile sampling: rings >= 1, points per ring >= 3, at most 10000 points");
  std::ostringstream os;
  os.precision(10);
  os << "# vdb_nuoffset sampled cure profiles: boundary points per platform node\n"
     << "# unit: " << unitName(platform.unit) << "\n"
     << "x,y,px,py,pz\n";
  const std::vector<double> xs = detail::platformNodes(platform.x, spacing),
                            ys = detail::platformNodes(platform.y, spacing);
  for (double y : ys)
    for (double x : xs)
      for (const Vec3& p : model.at({x, y, 0}).boundarySamples(rings, perRing))
        os << x << ',' << y << ',' << p.x << ',' << p.y << ',' << std::min(p.z, 0.0) << '\n';
  return os.str();
}

SampledShape::SampledShape(SampledProfiles profiles) : p_(std::move(profiles)) {
  if (!p_.sets || p_.xs.size() < 2 || p_.ys.size() < 2 ||
      p_.sets->size() != p_.xs.size() * p_.ys.size())
    throw BadInput("sampled profiles '" + p_.origin + "' are not a full grid");
}

LocalShape SampledShape::at(const Vec3& v) const {
  const auto [i, s] = detail::cellOf(p_.xs, v.x);
  const auto [j, t] = detail::cellOf(p_.ys, v.y);
  const size_t nx = p_.xs.size();
  const uint32_t n00 = uint32_t(j * nx + i);
  const std::array<uint32_t, 4> all{n00, n00 + 1, uint32_t(n00 + nx), uint32_t(n00 + nx + 1)};
  const std::array<double, 4> w{(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t};
  std::array<uint32_t, 4> nodes{};
  std::array<double, 4> weights{};
  int count = 0;
  for (int k = 0; k < 4; ++k)
    if (w[k] > 0) nodes[count] = all[k], weights[count] = w[k], ++count;
  return LocalShape::sampled(p_.sets, nodes, weights, count);
}

double SampledShape::beamAngle(const Vec3& v) const {
  // The bullet's long axis: the direction to each node's farthest sample, weighted.
  const auto [i, s] = detail::cellOf(p_.xs, v.x);
  const auto [j, t] = detail::cellOf(p_.ys, v.y);
  const size_t nx = p_.xs.size();
  const size_t nodes[4] = {j * nx + i, j * nx + i + 1, (j + 1) * nx + i, (j + 1) * nx + i + 1};
  const double w[4] = {(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t};
  Vec3 axis{};
  for (int k = 0; k < 4; ++k) {
    const Vec3* far = nullptr;
    for (const Vec3& p : (*p_.sets)[nodes[k]])
      if (!far || dot(p, p) > dot(*far, *far)) far = &p;
    axis -= *far * (w[k] / length(*far));
  }
  return std::atan2(std::hypot(axis.x, axis.y), axis.z);
}

std::optional<PlatformRegion> SampledShape::domain() const {
  return PlatformRegion{p_.xs.front(), p_.xs.back(), p_.ys.front(), p_.ys.back()};
}

}  // namespace nuoffset
