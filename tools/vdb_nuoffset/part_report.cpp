#include "part_report.h"

#include "nuoffset/io/write_vdb.h"

namespace cli {

nuoffset::CompensationReport partReport(const LoadedPart& part,
                                        const nuoffset::Placement& placement,
                                        const nuoffset::MachineProfile& machine,
                                        const nuoffset::CureShape& shape,
                                        const nuoffset::CompensateResult& r,
                                        const PartOutputs& out) {
  using namespace nuoffset;
  CompensationReport rep;
  rep.toolVersion = NUOFFSET_VERSION;
  rep.input = out.input;
  rep.output = out.output;
  rep.meshUnit = unitName(part.meshUnit);
  rep.model = shape.name();
  rep.machine = machine;
  rep.rotateDegrees = placement.rotateDegrees;
  rep.placed = placement.at.has_value();
  if (rep.placed) rep.atX = (*placement.at)[0], rep.atY = (*placement.at)[1];
  rep.partBounds = part.mesh.bounds();
  rep.validation = part.validation;
  rep.voxelSize = r.voxelSize;
  rep.tolerance = out.voxelFlag > 0 ? 0 : out.tolerance;
  rep.adaptivity = out.adaptivity;
  rep.partBand = r.partBand;
  rep.partActiveVoxels = r.partActiveVoxels;
  rep.toolpathActiveVoxels = r.toolpathActiveVoxels;
  rep.erode = r.erode;
  rep.timings = r.timings;
  rep.estimatedPeakBytes = r.estimatedPeakBytes;
  rep.beamAngle = beamAngleRange(part.mesh, shape);
  rep.offsets = measureOffsets(r.toolpath, *r.part);
  rep.toolpathTriangles = r.toolpath.triangles.size();
  rep.layers = out.layers;
  rep.layerCount = out.layerCount;
  rep.layerThickness = out.layerThickness;
  rep.partVolume = std::fabs(part.mesh.signedVolume());
  rep.toolpathVolume = r.toolpath.signedVolume();
  rep.peakRssBytes = peakRssBytes();
  rep.totalSeconds = out.seconds;
  return rep;
}

void writeCompensationVdb(const std::string& path, const nuoffset::CompensateResult& r,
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
  nuoffset::writeVdb(path, {r.part, r.toolpathGrid, r.compensation}, meta, back);
}

}  // namespace cli
