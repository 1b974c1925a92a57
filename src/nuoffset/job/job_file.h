/// @file job_file.h
/// @brief Platform job files: a machine, an output folder and a list of placed parts.
///
/// @code
///   {
///     "machine": "viper-pro-like",            // a name, a profile file, or an object:
///                                             // {"profile": NAME, overrides...} or inline
///     "output": "build_42",                   // folder for every output
///     "units": "mm",                          // default mesh unit of the parts
///     "voxel": 0.002,                         // or "tolerance": 0.001 (profile unit)
///     "vdb": true,                            // per-part .vdb grids (default true)
///     "mesh_format": "3mf",                   // toolpath meshes: "stl" (default) or "3mf"
///     "layers": {"file": "platform.cli", "thickness": 0.004, "format": "binary",
///                "hatch": {"spacing": 0.004, "angle": 0, "rotation": 67, "borders": 1,
///                          "border_spacing": 0.004}},
///                                             // (a relative file is inside "output"; a
///                                             // .slc file, or "format": "slc", gives one
///                                             // SLC per part beside it)
///     "parts": [
///       {"file": "bracket.stl", "at": [10, 8], "rotate": 30, "lift": 0.1,
///        "name": "bracket", "units": "mm", "voxel": 0.003}
///     ]
///   }
/// @endcode
/// Relative paths are resolved against the job file's folder, except the layer file, which
/// goes into the output folder. Every problem is reported as
/// BadInput naming the job file and the JSON path of the value ("parts[3].at").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nuoffset/layers/hatch.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/machine/place_on_platform.h"

namespace nuoffset {

/// One part of a job. Lengths in the machine profile's unit.
struct JobPart {
  std::string file;          ///< mesh path, resolved
  std::string name;          ///< unique, file-name safe; names the outputs
  std::string jsonPath;      ///< "parts[3]", for messages
  Placement placement;       ///< at / rotate / lift
  std::optional<Unit> unit;  ///< mesh unit; none = the job's, then the profile's
  double voxel = 0;          ///< world units; 0 = the job's
  double tolerance = 0;      ///< world units; 0 = the job's
};

/// The laser-layer output of a job.
struct JobLayers {
  std::string file;                   ///< .cli path, resolved
  double thickness = 0;               ///< world units (> 0)
  double firstLayer = 0;              ///< world units
  double simplify = 0;                ///< world units; 0 = voxel / 20
  std::string format = "ascii";       ///< "ascii", "binary" (CLI encodings) or "slc"
  std::optional<HatchOptions> hatch;  ///< fill each layer (lengths in world units)
};

/// A validated job.
struct JobSpec {
  std::string origin;  ///< the job file
  MachineProfile machine;
  std::string outputDir;  ///< resolved
  std::optional<Unit> unit;
  double voxel = 0, tolerance = 0;  ///< world units
  /// Bound on the toolpath meshes' deviation (world units; 0: not given, a tenth of each
  /// part's voxel, kDefaultMaxDeviationVoxels, unless adaptivity is given).
  double maxDeviation = 0;
  bool sharpFeatures = true;         ///< vertices on sharp edges (CompensateOptions::sharpFeatures)
  std::optional<double> adaptivity;  ///< expert override in [0, 1] (no bound)
  bool vdb = true;
  std::string meshFormat = "stl";  ///< toolpath meshes: "stl" or "3mf" (with unit and metadata)
  std::optional<JobLayers> layers;
  std::vector<JobPart> parts;

  /// The CLI file's path: layers->file, a relative one inside @ref outputDir.
  std::string layersPath() const;

  /// The mesh unit of @a part.
  Unit meshUnit(const JobPart& part) const {
    return part.unit ? *part.unit : unit ? *unit : machine.unit;
  }
};

/// Parse and validate a job: JSON syntax, unknown keys, types and ranges, the machine, part
/// files that do not exist, duplicate or unsafe names, an output folder whose parent does
/// not exist. @a origin is the job file's path (relative paths resolve against its folder).
JobSpec parseJob(const std::string& jsonText, const std::string& origin);

/// Read and parse a job file.
JobSpec readJob(const std::string& path);

/// Refuse (BadInput naming both parts' JSON paths) placed parts whose XY bounding boxes
/// overlap. @a bounds[i] is part i's placed bounds (world units).
void checkPartsApart(const JobSpec& job, const std::vector<Box3>& bounds);

}  // namespace nuoffset
