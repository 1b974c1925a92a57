// Shared pieces of the vdb_nuoffset subcommands: machine and placement flags, progress.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/mesh/place_mesh.h"
#include "nuoffset/mesh/validate_mesh.h"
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

/// --units, --at, --rotate, --lift.
struct PlacementFlags {
  std::string units;  // empty = the profile's unit
  std::vector<double> at;
  double rotate = 0, lift = 0;
  void add(CLI::App& app);
  nuoffset::Placement placement() const;
  nuoffset::Unit meshUnit(const nuoffset::MachineProfile& p) const;
};

/// The voxel size (profile unit) when neither --voxel nor --tolerance is given: beam radius / 2.5.
inline double defaultVoxelSize(const nuoffset::MachineProfile& m) {
  return m.beamRadius / 2.5;
}

/// Global flags shared by every subcommand.
struct GlobalFlags {
  bool quiet = false;
  int threads = 0;
  double memoryBudgetGiB = 0;
  /// --memory-budget in bytes; 0 = the library's default (90% of free memory).
  size_t memoryBudgetBytes() const;
};

/// A part read, validated (warnings printed) and placed on the platform (profile units);
/// with @a model, refused (BadInput naming the file) where the model is not defined.
struct LoadedPart {
  nuoffset::TriangleMesh mesh;
  nuoffset::MeshValidation validation;
  nuoffset::Unit meshUnit;
};
LoadedPart loadPart(const std::string& path, const nuoffset::MachineProfile& machine,
                    const PlacementFlags& placement, const nuoffset::ProgressFn& progress,
                    bool countSelfIntersections = true, const nuoffset::CureShape* model = nullptr);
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
