#include "nuoffset/shape/calibration_table.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "nuoffset/detail/csv.h"
#include "nuoffset/detail/grid_cell.h"
#include "nuoffset/errors.h"
#include "nuoffset/shape/galvo_shape.h"

namespace nuoffset {

namespace {

constexpr size_t kMaxNodes = 1000000;  // a 1000 x 1000 grid; far beyond any measurement

}  // namespace

LocalShape shapeOfNode(const CalibrationNode& n) {
  const auto f = beamFrame(n.W);
  return LocalShape({f[0] * n.a, f[1] * n.b, f[2] * n.c});
}

CalibrationTable parseCalibrationTable(const std::string& text, const std::string& origin,
                                       Unit unit) {
  detail::CsvTable csv = detail::parseCsv(text, origin, kMaxNodes);
  const double scale = csv.unit ? unitScale(*csv.unit, unit) : 1.0;
  const bool vector = csv.has("wx") || csv.has("wy") || csv.has("wz");
  const bool angles = csv.has("tilt_deg") || csv.has("azimuth_deg");
  if (vector && angles)
    throw BadInput(origin + ": give the beam direction either as wx,wy,wz or as " +
                   "tilt_deg,azimuth_deg, not both");
  if (!vector && !angles)
    throw BadInput(origin + ": missing the beam direction: columns wx,wy,wz or " +
                   "tilt_deg,azimuth_deg");
  const std::vector<std::string> needed =
      vector ? std::vector<std::string>{"x", "y", "a", "b", "c", "wx", "wy", "wz"}
             : std::vector<std::string>{"x", "y", "a", "b", "c", "tilt_deg", "azimuth_deg"};
  csv.requireExactly(needed);
  if (csv.rows.empty()) throw BadInput(origin + ": the table has no rows");

  CalibrationTable t;
  t.origin = origin;
  std::map<std::pair<double, double>, size_t> rowAt;  // (x, y) -> row index
  std::vector<CalibrationNode> byRow(csv.rows.size());
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    const std::string where = origin + ": line " + std::to_string(csv.lines[r]) + ": ";
    CalibrationNode& n = byRow[r];
    n.a = csv.value(r, "a") * scale;
    n.b = csv.value(r, "b") * scale;
    n.c = csv.value(r, "c") * scale;
    for (const auto& [v, name] :
         {std::pair<double, const char*>{n.a, "a"}, std::pair<double, const char*>{n.b, "b"},
          std::pair<double, const char*>{n.c, "c"}})
      if (!(v > 0))
        throw BadInput(where + "'" + name + "' must be a positive length, got " +
                       detail::formatNumber(v));
    if (vector) {
      const Vec3 w{csv.value(r, "wx"), csv.value(r, "wy"), csv.value(r, "wz")};
      if (!(w.z > 0) || !(length(w) > 0) || !isFinite(w / length(w)))
        throw BadInput(where + "the beam axis (wx, wy, wz) must point up toward the " +
                       "mirror (wz > 0)");
      n.W = w / length(w);
    } else {
      const double tilt = csv.value(r, "tilt_deg"), az = csv.value(r, "azimuth_deg");
      if (!(tilt >= 0 && tilt < 90))
        throw BadInput(where + "'tilt_deg' must lie in [0, 90), got " + detail::formatNumber(tilt));
      const double th = tilt * M_PI / 180, ph = az * M_PI / 180;
      n.W = {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
    }
    const double x = csv.value(r, "x") * scale, y = csv.value(r, "y") * scale;
    if (!rowAt.emplace(std::make_pair(x, y), r).second)
      throw BadInput(where + "duplicate node (x " + detail::formatNumber(x) + ", y " +
                     detail::formatNumber(y) + "), first given on line " +
                     std::to_string(csv.lines[rowAt[{x, y}]]));
    t.xs.push_back(x);
    t.ys.push_back(y);
  }
  detail::gridAxes(t.xs, t.ys, origin);
  if (t.xs.size() * t.ys.size() != csv.rows.size()) {
    for (double y : t.ys)
      for (double x : t.xs)
        if (!rowAt.count({x, y}))
          throw BadInput(origin + ": the nodes do not form a full grid: node (x " +
                         detail::formatNumber(x) + ", y " + detail::formatNumber(y) +
                         ") is missing (" + std::to_string(t.xs.size()) + " distinct x times " +
                         std::to_string(t.ys.size()) + " distinct y, " +
                         std::to_string(csv.rows.size()) + " rows)");
  }
  t.nodes.resize(csv.rows.size());
  for (size_t j = 0; j < t.ys.size(); ++j)
    for (size_t i = 0; i < t.xs.size(); ++i)
      t.nodes[j * t.xs.size() + i] = byRow[rowAt.at({t.xs[i], t.ys[j]})];
  return t;
}

CalibrationTable readCalibrationTable(const std::string& path, Unit unit) {
  return parseCalibrationTable(detail::readTextFile(path, "calibration table"), path, unit);
}

std::string formatCalibrationTable(const CalibrationTable& t, Unit unit) {
  std::ostringstream os;
  os.precision(10);
  os << "# vdb_nuoffset calibration table: cure shapes on a grid over the platform\n"
     << "# unit: " << unitName(unit) << "\n"
     << "x,y,a,b,c,wx,wy,wz\n";
  for (size_t j = 0; j < t.ys.size(); ++j)
    for (size_t i = 0; i < t.xs.size(); ++i) {
      const CalibrationNode& n = t.node(i, j);
      os << t.xs[i] << ',' << t.ys[j] << ',' << n.a << ',' << n.b << ',' << n.c << ',' << n.W.x
         << ',' << n.W.y << ',' << n.W.z << '\n';
    }
  return os.str();
}

std::string formatCalibrationTable(const CureShape& model, const PlatformSize& platform,
                                   double spacing) {
  CalibrationTable t;
  t.xs = detail::platformNodes(platform.x, spacing);
  t.ys = detail::platformNodes(platform.y, spacing);
  for (double y : t.ys)
    for (double x : t.xs) {
      const LocalShape E = model.at({x, y, 0});
      const auto axes = E.semiAxes();
      if (!axes)
        throw BadInput("a calibration table holds ellipsoids; " + model.source() +
                       " is sampled (write its profiles instead)");
      const auto& A = *axes;
      CalibrationNode n;
      n.a = length(A[0]);
      n.b = length(A[1]);
      n.c = length(A[2]);
      n.W = A[2] / n.c;
      t.nodes.push_back(n);
    }
  return formatCalibrationTable(t, platform.unit);
}

TableShape::TableShape(CalibrationTable table) : table_(std::move(table)) {
  if (table_.xs.size() < 2 || table_.ys.size() < 2 ||
      table_.nodes.size() != table_.xs.size() * table_.ys.size())
    throw BadInput("calibration table '" + table_.origin + "' is not a full grid");
}

CalibrationNode TableShape::interpolate(const Vec3& v) const {
  const auto [i, s] = detail::cellOf(table_.xs, v.x);
  const auto [j, t] = detail::cellOf(table_.ys, v.y);
  const CalibrationNode &n00 = table_.node(i, j), &n10 = table_.node(i + 1, j),
                        &n01 = table_.node(i, j + 1), &n11 = table_.node(i + 1, j + 1);
  const double w00 = (1 - s) * (1 - t), w10 = s * (1 - t), w01 = (1 - s) * t, w11 = s * t;
  CalibrationNode n;
  n.a = w00 * n00.a + w10 * n10.a + w01 * n01.a + w11 * n11.a;
  n.b = w00 * n00.b + w10 * n10.b + w01 * n01.b + w11 * n11.b;
  n.c = w00 * n00.c + w10 * n10.c + w01 * n01.c + w11 * n11.c;
  n.W = normalize(n00.W * w00 + n10.W * w10 + n01.W * w01 + n11.W * w11);
  return n;
}

LocalShape TableShape::at(const Vec3& v) const {
  return shapeOfNode(interpolate(v));
}

double TableShape::beamAngle(const Vec3& v) const {
  const Vec3 W = interpolate(v).W;
  return std::atan2(std::hypot(W.x, W.y), W.z);
}

std::optional<PlatformRegion> TableShape::domain() const {
  return PlatformRegion{table_.xs.front(), table_.xs.back(), table_.ys.front(), table_.ys.back()};
}

}  // namespace nuoffset
