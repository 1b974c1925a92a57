// Shared pieces of the vdb_nuoffset subcommands: machine and placement flags, progress.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"
#include "nuoffset/mesh/validate_mesh.h"
#include "nuoffset/pipeline/compensate.h"
#include "nuoffset/progress.h"
#include "nuoffset/shape/cure_shape.h"

namespace cli {

/// --machine, --mirror-height, --beam-radius, --cure-depth, --refraction-index,
/// --calibration-table, --sampled-profiles.
struct MachineFlags {
  std::string machine = "viper-pro-like";
  nuoffset::ProfileOverrides overrides;
  void add(CLI::App& app);
  nuoffset::MachineProfile load() const;
};

/// --units, --at X,Y, --rotate, --lift: for one part, or for several (evaluate): --at once
/// per part, in order, and --rotate once for all parts or as A,B,... one per part.
struct PlacementFlags {
  std::string units;                // empty = the profile's unit
  std::vector<std::string> at;      // "X,Y", one per --at
  std::vector<std::string> rotate;  // "A" or "A,B,...", one per --rotate
  double lift = 0;
  /// Add the flags; @a perPart words their help for several parts.
  void add(CLI::App& app, bool perPart = false);
  /// The placement of part @a part of @a parts.
  /// \throw BadInput naming the flag for a malformed value, or counts that do not fit @a parts.
  nuoffset::Placement placement(size_t part = 0, size_t parts = 1) const;
  nuoffset::Unit meshUnit(const nuoffset::MachineProfile& p) const;
};

/// The voxel size (profile unit) when neither --voxel nor --tolerance is given: beam radius / 2.5.
inline double defaultVoxelSize(const nuoffset::MachineProfile& m) {
  return m.beamRadius / 2.5;
}

/// Checks of a flag's number, with a message a user reads ("--voxel: must be positive, not
/// -1"); CLI11's PositiveNumber spells out the whole range of double instead.
extern const CLI::Validator kPositive;     ///< > 0
extern const CLI::Validator kNonNegative;  ///< >= 0

/// --voxel and --tolerance (profile unit; exclusive), the one place of the default rule.
struct ResolutionFlags {
  double voxel = 0, tolerance = 0;
  /// Add --voxel, and --tolerance unless @a withTolerance is false.
  void add(CLI::App& app, bool withTolerance = true);
  /// Set @a o's voxelSize and tolerance: as given, or the default voxel when neither is.
  void apply(nuoffset::CompensateOptions& o, const nuoffset::MachineProfile& m) const {
    apply(voxel, tolerance, o, m);
  }
  /// The same rule for values from elsewhere (a job file).
  static void apply(double voxel, double tolerance, nuoffset::CompensateOptions& o,
                    const nuoffset::MachineProfile& m) {
    o.voxelSize = voxel;
    o.tolerance = tolerance;
    if (o.voxelSize <= 0 && o.tolerance <= 0) o.voxelSize = defaultVoxelSize(m);
  }
};

/// Global flags shared by every subcommand.
struct GlobalFlags {
  bool quiet = false;
  int threads = 0;
  double memoryBudgetGiB = 0;
  /// Progress as one JSON object per line on stderr ({"progress": 0.42, "stage": "erode",
  /// "parts_done": 1, "parts": 6}) and, with `job --dry-run`, the plan as {"plan": ...}:
  /// for the service, which runs each job in its own process.
  bool progressJson = false;
  /// --memory-budget in bytes; 0 = the library's default (90% of free memory).
  size_t memoryBudgetBytes() const;
};

/// A part read, validated (warnings printed) and placed on the platform (profile units);
/// with @a model, refused (BadInput naming the file) where the model is not defined.
struct LoadedPart {
  nuoffset::TriangleMesh mesh;
  nuoffset::Placement placement;
  nuoffset::MeshValidation validation;
  nuoffset::Unit meshUnit;
};
LoadedPart loadPart(const std::string& path, const nuoffset::MachineProfile& machine,
                    const PlacementFlags& placement, const nuoffset::ProgressFn& progress,
                    bool countSelfIntersections = true, const nuoffset::CureShape* model = nullptr,
                    size_t part = 0, size_t parts = 1);
/// The same with the placement and mesh unit given directly (job files).
LoadedPart loadPart(const std::string& path, const nuoffset::MachineProfile& machine,
                    const nuoffset::Placement& placement, nuoffset::Unit meshUnit,
                    const nuoffset::ProgressFn& progress, bool countSelfIntersections,
                    const nuoffset::CureShape* model);

/// String metadata stating the machine, model and resolution, in the mesh unit (@a back
/// converts profile lengths to it), for every `.vdb` this tool writes.
std::map<std::string, std::string> vdbMetadata(const nuoffset::MachineProfile& machine,
                                               const nuoffset::CureShape& shape,
                                               nuoffset::Unit meshUnit, double voxelSize,
                                               const std::string& source);

/// A progress printer on stderr (carriage-return updates on a terminal, one line per stage
/// otherwise); silent when quiet.
nuoffset::ProgressFn makeProgress(bool quiet);
/// The same for the global flags: with --progress-json, one JSON object per line
/// ({"stage": "erode", "stage_progress": 0.42}) at every 5% of a stage, even when quiet.
nuoffset::ProgressFn makeProgress(const GlobalFlags& global);

/// Print a warning line on stderr (always, even when quiet).
void warn(const std::string& what);

/// Set the TBB thread count for the rest of the process (0 = all cores).
class ThreadLimit {
 public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cli
