#include "nuoffset/job/job_file.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"

namespace nuoffset {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr size_t kMaxParts = 10000;

/// JSON access that names the job file and the JSON path in every message.
class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {
    base_ = fs::path(origin_).parent_path();
  }
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw BadInput(origin_ + ": " + (path.empty() ? "" : path + ": ") + what);
  }
  void keys(const json& o, const std::string& path, const std::set<std::string>& allowed) const {
    if (!o.is_object()) fail(path, "must be a JSON object");
    for (auto it = o.begin(); it != o.end(); ++it)
      if (!allowed.count(it.key())) {
        std::string list;
        for (const auto& k : allowed) list += (list.empty() ? "" : ", ") + k;
        fail(join(path, it.key()), "unknown key (expected one of: " + list + ")");
      }
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  double number(const json& o, const std::string& path, const char* key) const {
    const json& v = o.at(key);
    if (!v.is_number()) fail(join(path, key), "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(join(path, key), "must be finite");
    return d;
  }
  double positive(const json& o, const std::string& path, const char* key) const {
    const double d = number(o, path, key);
    if (!(d > 0)) fail(join(path, key), "must be > 0, got " + detail::formatNumber(d));
    return d;
  }
  std::string text(const json& o, const std::string& path, const char* key) const {
    const json& v = o.at(key);
    if (!v.is_string() || v.get<std::string>().empty())
      fail(join(path, key), "must be a non-empty string");
    return v.get<std::string>();
  }
  bool flag(const json& o, const std::string& path, const char* key) const {
    if (!o.at(key).is_boolean()) fail(join(path, key), "must be true or false");
    return o.at(key).get<bool>();
  }
  Unit unit(const json& o, const std::string& path, const char* key) const {
    const std::string t = text(o, path, key);
    try {
      return parseUnit(t);
    } catch (const BadInput& e) {
      fail(join(path, key), e.what());
    }
  }
  std::string resolve(const std::string& file) const {
    const fs::path p(file);
    return (p.is_relative() && !base_.empty() ? base_ / p : p).lexically_normal().string();
  }
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
  fs::path base_;
};

/// A built-in profile by name, or a profile file relative to the job's folder; errors at
/// @a jsonPath.
MachineProfile loadNamedMachine(const Reader& r, const std::string& name,
                                const std::string& jsonPath) {
  const bool file = name.find('/') != std::string::npos || fs::path(name).extension() == ".json";
  try {
    return loadMachineProfile(file ? r.resolve(name) : name);
  } catch (const BadInput& e) {
    r.fail(jsonPath, e.what());
  }
}

MachineProfile readMachine(const Reader& r, const json& m) {
  const std::string path = "machine";
  if (m.is_string()) return loadNamedMachine(r, m.get<std::string>(), path);
  if (!m.is_object()) r.fail(path, "must be a profile name, a profile file or an object");
  if (!m.contains("profile")) {  // a whole profile inline
    // Messages read "JOB: machine: ...", and a relative table resolves against JOB's folder.
    return parseMachineProfile(m.dump(), r.origin() + ": machine");
  }
  r.keys(m, path,
         {"profile", "mirror_height", "beam_radius", "cure_depth", "refraction_index",
          "layer_thickness", "calibration_table", "sampled_profiles"});
  MachineProfile p = loadNamedMachine(r, r.text(m, path, "profile"), "machine.profile");
  ProfileOverrides o;
  if (m.contains("mirror_height")) o.mirrorHeight = r.positive(m, path, "mirror_height");
  if (m.contains("beam_radius")) o.beamRadius = r.positive(m, path, "beam_radius");
  if (m.contains("cure_depth")) o.cureDepth = r.positive(m, path, "cure_depth");
  if (m.contains("refraction_index")) o.refractionIndex = r.number(m, path, "refraction_index");
  if (m.contains("layer_thickness")) p.layerThickness = r.positive(m, path, "layer_thickness");
  if (m.contains("calibration_table"))
    o.calibrationTable = r.resolve(r.text(m, path, "calibration_table"));
  if (m.contains("sampled_profiles"))
    o.sampledProfiles = r.resolve(r.text(m, path, "sampled_profiles"));
  try {
    p = applyOverrides(p, o);
  } catch (const BadInput& e) {
    r.fail(path, e.what());
  }
  for (const auto& [file, key] : {std::pair{&p.calibrationTable, "calibration_table"},
                                  std::pair{&p.sampledProfiles, "sampled_profiles"}}) {
    std::error_code ec;
    if (!file->empty() && !fs::is_regular_file(*file, ec))
      r.fail(Reader::join(path, key), "'" + *file + "' does not exist");
  }
  return p;
}

bool safeName(const std::string& n) {
  if (n.empty() || n.size() > 128 || n == "." || n == "..") return false;
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      return false;
  return true;
}

}  // namespace

