#include "cli_common.h"

#include <tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "nuoffset/errors.h"
#include "nuoffset/mesh/read_mesh.h"

namespace cli {

void MachineFlags::add(CLI::App& app) {
  app.add_option("--machine", machine, "Machine profile: built-in name or JSON file")
      ->capture_default_str();
  app.add_option("--mirror-height", overrides.mirrorHeight,
                 "Override the mirror height L above the platform (profile unit)");
  app.add_option("--beam-radius", overrides.beamRadius,
                 "Override the beam radius a (profile unit)");
  app.add_option("--cure-depth", overrides.cureDepth, "Override the cure depth c (profile unit)");
  app.add_option("--refraction-index", overrides.refractionIndex,
                 "Resin refraction index for Snell refraction at the surface (default 1: none)");
  app.add_option("--calibration-table", overrides.calibrationTable,
                 "Measured cure shapes on a grid over the platform (CSV, see README), instead "
                 "of the analytic galvo model");
  app.add_option("--sampled-profiles", overrides.sampledProfiles,
                 "Measured cure-profile boundary samples per grid location (CSV, see README), "
                 "instead of the analytic galvo model");
}

nuoffset::MachineProfile MachineFlags::load() const {
  return nuoffset::applyOverrides(nuoffset::loadMachineProfile(machine), overrides);
}

void PlacementFlags::add(CLI::App& app, bool perPart) {
  app.add_option("--units", units, "Unit of the mesh file: mm or in (default: the profile's unit)")
      ->check(CLI::IsMember({"mm", "in"}));
  // One value per occurrence (allow_extra_args false), every occurrence kept.
  app.add_option("--at", at,
                 perPart ? "X,Y (profile unit) for each part in order: XY bounding-box centre "
                           "there, lowest point at z = 0. Repeat once per part"
                         : "Move the part's XY bounding-box centre to X,Y (profile unit) and its "
                           "lowest point to z = 0")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--rotate", rotate,
                 perPart ? "Rotation about z, degrees (first): once for all parts, or A,B,... "
                           "one per part"
                         : "Rotate the part about z by DEG degrees (first)")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--lift", lift, "With --at: raise the part's lowest point to this height");
}

namespace {

/// The numbers of a comma-separated list @a s, named @a flag in messages.
std::vector<double> numberList(const std::string& flag, const std::string& s) {
  std::vector<double> v;
  size_t begin = 0;
  while (true) {
    const size_t comma = s.find(',', begin);
    const std::string item = s.substr(begin, comma == std::string::npos ? comma : comma - begin);
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(x))
      throw nuoffset::BadInput(flag + " '" + s + "': '" + item + "' is not a number");
    v.push_back(x);
    if (comma == std::string::npos) return v;
    begin = comma + 1;
  }
}

}  // namespace

nuoffset::Placement PlacementFlags::placement(size_t part, size_t parts) const {
  nuoffset::Placement p;
  p.lift = lift;
  if (!at.empty()) {
    if (at.size() != parts)
      throw nuoffset::BadInput("give one --at per part (" + std::to_string(parts) + " parts, " +
                               std::to_string(at.size()) + " --at)");
    const std::vector<double> xy = numberList("--at", at[part]);
    if (xy.size() != 2) throw nuoffset::BadInput("--at '" + at[part] + "': expected X,Y");
    p.at = std::array<double, 2>{xy[0], xy[1]};
  }
  std::vector<double> angles;
  for (const std::string& r : rotate)
    for (double a : numberList("--rotate", r)) angles.push_back(a);
  if (angles.size() == 1)
    p.rotateDegrees = angles[0];
  else if (!angles.empty()) {
    if (angles.size() != parts)
      throw nuoffset::BadInput("give one --rotate for all parts or one per part");
    p.rotateDegrees = angles[part];
  }
  return p;
}

nuoffset::Unit PlacementFlags::meshUnit(const nuoffset::MachineProfile& p) const {
  return units.empty() ? p.unit : nuoffset::parseUnit(units);
}

namespace {

CLI::Validator numberCheck(bool strict) {
  return CLI::Validator(
      [strict](std::string& text) -> std::string {
        double x = 0;
        if (!CLI::detail::lexical_cast(text, x) || !std::isfinite(x))
          return "must be a number, not '" + text + "'";
        if (strict ? !(x > 0) : !(x >= 0))
          return std::string(strict ? "must be positive" : "must be zero or positive") + ", not " +
                 text;
        return {};
      },
      strict ? "POSITIVE" : "NONNEGATIVE");
}

}  // namespace

const CLI::Validator kPositive = numberCheck(true);
const CLI::Validator kNonNegative = numberCheck(false);

void ResolutionFlags::add(CLI::App& app, bool withTolerance) {
  auto* v = app.add_option("--voxel", voxel, "Voxel size (profile unit; default beam radius / 2.5)")
                ->check(kPositive);
  if (!withTolerance) return;
  app.add_option("--tolerance", tolerance,
                 "Pick the voxel for this accuracy (profile unit): voxel = min(EPS, min(a, c)/2)")
      ->check(kPositive)
      ->excludes(v);
}

