#include "layer_output.h"

#include <cmath>
#include <filesystem>

#include "nuoffset/atomic_file.h"
#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"
#include "nuoffset/layers/cli_file.h"
#include "nuoffset/layers/slc_file.h"
#include "nuoffset/layers/svg.h"

namespace cli {

void LayerFlags::add(CLI::App& app, const std::string& outputName, bool outputRequired) {
  auto* o = app.add_option(
      outputName, output,
      "Laser layers to write: Common Layer Interface (.cli) or 3D Systems SLC (.slc) file");
  if (outputRequired) o->required();
  app.add_option("--layer-thickness", thickness,
                 "Layer thickness T (profile unit); layers are drawn at z = Z0 + k T");
  app.add_option("--first-layer", firstLayer, "Z0: height of the plane k = 0 (default 0)");
  app.add_option("--layer-format", layerFormat,
                 "Layer file format: cli, cli-binary or slc (default: by extension, .slc = slc)")
      ->check(CLI::IsMember({"cli", "cli-binary", "slc"}));
  app.add_option("--cli-format", format, "CLI encoding: ascii or binary (long forms)")
      ->check(CLI::IsMember({"ascii", "binary"}))
      ->capture_default_str();
  app.add_option("--simplify", simplify,
                 "Contour simplification tolerance (profile unit; default voxel / 20)");
  app.add_option("--svg", svgDir, "Also write one SVG per layer into this folder");
  app.add_option("--hatch-spacing", fill.spacing,
                 "Fill each layer with hatch vectors this far apart (profile unit; CLI and SVG)");
  app.add_option("--hatch-angle", fill.angleDegrees,
                 "Hatch direction of layer plane k = 0 (degrees from +x)")
      ->capture_default_str();
  app.add_option("--hatch-rotation", fill.rotationDegrees,
                 "Turn of the hatch direction from one layer to the next (degrees)")
      ->capture_default_str();
  app.add_option("--borders", fill.borders, "Extra borders inside the contours (needs hatching)")
      ->capture_default_str();
  app.add_option("--border-spacing", fill.borderSpacing,
                 "Distance between borders, and from the contour to the first (profile unit; "
                 "default the hatch spacing)");
}

std::string LayerFlags::resolvedFormat() const {
  if (!layerFormat.empty()) return layerFormat;
  std::string ext = std::filesystem::path(output).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".slc") return "slc";
  return format == "binary" ? "cli-binary" : "cli";
}

std::optional<nuoffset::HatchOptions> LayerFlags::hatch() const {
  if (fill.spacing == 0) return std::nullopt;
  return fill;
}

namespace {
std::string num(double v) {
  return nuoffset::detail::formatNumber(v);
}
}  // namespace

void LayerFlags::check(const std::vector<std::string>& inputs,
                       const std::vector<nuoffset::Box3>& partBounds) const {
  using nuoffset::BadInput;
  const bool hatching = fill.spacing != 0;
  if (!wanted()) {
    if (!svgDir.empty()) throw BadInput("--svg needs --layers");
    if (hatching) throw BadInput("--hatch-spacing needs --layers");
    return;
  }
  if (!(thickness > 0)) throw BadInput("--layers needs --layer-thickness > 0");
  if (!(fill.spacing >= 0) || !std::isfinite(fill.spacing) || (hatching && fill.spacing <= 0))
    throw BadInput("--hatch-spacing must be a positive length, got " + num(fill.spacing));
  if (!hatching && fill.borders != 0) throw BadInput("--borders needs --hatch-spacing");
  if (!hatching && fill.borderSpacing != 0)
    throw BadInput("--border-spacing needs --hatch-spacing");
  if (!std::isfinite(fill.angleDegrees)) throw BadInput("--hatch-angle must be finite");
  if (!std::isfinite(fill.rotationDegrees)) throw BadInput("--hatch-rotation must be finite");
  if (fill.borders < 0 || fill.borders > 1000)
    throw BadInput("--borders must be in [0, 1000], got " + std::to_string(fill.borders));
  if (!(fill.borderSpacing >= 0) || !std::isfinite(fill.borderSpacing))
    throw BadInput("--border-spacing must be a positive length, got " + num(fill.borderSpacing));
  if (hatching && slc())
    throw BadInput(
        "--hatch-spacing: SLC files carry boundaries only (the machine plans the "
        "fill); write hatches to a .cli file");
  if (auto h = hatch(); h && h->borders > 0)
    for (const nuoffset::Box3& b : partBounds) {
      const double halfWidth = 0.5 * std::min(b.max.x - b.min.x, b.max.y - b.min.y);
      const double inset = double(h->borders) * h->borderStep();
      if (inset >= halfWidth)
        throw BadInput("--borders " + std::to_string(h->borders) + " x --border-spacing " +
                       num(h->borderStep()) + " = " + num(inset) +
                       " would consume every section of a part " + num(2 * halfWidth) +
                       " wide (profile unit); use fewer or closer borders");
    }
  nuoffset::checkOutputPath(output, inputs);
  if (!svgDir.empty() && !std::filesystem::is_directory(svgDir))
    throw BadInput(svgDir + ": --svg folder does not exist");
}

