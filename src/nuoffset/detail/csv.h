/// @file csv.h
/// @brief Internal: the numeric CSV reader shared by the calibration-table and sampled-profile
/// formats (header line of column names, `#` comments, optional `# unit:` line).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "nuoffset/units.h"

namespace nuoffset::detail {

struct CsvTable {
  std::string origin;
  std::optional<Unit> unit;          ///< from a `# unit: in|mm` comment line
  std::vector<std::string> columns;  ///< header names, lower case, trimmed
  std::map<std::string, size_t> index;
  std::vector<std::vector<double>> rows;  ///< every field a finite number
  std::vector<size_t> lines;              ///< 1-based line number of each row

  bool has(const std::string& name) const { return index.count(name) > 0; }
  double value(size_t row, const std::string& name) const { return rows[row][index.at(name)]; }
  /// BadInput unless the header names exactly @a names (any order), naming the first
  /// missing or unknown column.
  void requireExactly(const std::vector<std::string>& names) const;
};

/// Parse @a text; BadInput (naming @a origin and the line) on a bad header, a row with the
/// wrong field count, a field that is not a finite number, or more than @a maxRows rows.
CsvTable parseCsv(const std::string& text, const std::string& origin, size_t maxRows);

/// The whole file at @a path; BadInput naming it (as "@a what 'path'") if it is not a
/// regular file, cannot be read or exceeds 256 MiB.
std::string readTextFile(const std::string& path, const std::string& what);

/// A number in the shortest round-trip-ish form for messages (%g).
std::string formatNumber(double v);

}  // namespace nuoffset::detail
