#include "nuoffset/machine/machine_profile.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"
#include "nuoffset/shape/calibration_table.h"
#include "nuoffset/shape/sampled_profiles.h"

#ifndef NUOFFSET_ASSETS_DIR
#define NUOFFSET_ASSETS_DIR "assets"
#endif

namespace nuoffset {

namespace fs = std::filesystem;

std::string assetsDirectory() {
  if (const char* env = std::getenv("NUOFFSET_ASSETS")) return env;
  return NUOFFSET_ASSETS_DIR;
}

void MachineProfile::validate() const {
  auto positive = [&](double v, const char* field) {
    if (!std::isfinite(v) || v <= 0) {
      std::ostringstream os;
      os << "machine profile '" << name << "': " << field
         << " must be a positive finite length, got " << v;
      throw BadInput(os.str());
    }
  };
  positive(mirrorHeight, "mirror_height (the mirror must be above the platform)");
  positive(beamRadius, "beam_radius");
  positive(cureDepth, "cure_depth");
  positive(layerThickness, "layer_thickness");
  positive(platformX, "platform.x");
  positive(platformY, "platform.y");
  if (!std::isfinite(refractionIndex) || refractionIndex < 1.0)
    throw BadInput("machine profile '" + name + "': refraction_index must be >= 1");
  if (!calibrationTable.empty() && !sampledProfiles.empty())
    throw BadInput("machine profile '" + name +
                   "': give either a calibration table or sampled profiles, not both");
  if ((!calibrationTable.empty() || !sampledProfiles.empty()) && refractionIndex != 1.0)
    throw BadInput("machine profile '" + name +
                   "': refraction applies to the analytic galvo model only; measured shapes "
                   "(a calibration table or sampled profiles) are already in the resin");
}

MachineProfile parseMachineProfile(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw BadInput(origin + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw BadInput(origin + ": a machine profile must be a JSON object");
  static const std::set<std::string> known{
      "name",        "description",       "units",           "mirror_height",
      "beam_radius", "cure_depth",        "layer_thickness", "refraction_index",
      "platform",    "calibration_table", "sampled_profiles"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.count(it.key())) throw BadInput(origin + ": unknown key '" + it.key() + "'");
  auto num = [&](const nlohmann::json& o, const char* key, const std::string& path) -> double {
    if (!o.contains(key)) throw BadInput(origin + ": missing '" + path + "'");
    if (!o.at(key).is_number()) throw BadInput(origin + ": '" + path + "' must be a number");
    return o.at(key).get<double>();
  };
  MachineProfile p;
  try {
    p.name = j.value("name", fs::path(origin).stem().string());
    p.description = j.value("description", "");
    if (!j.contains("units")) throw BadInput(origin + ": missing 'units' (\"in\" or \"mm\")");
    p.unit = parseUnit(j.at("units").get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw BadInput(origin + ": " + e.what());
  } catch (const BadInput& e) {
    throw BadInput(origin + ": " + e.what());
  }
  p.mirrorHeight = num(j, "mirror_height", "mirror_height");
  p.beamRadius = num(j, "beam_radius", "beam_radius");
  p.cureDepth = num(j, "cure_depth", "cure_depth");
  p.layerThickness = j.contains("layer_thickness") ? num(j, "layer_thickness", "layer_thickness")
                                                   : p.cureDepth / 3;
  p.refractionIndex =
      j.contains("refraction_index") ? num(j, "refraction_index", "refraction_index") : 1.0;
  for (auto [key, field] :
       {std::pair<const char*, std::string*>{"calibration_table", &p.calibrationTable},
        std::pair<const char*, std::string*>{"sampled_profiles", &p.sampledProfiles}}) {
    if (!j.contains(key)) continue;
    if (!j.at(key).is_string() || j.at(key).get<std::string>().empty())
      throw BadInput(origin + ": '" + key + "' must be a file name");
    fs::path file(j.at(key).get<std::string>());
    if (file.is_relative() && fs::exists(fs::path(origin).parent_path()))
      file = fs::path(origin).parent_path() / file;
    *field = file.string();
  }
  if (!j.contains("platform") || !j.at("platform").is_object())
    throw BadInput(origin + ": missing 'platform' object with 'x' and 'y'");
  p.platformX = num(j.at("platform"), "x", "platform.x");
  p.platformY = num(j.at("platform"), "y", "platform.y");
  try {
    p.validate();
  } catch (const BadInput& e) {
    throw BadInput(origin + ": " + e.what());
  }
  return p;
}

MachineProfile loadMachineProfile(const std::string& nameOrPath) {
  fs::path path(nameOrPath);
  const bool looksLikePath =
      nameOrPath.find('/') != std::string::npos || path.extension() == ".json" || fs::exists(path);
  if (!looksLikePath) {
    path = fs::path(assetsDirectory()) / "machines" / (nameOrPath + ".json");
    if (!fs::exists(path)) {
      std::string names;
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(fs::path(assetsDirectory()) / "machines", ec))
        if (e.path().extension() == ".json") names += " " + e.path().stem().string();
      throw BadInput("unknown machine '" + nameOrPath + "' (built-in:" + names + ")");
    }
  }
  return parseMachineProfile(detail::readTextFile(path.string(), "machine profile"), path.string());
}

MachineProfile applyOverrides(MachineProfile p, const ProfileOverrides& o) {
  if (o.mirrorHeight) p.mirrorHeight = *o.mirrorHeight;
  if (o.beamRadius) p.beamRadius = *o.beamRadius;
  if (o.cureDepth) p.cureDepth = *o.cureDepth;
  if (o.refractionIndex) p.refractionIndex = *o.refractionIndex;
  if (o.calibrationTable) p.calibrationTable = *o.calibrationTable;
  if (o.sampledProfiles) p.sampledProfiles = *o.sampledProfiles;
  p.validate();
  return p;
}

std::unique_ptr<CureShape> makeCureShape(const MachineProfile& p, bool uniform) {
  std::unique_ptr<CureShape> measured;
  if (!p.calibrationTable.empty())
    measured = std::make_unique<TableShape>(readCalibrationTable(p.calibrationTable, p.unit));
  if (!p.sampledProfiles.empty())
    measured = std::make_unique<SampledShape>(readSampledProfiles(p.sampledProfiles, p.unit));
  if (measured) {
    if (uniform) return std::make_unique<UniformShape>(measured->at({0, 0, 0}));
    return measured;
  }
  if (uniform) return std::make_unique<UniformShape>(p.bullet());
  return std::make_unique<GalvoShape>(p.bullet(), p.mirrorHeight, p.refractionIndex);
}

}  // namespace nuoffset