JobSpec parseJob(const std::string& text, const std::string& origin) {
  const Reader r(origin);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    r.fail("", std::string("not valid JSON: ") + e.what());
  }
  r.keys(j, "",
         {"machine", "output", "units", "voxel", "tolerance", "adaptivity", "max_deviation",
          "sharp_features", "vdb", "mesh_format", "layers", "parts"});
  JobSpec s;
  s.origin = origin;
  if (!j.contains("machine")) r.fail("", "missing 'machine' (a profile name, file or object)");
  s.machine = readMachine(r, j.at("machine"));
  if (!j.contains("output")) r.fail("", "missing 'output' (the folder for every output)");
  s.outputDir = r.resolve(r.text(j, "", "output"));
  {
    std::error_code ec;
    const fs::path out(s.outputDir);
    if (fs::exists(out, ec) && !fs::is_directory(out, ec))
      r.fail("output", "'" + s.outputDir + "' exists and is not a folder");
    const fs::path parent = out.parent_path();
    if (!fs::exists(out, ec) && !parent.empty() && !fs::is_directory(parent, ec))
      r.fail("output", "the parent folder of '" + s.outputDir + "' does not exist");
  }
  if (j.contains("units")) s.unit = r.unit(j, "", "units");
  if (j.contains("voxel")) s.voxel = r.positive(j, "", "voxel");
  if (j.contains("tolerance")) s.tolerance = r.positive(j, "", "tolerance");
  if (s.voxel > 0 && s.tolerance > 0) r.fail("tolerance", "give either 'voxel' or 'tolerance'");
  if (j.contains("adaptivity")) {
    s.adaptivity = r.number(j, "", "adaptivity");
    if (!(*s.adaptivity >= 0 && *s.adaptivity <= 1)) r.fail("adaptivity", "must lie in [0, 1]");
  }
  if (j.contains("max_deviation")) {
    s.maxDeviation = r.positive(j, "", "max_deviation");
    if (s.adaptivity) r.fail("max_deviation", "give either 'max_deviation' or 'adaptivity'");
  }
  if (j.contains("sharp_features")) s.sharpFeatures = r.flag(j, "", "sharp_features");
  if (j.contains("vdb")) s.vdb = r.flag(j, "", "vdb");
  if (j.contains("mesh_format")) {
    s.meshFormat = r.text(j, "", "mesh_format");
    if (s.meshFormat != "stl" && s.meshFormat != "3mf")
      r.fail("mesh_format", "must be \"stl\" or \"3mf\"");
  }
  if (j.contains("layers")) {
    const json& L = j.at("layers");
    r.keys(L, "layers", {"file", "thickness", "first_layer", "simplify", "format", "hatch"});
    JobLayers l;
    if (!L.contains("file")) r.fail("layers", "missing 'file' (the .cli to write)");
    l.file = L.at("file").is_string() ? r.text(L, "layers", "file") : "";
    if (l.file.empty()) r.fail("layers.file", "must be a non-empty string");
    l.thickness =
        L.contains("thickness") ? r.positive(L, "layers", "thickness") : s.machine.layerThickness;
    if (L.contains("first_layer")) l.firstLayer = r.number(L, "layers", "first_layer");
    if (L.contains("simplify")) {
      l.simplify = r.number(L, "layers", "simplify");
      if (l.simplify < 0) r.fail("layers.simplify", "must be >= 0");
    }
    if (L.contains("format")) {
      l.format = r.text(L, "layers", "format");
      if (l.format != "ascii" && l.format != "binary" && l.format != "slc")
        r.fail("layers.format", "must be \"ascii\", \"binary\" or \"slc\"");
    }
    if (L.contains("hatch")) {
      const json& H = L.at("hatch");
      r.keys(H, "layers.hatch", {"spacing", "angle", "rotation", "borders", "border_spacing"});
      HatchOptions h;
      if (!H.contains("spacing")) r.fail("layers.hatch", "missing 'spacing'");
      h.spacing = r.positive(H, "layers.hatch", "spacing");
      if (H.contains("angle")) h.angleDegrees = r.number(H, "layers.hatch", "angle");
      if (H.contains("rotation")) h.rotationDegrees = r.number(H, "layers.hatch", "rotation");
      if (H.contains("borders")) {
        const double n = r.number(H, "layers.hatch", "borders");
        if (!(n >= 0 && n <= 1000) || n != std::floor(n))
          r.fail("layers.hatch.borders", "must be a whole number in [0, 1000]");
        h.borders = int(n);
      }
      if (H.contains("border_spacing"))
        h.borderSpacing = r.positive(H, "layers.hatch", "border_spacing");
      if (l.format == "slc" || fs::path(l.file).extension() == ".slc")
        r.fail("layers.hatch", "SLC files carry boundaries only; write hatches to a .cli file");
      l.hatch = h;
    }
    s.layers = l;
  }
  if (!j.contains("parts")) r.fail("", "missing 'parts' (a list of parts)");
  const json& parts = j.at("parts");
  if (!parts.is_array() || parts.empty()) r.fail("parts", "must be a non-empty list of parts");
  if (parts.size() > kMaxParts)
    r.fail("parts", "more than " + std::to_string(kMaxParts) + " parts");
  std::map<std::string, int> stemCount;
  for (const json& p : parts)
    if (p.is_object() && p.contains("file") && p.at("file").is_string() && !p.contains("name"))
      ++stemCount[fs::path(p.at("file").get<std::string>()).stem().string()];
  std::map<std::string, std::string> nameUsedBy;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string path = "parts[" + std::to_string(i) + "]";
    const json& p = parts[i];
    r.keys(p, path, {"file", "name", "at", "rotate", "lift", "units", "voxel", "tolerance"});
    JobPart part;
    part.jsonPath = path;
    if (!p.contains("file")) r.fail(path, "missing 'file'");
    part.file = r.resolve(r.text(p, path, "file"));
    std::error_code ec;
    if (!fs::is_regular_file(part.file, ec))
      r.fail(path + ".file", "'" + part.file + "' does not exist or is not a file");
    const std::string stem = fs::path(part.file).stem().string();
    if (p.contains("name")) {
      part.name = r.text(p, path, "name");
      if (!safeName(part.name))
        r.fail(path + ".name", "'" + part.name +
                                   "' must be 1-128 letters, digits, '_', '-' or '.' (it names "
                                   "the output files)");
    } else {
      part.name = stemCount[stem] > 1 ? stem + "_" + std::to_string(i + 1) : stem;
      if (!safeName(part.name)) part.name = "part_" + std::to_string(i + 1);
    }
    if (!nameUsedBy.emplace(part.name, path).second)
      r.fail(path + ".name", "'" + part.name + "' is already used by " + nameUsedBy[part.name]);
    if (p.contains("at")) {
      const json& at = p.at("at");
      if (!at.is_array() || at.size() != 2 || !at[0].is_number() || !at[1].is_number())
        r.fail(path + ".at", "must be [x, y] (numbers, profile unit)");
      const double x = at[0].get<double>(), y = at[1].get<double>();
      if (!std::isfinite(x) || !std::isfinite(y)) r.fail(path + ".at", "must be finite");
      part.placement.at = std::array<double, 2>{x, y};
    }
    if (p.contains("rotate")) part.placement.rotateDegrees = r.number(p, path, "rotate");
    if (p.contains("lift")) {
      if (!part.placement.at) r.fail(path + ".lift", "needs 'at' (lift is above the platform)");
      part.placement.lift = r.number(p, path, "lift");
      if (part.placement.lift < 0) r.fail(path + ".lift", "must be >= 0");
    }
    if (p.contains("units")) part.unit = r.unit(p, path, "units");
    if (p.contains("voxel")) part.voxel = r.positive(p, path, "voxel");
    if (p.contains("tolerance")) part.tolerance = r.positive(p, path, "tolerance");
    if (part.voxel > 0 && part.tolerance > 0)
      r.fail(path + ".tolerance", "give either 'voxel' or 'tolerance'");
    s.parts.push_back(std::move(part));
  }
  return s;
}