size_t GlobalFlags::memoryBudgetBytes() const {
  return memoryBudgetGiB > 0 ? size_t(memoryBudgetGiB * double(size_t(1) << 30)) : 0;
}

LoadedPart loadPart(const std::string& path, const nuoffset::MachineProfile& machine,
                    const PlacementFlags& placement, const nuoffset::ProgressFn& progress,
                    bool countSelfIntersections, const nuoffset::CureShape* model, size_t part,
                    size_t parts) {
  return loadPart(path, machine, placement.placement(part, parts), placement.meshUnit(machine),
                  progress, countSelfIntersections, model);
}

LoadedPart loadPart(const std::string& path, const nuoffset::MachineProfile& machine,
                    const nuoffset::Placement& placement, nuoffset::Unit meshUnit,
                    const nuoffset::ProgressFn& progress, bool countSelfIntersections,
                    const nuoffset::CureShape* model) {
  using namespace nuoffset;
  reportProgress(progress, "read", 0);
  TriangleMesh raw = readMesh(path);
  reportProgress(progress, "read", 1);
  ValidateOptions vo;
  vo.countSelfIntersections = countSelfIntersections;
  LoadedPart p;
  p.validation = validateMesh(raw, path, vo);
  for (const auto& w : p.validation.warnings) warn(path + ": " + w);
  p.meshUnit = meshUnit;
  p.placement = placement;
  p.mesh = placeOnPlatform(std::move(raw), p.meshUnit, placement, machine, path);
  if (model) model->checkCovers(p.mesh.bounds(), path);
  return p;
}

std::map<std::string, std::string> vdbMetadata(const nuoffset::MachineProfile& machine,
                                               const nuoffset::CureShape& shape,
                                               nuoffset::Unit meshUnit, double voxelSize,
                                               const std::string& source) {
  using nuoffset::unitName;
  const double back = nuoffset::unitScale(machine.unit, meshUnit);
  return {{"vdb_nuoffset_version", NUOFFSET_VERSION},
          {"units", unitName(meshUnit)},
          {"machine", machine.name},
          {"cure_model", shape.name()},
          {"cure_model_source", shape.source()},
          {"mirror_height", std::to_string(machine.mirrorHeight * back)},
          {"beam_radius", std::to_string(machine.beamRadius * back)},
          {"cure_depth", std::to_string(machine.cureDepth * back)},
          {"refraction_index", std::to_string(machine.refractionIndex)},
          {"voxel_size", std::to_string(voxelSize * back)},
          {"source_mesh", std::filesystem::path(source).filename().string()}};
}

void warn(const std::string& what) {
  std::fprintf(stderr, "vdb_nuoffset: warning: %s\n", what.c_str());
}

nuoffset::ProgressFn makeProgress(const GlobalFlags& global) {
  if (!global.progressJson) return makeProgress(global.quiet);
  struct State {
    std::string stage;
    int lastStep = -1;
  };
  auto state = std::make_shared<State>();
  return [state](std::string_view stage, double fraction) {
    const int step = int(fraction * 20);
    if (stage == state->stage && step == state->lastStep) return true;
    state->stage = std::string(stage);
    state->lastStep = step;
    std::fprintf(stderr, "{\"stage\": \"%s\", \"stage_progress\": %.2f}\n", state->stage.c_str(),
                 std::min(1.0, std::max(0.0, fraction)));
    std::fflush(stderr);
    return true;
  };
}

nuoffset::ProgressFn makeProgress(bool quiet) {
  if (quiet) return {};
  const bool tty = ::isatty(2);
  struct State {
    std::string stage;
    int lastPercent = -1;
    std::chrono::steady_clock::time_point start;
  };
  auto state = std::make_shared<State>();
  return [tty, state](std::string_view stage, double fraction) {
    const int percent = int(fraction * 100 + 0.5);
    if (stage != state->stage) {
      if (tty && !state->stage.empty()) std::fputc('\n', stderr);
      state->stage = std::string(stage);
      state->lastPercent = -1;
      state->start = std::chrono::steady_clock::now();
    }
    if (percent == state->lastPercent) return true;
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - state->start).count();
    if (tty) {
      std::fprintf(stderr, "\r%-12s %3d%%  %6.1f s", state->stage.c_str(), percent, secs);
      if (percent >= 100) std::fputc('\n', stderr), state->stage.clear();
    } else if (percent == 0 || percent >= 100 || percent / 25 != state->lastPercent / 25) {
      std::fprintf(stderr, "%-12s %3d%%  %6.1f s\n", state->stage.c_str(), percent, secs);
    }
    std::fflush(stderr);
    state->lastPercent = percent;
    return true;
  };
}

struct ThreadLimit::Impl {
  std::unique_ptr<tbb::global_control> control;
};

ThreadLimit::ThreadLimit(int threads) : impl_(std::make_unique<Impl>()) {
  if (threads < 0) throw nuoffset::BadInput("--threads must be >= 0");
  if (threads > 0)
    impl_->control = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, size_t(threads));
}
ThreadLimit::~ThreadLimit() = default;

}  // namespace cli
