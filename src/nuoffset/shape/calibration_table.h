/// @file calibration_table.h
/// @brief Measured cure shapes on a grid over the platform, interpolated bilinearly.
///
/// File format (CSV, one header line naming the columns, `#` comments, blank lines ignored):
/// @code
///   # unit: in                      (optional; default: the machine profile's unit)
///   x,y,a,b,c,wx,wy,wz              (or x,y,a,b,c,tilt_deg,azimuth_deg)
///   -15,-12.5,0.005,0.005,0.015,0.4053,0.3377,0.8496
/// @endcode
/// - x, y: the grid node on the platform (platform coordinates, centre = origin);
/// - a, b, c: the bullet's semi-axes along U, V and the beam axis W (lengths, > 0);
/// - wx, wy, wz: the beam axis W pointing up toward the mirror (normalized on reading,
///   wz > 0), or tilt_deg (angle from vertical, [0, 90)) and azimuth_deg (direction of W's
///   horizontal part, counter-clockwise from +x).
/// The nodes must form a full rectangular grid (every x with every y, once each; spacing
/// may vary). Between nodes a, b, c and W are interpolated bilinearly (W renormalized).
#pragma once

#include <string>
#include <vector>

#include "nuoffset/shape/cure_shape.h"
#include "nuoffset/units.h"

namespace nuoffset {

/// One grid node of a calibration table (world units, platform coordinates).
struct CalibrationNode {
  double a = 0, b = 0, c = 0;  ///< semi-axes along U, V, W (world units, > 0)
  Vec3 W{0, 0, 1};             ///< unit beam axis, pointing up (W.z > 0)
};

/// A rectangular grid of measured cure shapes.
struct CalibrationTable {
  std::string origin;                  ///< file name, for messages and reports
  std::vector<double> xs;              ///< increasing node x (world units)
  std::vector<double> ys;              ///< increasing node y (world units)
  std::vector<CalibrationNode> nodes;  ///< nodes[j * xs.size() + i] at (xs[i], ys[j])
  const CalibrationNode& node(size_t i, size_t j) const { return nodes[j * xs.size() + i]; }
};

/// Parse a table; lengths are converted from the file's unit (its `# unit:` line, default
/// @a unit) to @a unit. Throws BadInput naming @a origin, the line and the problem.
CalibrationTable parseCalibrationTable(const std::string& text, const std::string& origin,
                                       Unit unit);
/// Read and parse a table file (BadInput if it cannot be read).
CalibrationTable readCalibrationTable(const std::string& path, Unit unit);

/// Sample @a model (E_v = a clipped ellipsoid with semi-axes a U, b V, c W) at nodes every
/// @a spacing (world units) over @a platform, edges included, and format it
/// as a table (x,y,a,b,c,wx,wy,wz, 10 significant digits, with a `# unit:` line).
std::string formatCalibrationTable(const CureShape& model, const PlatformSize& platform,
                                   double spacing);
/// Format @a table as CSV (x,y,a,b,c,wx,wy,wz), @a unit named in the `# unit:` line.
std::string formatCalibrationTable(const CalibrationTable& table, Unit unit);

/// The cure-shape model of a calibration table: E_v is the clipped ellipsoid of the bilinear
/// interpolation of the four surrounding nodes. Points outside the table's rectangle are
/// refused by checkCovers() (compensate, simulate and evaluate call it for every part);
/// at() itself clamps them to the rectangle's edge, for the few band voxels just beyond a
/// part that touches it.
class TableShape final : public CureShape {
 public:
  explicit TableShape(CalibrationTable table);

  std::string name() const override { return "table"; }
  std::string source() const override { return "calibration table '" + table_.origin + "'"; }
  LocalShape at(const Vec3& v) const override;
  double beamAngle(const Vec3& v) const override;
  std::optional<PlatformRegion> domain() const override;

  /// The interpolated node at @a v (clamped to the rectangle).
  CalibrationNode interpolate(const Vec3& v) const;
  const CalibrationTable& table() const { return table_; }

 private:
  CalibrationTable table_;
};

/// The clipped ellipsoid of a node: semi-axes a U, b V, c W with (U, V, W) = beamFrame(W).
LocalShape shapeOfNode(const CalibrationNode& node);

}  // namespace nuoffset
