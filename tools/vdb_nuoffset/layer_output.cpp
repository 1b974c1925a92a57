#include "layer_output.h"

#include <filesystem>
#include <map>

#include "nuoffset/atomic_file.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/layers/slice_layers.h"
#include "nuoffset/layers/svg.h"

namespace cli {

void LayerFlags::add(CLI::App& app, const std::string& outputName, bool outputRequired) {
  auto* o = app.add_option(outputName, output,
                           "Laser layers to write: Common Layer Interface file (.cli)");
  if (outputRequired) o->required();
  app.add_option("--layer-thickness", thickness,
                 "Layer thickness T (profile unit); layers are drawn at z = Z0 + k T");
  app.add_option("--first-layer", firstLayer, "Z0: height of the plane k = 0 (default 0)");
  app.add_option("--cli-format", format, "CLI encoding: ascii or binary (long forms)")
      ->check(CLI::IsMember({"ascii", "binary"}))
      ->capture_default_str();
  app.add_option("--simplify", simplify,
                 "Contour simplification tolerance (profile unit; default voxel / 20)");
  app.add_option("--svg", svgDir, "Also write one SVG per layer into this folder");
}

void LayerFlags::check(const std::vector<std::string>& inputs) const {
  if (!wanted()) {
    if (!svgDir.empty()) throw nuoffset::BadInput("--svg needs --layers");
    return;
  }
  if (!(thickness > 0)) throw nuoffset::BadInput("--layers needs --layer-thickness > 0");
  nuoffset::checkOutputPath(output, inputs);
  if (!svgDir.empty() && !std::filesystem::is_directory(svgDir))
    throw nuoffset::BadInput(svgDir + ": --svg folder does not exist");
}

std::vector<nuoffset::Layer> sliceToolpath(const openvdb::FloatGrid& toolpath, const LayerFlags& f,
                                           int part, const nuoffset::ProgressFn& progress) {
  nuoffset::SliceOptions o;
  o.layerThickness = f.thickness;
  o.firstLayer = f.firstLayer;
  o.simplifyTolerance = f.simplify;
  o.part = part;
  o.progress = progress;
  return nuoffset::sliceLayers(toolpath, o);
}

std::vector<nuoffset::Layer> mergeLayers(const std::vector<std::vector<nuoffset::Layer>>& parts) {
  std::map<double, nuoffset::Layer> byZ;
  for (const auto& layers : parts)
    for (const auto& L : layers) {
      nuoffset::Layer& m = byZ[L.z];
      m.z = L.z;
      m.contours.insert(m.contours.end(), L.contours.begin(), L.contours.end());
    }
  std::vector<nuoffset::Layer> out;
  for (auto& [z, L] : byZ) out.push_back(std::move(L));
  return out;
}

void writeLayerOutputs(const LayerFlags& f, std::vector<nuoffset::Layer> layers,
                       std::vector<nuoffset::Layer> targets,
                       const std::vector<std::pair<int, std::string>>& labels,
                       const nuoffset::MachineProfile& machine, nuoffset::Unit meshUnit) {
  const double s = nuoffset::unitScale(machine.unit, meshUnit);
  for (auto* set : {&layers, &targets})
    for (auto& L : *set) {
      L.z *= s;
      for (auto& c : L.contours)
        for (auto& p : c.points) p.x *= s, p.y *= s;
    }
  nuoffset::LayerFile file;
  file.unitsMm = nuoffset::unitScale(meshUnit, nuoffset::Unit::Millimetre);
  file.labels = labels;
  file.layers = layers;
  file.binary = f.format == "binary";
  nuoffset::writeCliFile(f.output, file);
  if (!f.svgDir.empty())
    nuoffset::writeLayerSvgs(f.svgDir, layers, targets, nuoffset::unitName(meshUnit));
}

}  // namespace cli
