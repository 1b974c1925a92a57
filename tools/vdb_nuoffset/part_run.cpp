#include "part_run.h"

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"
#include "nuoffset/io/write_vdb.h"
#include "nuoffset/memory.h"
#include "nuoffset/mesh/stl_stream.h"
#include "nuoffset/mesh/write_stl.h"
#include "nuoffset/report/report.h"

namespace cli {

namespace {

using namespace nuoffset;

/// The part, toolpath and compensation grids of @a r (with descriptions), lengths scaled by
/// @a back (profile unit to mesh unit).
void writeCompensationVdb(const std::string& path, const CompensateResult& r,
                          const std::map<std::string, std::string>& meta, double back) {
  r.part->insertMeta("description",
                     openvdb::StringMetadata("level set of the target part F (negative inside)"));
  r.toolpathGrid->insertMeta(
      "description",
      openvdb::StringMetadata("level set of the laser toolpath H (negative inside)"));
  r.compensation->insertMeta(
      "description",
      openvdb::StringMetadata("local offset distance sigma_v(n) along the part normal (length "
                              "units; surface moves inward by this much)"));
  writeVdb(path, {r.part, r.toolpathGrid, r.compensation}, meta, back);
}

/// The unit and metadata of a toolpath 3MF: what STL cannot say.
ThreeMfInfo toolpathThreeMfInfo(const LoadedPart& part, const MachineProfile& machine,
                                const CureShape& shape, double voxel, const PartRun& run,
                                const std::string& title) {
  ThreeMfInfo info;
  info.unit = part.meshUnit;
  info.objectName = title;
  const double back = unitScale(machine.unit, part.meshUnit);
  info.metadata["Title"] = "vdb_nuoffset " + title;
  info.metadata["Application"] = "vdb_nuoffset " NUOFFSET_VERSION;
  info.metadata["Description"] = "laser toolpath (location-dependent beam compensation) of " +
                                 run.input + "; machine " + machine.name + "; cure model " +
                                 shape.name() + "; voxel " + detail::formatNumber(voxel * back) +
                                 " " + unitName(part.meshUnit) + "; unit " +
                                 unitName(part.meshUnit) + "; vdb_nuoffset " NUOFFSET_VERSION;
  return info;
}

/// The report of one compensated part.
nlohmann::json partReport(const LoadedPart& part, const MachineProfile& machine,
                          const CureShape& shape, const PartRun& run, const PartOutcome& out) {
  const CompensateResult& r = out.result;
  const Placement& placement = part.placement;
  CompensationReport rep;
  rep.toolVersion = NUOFFSET_VERSION;
  rep.input = run.input;
  rep.output = run.stl;
  rep.meshUnit = unitName(part.meshUnit);
  rep.model = shape.name();
  rep.machine = machine;
  rep.rotateDegrees = placement.rotateDegrees;
  rep.placed = placement.at.has_value();
  if (rep.placed) rep.atX = (*placement.at)[0], rep.atY = (*placement.at)[1];
  rep.partBounds = part.mesh.bounds();
  rep.validation = part.validation;
  rep.voxelSize = r.voxelSize;
  rep.tolerance = run.voxelFlag > 0 ? 0 : run.tolerance;
  rep.adaptivity = r.adaptivity;
  rep.maxDeviation = r.maxDeviation;
  rep.mesh = r.mesh;
  rep.partBand = r.partBand;
  rep.partActiveVoxels = r.partActiveVoxels;
  rep.toolpathActiveVoxels = r.toolpathActiveVoxels;
  rep.erode = r.erode;
  rep.timings = r.timings;
  rep.estimatedPeakBytes = r.estimatedPeakBytes;
  rep.beamAngle = beamAngleRange(part.mesh, shape);
  rep.offsets = out.offsets ? *out.offsets : measureOffsets(r.toolpath, *r.part);
  rep.toolpathTriangles = out.toolpathTriangles;
  rep.meshRepair = out.meshRepair;
  rep.refusal = out.refusal;
  rep.deviation = r.deviation;
  rep.tiles = r.tiles;
  rep.tileVoxels = r.tileVoxels;
  rep.tileHaloVoxels = r.tileHaloVoxels;
  if (run.layerSink && out.refusal.empty())  // a refused part writes no layers
    rep.layers = layerReport(*run.layers, run.layerFile, out.layers);
  rep.partVolume = std::fabs(part.mesh.signedVolume());
  rep.toolpathVolume = out.toolpathVolume;
  rep.peakRssBytes = peakRssBytes();
  rep.totalSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
  return reportJson(rep);
}

}  // namespace

PartOutcome compensateAndWrite(const LoadedPart& part, const MachineProfile& machine,
                               const CureShape& shape, const CompensateOptions& options,
                               const PartRun& run, const ProgressFn& layerProgress) {
  PartOutcome out;
  CompensateOptions o = options;
  const double back = unitScale(machine.unit, part.meshUnit);
  o.writtenScale = back;  // untangling tests the points as the file stores them
  const std::string title = run.name.empty() ? "toolpath" : "toolpath " + run.name;
  const std::string header =
      "vdb_nuoffset " NUOFFSET_VERSION " " + title + ", unit " + unitName(part.meshUnit);
  // A tiled run has no whole part grid: the report's offsets are measured tile by tile. Its
  // STL is written as the tiles come (3MF is built whole: lib3mf holds its model anyway).
  OffsetStats offsets;
  std::unique_ptr<ValidStlStream> stream;
  o.streamToolpath = !isThreeMfPath(run.stl);
  // Its layers are sliced as the tiles come too: no whole field is assembled. (Set from
  // the options, not the sinks, so that every MPI rank plans the same tiles.)
  std::unique_ptr<TiledSlicer> slicer;
  if (o.keepToolpathField && run.layers) {
    o.layersByTile = run.layers->thickness;
    o.layersWithReference = run.layerReference;
  }
  o.onTile = [&](const TileOutput& tile) {
    if (run.report) addOffsets(offsets, tile.owned, tile.part);
    if (run.layerSink && tile.toolpathField) {
      if (!slicer)
        slicer = std::make_unique<TiledSlicer>(
            sliceOptions(*run.layers, run.labelId, nullptr, layerProgress));
      slicer->addTile(*tile.toolpathField, tile.cells, run.layerReference ? &tile.part : nullptr);
    }
    if (!o.streamToolpath) return;
    if (!stream) {
      ValidStlStream::Options so;
      so.scale = back;
      so.header = header;
      so.separation = kSheetSeparationVoxels * tile.part.voxelSize()[0] * back;
      Box3 bounds = part.mesh.bounds();
      bounds.min = bounds.min * back, bounds.max = bounds.max * back;
      so.zeroAreaTolerance = zeroAreaTolerance(bounds);
      so.countSelfIntersections = run.checkSelfIntersections;
      so.margin = tile.reach;
      so.volumeOrigin = part.mesh.bounds().center();
      stream = std::make_unique<ValidStlStream>(run.stl, so);
    }
    stream->add(tile.owned, tile.pending);
  };
  out.result = compensate(part.mesh, shape, o);
  // A process that only computed tiles for process 0 (TileExchange) has nothing to write.
  if (o.tileExchange && o.tileExchange->self != 0) return out;
  if (run.report && out.result.tiles) {
    finishOffsets(offsets);
    out.offsets = offsets;
  }
  const CompensateResult& r = out.result;
  const bool streamed = r.tiles && o.streamToolpath;
  out.toolpathTriangles =
      streamed ? (stream ? stream->pieceTriangles() : 0) : r.toolpath.triangles.size();
  out.toolpathVolume = streamed ? (stream ? stream->signedVolume() : 0) : r.toolpath.signedVolume();
  if (out.toolpathTriangles == 0)
    throw BadInput(run.input +
                   ": nothing is left to draw: the part is thinner than the cure shape "
                   "everywhere (beam radius " +
                   std::to_string(machine.beamRadius) + ", cure depth " +
                   std::to_string(machine.cureDepth) + " " + unitName(machine.unit) + ")");
  try {
    if (streamed) {
      out.meshRepair = stream->finish();
    } else {
      const std::optional<ThreeMfInfo> threeMf =
          isThreeMfPath(run.stl) ? std::optional<ThreeMfInfo>(toolpathThreeMfInfo(
                                       part, machine, shape, r.voxelSize, run, title))
                                 : std::nullopt;
      out.meshRepair = writeValidStl(r.toolpath, run.stl, back, header,
                                     kSheetSeparationVoxels * r.voxelSize * back,
                                     run.checkSelfIntersections, threeMf ? &*threeMf : nullptr);
    }
  } catch (const MeshRefused& e) {
    // Nothing more is written (no .vdb, no layers); the report says why, with the counts.
    out.meshRepair = e.repair();
    out.refusal = e.what();
    throw PartRefused(e.what(), run.report ? partReport(part, machine, shape, run, out)
                                           : nlohmann::json(nullptr));
  }
  out.toolpathTriangles = out.meshRepair.writtenTriangles;  // after the repair, as in the file
  if (!run.vdb.empty()) {
    auto meta = vdbMetadata(machine, shape, part.meshUnit, r.voxelSize, run.input);
    if (!run.name.empty()) meta["part_name"] = run.name;
    writeCompensationVdb(run.vdb, r, meta, back);
  }
  if (run.layerSink && slicer)
    out.layers = slicer->finish(*run.layerSink);
  else if (run.layerSink && r.toolpathField)
    out.layers =
        sliceToolpath(*r.toolpathField, *run.layers, run.labelId,
                      run.layerReference ? r.part.get() : nullptr, layerProgress, *run.layerSink);
  if (run.report) out.report = partReport(part, machine, shape, run, out);
  return out;
}

}  // namespace cli