std::string JobSpec::layersPath() const {
  if (!layers) return "";
  const fs::path f(layers->file);
  return (f.is_relative() ? fs::path(outputDir) / f : f).lexically_normal().string();
}

JobSpec readJob(const std::string& path) {
  return parseJob(detail::readTextFile(path, "job file"), path);
}

void checkPartsApart(const JobSpec& job, const std::vector<Box3>& b) {
  for (size_t i = 0; i < b.size(); ++i)
    for (size_t k = i + 1; k < b.size(); ++k) {
      const double x0 = std::max(b[i].min.x, b[k].min.x), x1 = std::min(b[i].max.x, b[k].max.x);
      const double y0 = std::max(b[i].min.y, b[k].min.y), y1 = std::min(b[i].max.y, b[k].max.y);
      if (x0 < x1 && y0 < y1) {
        std::ostringstream os;
        os << job.origin << ": " << job.parts[k].jsonPath << " ('" << job.parts[k].name
           << "') overlaps " << job.parts[i].jsonPath << " ('" << job.parts[i].name
           << "') in XY: their bounding boxes share x " << x0 << " to " << x1 << ", y " << y0
           << " to " << y1 << " (" << unitName(job.machine.unit) << ")";
        throw BadInput(os.str());
      }
    }
}

}  // namespace nuoffset