LayerOutputs::LayerOutputs(const LayerFlags& f, const std::string& layerPath, bool layerFile,
                           bool svg, const std::vector<std::pair<int, std::string>>& labels,
                           nuoffset::Unit outUnit, double scale, const std::array<double, 4>& b) {
  using namespace nuoffset;
  if (layerFile) {
    const std::string format = f.resolvedFormat();
    if (format == "slc")
      file_ = std::make_unique<SlcWriter>(layerPath, outUnit, f.thickness * scale);
    else
      file_ = std::make_unique<CliWriter>(layerPath, CliHeader{unitScale(outUnit, Unit::Millimetre),
                                                               labels, format == "cli-binary"});
    fan_.attach(file_.get());
  }
  if (svg && !f.svgDir.empty()) {
    svg_ = std::make_unique<SvgWriter>(
        f.svgDir,
        SvgFrame{{b[0] * scale, b[1] * scale, b[2] * scale, b[3] * scale}, unitName(outUnit)});
    fan_.attach(svg_.get());
  }
  scaled_ = std::make_unique<ScaledLayerSink>(fan_, scale);
}

LayerOutputs::~LayerOutputs() = default;

nuoffset::LayerSink& LayerOutputs::sink() {
  return *scaled_;
}

void LayerOutputs::finish() {
  scaled_->finish();
}

nuoffset::SliceOptions sliceOptions(const LayerFlags& f, int part,
                                    const openvdb::FloatGrid* reference,
                                    const nuoffset::ProgressFn& progress) {
  nuoffset::SliceOptions o;
  o.layerThickness = f.thickness;
  o.firstLayer = f.firstLayer;
  o.simplifyTolerance = f.simplify;
  o.part = part;
  o.hatch = f.hatch();
  o.reference = reference;
  o.progress = progress;
  return o;
}

nuoffset::SliceStats sliceToolpath(const openvdb::FloatGrid& toolpath, const LayerFlags& f,
                                   int part, const openvdb::FloatGrid* reference,
                                   const nuoffset::ProgressFn& progress,
                                   nuoffset::LayerSink& sink) {
  return nuoffset::sliceLayers(toolpath, sliceOptions(f, part, reference, progress), sink);
}

nuoffset::LayerReport layerReport(const LayerFlags& f, const std::string& file,
                                  const nuoffset::SliceStats& stats) {
  nuoffset::LayerReport r;
  r.file = file;
  r.format = f.resolvedFormat();
  r.thickness = f.thickness;
  r.hatch = f.hatch();
  r.stats = stats;
  return r;
}

std::array<double, 4> planBounds(const std::vector<nuoffset::Box3>& boxes) {
  std::array<double, 4> b{HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const nuoffset::Box3& x : boxes) {
    b[0] = std::min(b[0], x.min.x), b[1] = std::min(b[1], x.min.y);
    b[2] = std::max(b[2], x.max.x), b[3] = std::max(b[3], x.max.y);
  }
  if (boxes.empty()) b = {0, 0, 1, 1};
  return b;
}

}  // namespace cli
