/// @file evaluation_report.h
/// @brief The JSON report of an evaluate run: per part and over all parts, the deviation of
/// the predicted part from the target for uniform and location-dependent compensation.
#pragma once

#include <string>
#include <vector>

#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/pipeline/evaluate.h"

namespace nuoffset {

/// One evaluated part. Lengths in the machine profile's unit.
struct EvaluatedPart {
  std::string input;
  std::string meshUnit;
  double rotateDegrees = 0;
  bool placed = false;
  double atX = 0, atY = 0;
  Box3 bounds;  ///< placed part
  EvaluateResult result;
  double platformUniformError = 0;  ///< largestUniformError at the part's XY centre
};

/// Everything an evaluate report states.
struct EvaluationReport {
  std::string toolVersion;
  MachineProfile machine;
  std::string model;  ///< the true model's name
  double voxelSize = 0;
  std::vector<EvaluatedPart> parts;
  std::string png, vdb;  ///< outputs, "" if none
  double totalSeconds = 0;
  size_t peakRssBytes = 0;
};

/// Serialize as JSON text. The top-level "uniform" and "compensated" objects hold the
/// figures over all parts ("faces", "groups", "directions", "edge_zone"); "parts" repeats
/// them per part, with a "summary" of the offsets of the bottom and the left and right walls.
std::string toJson(const EvaluationReport& r);

/// Write the report atomically to @a path. Throws IoError.
void writeReport(const EvaluationReport& r, const std::string& path);

}  // namespace nuoffset
