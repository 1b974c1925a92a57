// vdb_nuoffset job PLATFORM.json: compensate every part of a build platform, as many at once as
// the memory budget allows; per-part STL and .vdb, one combined report, one CLI file.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.h"
#include "layer_output.h"
#include "nuoffset/detail/csv.h"
#include "nuoffset/detail/placement_json.h"
#include "nuoffset/errors.h"
#include "nuoffset/io/atomic_file.h"
#include "nuoffset/job/job_file.h"
#include "nuoffset/job/schedule.h"
#include "nuoffset/mesh/write_stl.h"
#include "nuoffset/volume/slice.h"
#include "part_report.h"

namespace cli {

namespace fs = std::filesystem;

namespace {

struct JobFlags {
  std::string job, output;
  LayerFlags layers;
  bool dryRun = false;
};

/// One overall progress bar on stderr for all parts: each part's stages map to a share of
/// its work, parts are weighted by their estimated memory (which grows with their voxels).
class JobProgress {
 public:
  JobProgress(bool quiet, std::vector<double> weights)
      : quiet_(quiet),
        tty_(::isatty(2)),
        weights_(std::move(weights)),
        fraction_(weights_.size(), 0.0),
        start_(std::chrono::steady_clock::now()) {
    for (double w : weights_) total_ += w;
  }
  nuoffset::ProgressFn forPart(size_t i) {
    if (quiet_) return {};
    return [this, i](std::string_view stage, double f) {
      static const std::pair<const char*, std::pair<double, double>> kStages[] = {
          {"voxelize", {0.0, 0.2}},
          {"erode", {0.2, 0.7}},
          {"renormalize", {0.7, 0.8}},
          {"mesh", {0.8, 1.0}}};
      for (const auto& [name, span] : kStages)
        if (stage == name) set(i, span.first + (span.second - span.first) * f);
      return true;
    };
  }
  void partDone(size_t i, const std::string& name) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    fraction_[i] = 1;
    ++done_;
    if (!tty_)
      std::fprintf(stderr, "job: part %zu/%zu done (%s), %5.1f s\n", done_, weights_.size(),
                   name.c_str(), seconds());
    draw();
  }
  void finish() {
    if (!quiet_ && tty_) std::fputc('\n', stderr);
  }

 private:
  void set(size_t i, double f) {
    std::lock_guard<std::mutex> lock(mutex_);
    fraction_[i] = std::max(fraction_[i], f);
    draw();
  }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void draw() {  // caller holds the lock
    if (!tty_) return;
    double sum = 0;
    for (size_t k = 0; k < weights_.size(); ++k) sum += weights_[k] * fraction_[k];
    const int percent = total_ > 0 ? int(100 * sum / total_) : 0;
    if (percent == lastPercent_) return;
    lastPercent_ = percent;
    char bar[31];
    for (int k = 0; k < 30; ++k) bar[k] = k < percent * 30 / 100 ? '#' : '.';
    bar[30] = 0;
    std::fprintf(stderr, "\rjob [%s] %3d%%  %zu/%zu parts  %6.1f s", bar, percent, done_,
                 weights_.size(), seconds());
    std::fflush(stderr);
  }
  bool quiet_, tty_;
  std::vector<double> weights_, fraction_;
  double total_ = 0;
  size_t done_ = 0;
  int lastPercent_ = -1;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
};

/// The layer flags of the job: the command line's if given, else the job file's.
LayerFlags jobLayerFlags(const nuoffset::JobSpec& job, const LayerFlags& cli) {
  if (cli.wanted() || !job.layers) return cli;
  LayerFlags f = cli;
  f.output = job.layersPath();
  f.thickness = job.layers->thickness;
  f.firstLayer = job.layers->firstLayer;
  f.simplify = job.layers->simplify;
  f.format = job.layers->format;
  return f;
}

int runJob(const JobFlags& f, const GlobalFlags& g) {
  using namespace nuoffset;
  using nlohmann::json;
  const auto start = std::chrono::steady_clock::now();
  JobSpec job = readJob(f.job);
  if (!f.output.empty()) {
    job.outputDir = f.output;
    std::error_code ec;
    const fs::path parent = fs::path(f.output).parent_path();
    if (!fs::is_directory(f.output, ec) && !parent.empty() && !fs::is_directory(parent, ec))
      throw BadInput(f.output + ": the parent folder of the output folder does not exist");
  }
  const LayerFlags layers = jobLayerFlags(job, f.layers);
  std::vector<std::string> inputs{f.job};
  for (const JobPart& p : job.parts) inputs.push_back(p.file);
  ThreadLimit threads(g.threads);
  const MachineProfile& machine = job.machine;
  const auto shape = makeCureShape(machine, false);

  // ---- validate everything before any work ----
  std::vector<LoadedPart> parts;
  std::vector<Box3> bounds;
  std::vector<double> voxels;
  std::vector<size_t> estimates;
  for (const JobPart& p : job.parts) {
    try {
      parts.push_back(
          loadPart(p.file, machine, p.placement, job.meshUnit(p), {}, true, shape.get()));
    } catch (const BadInput& e) {
      throw BadInput(job.origin + ": " + p.jsonPath + " ('" + p.name + "'): " + e.what());
    }
    const TriangleMesh& mesh = parts.back().mesh;
    bounds.push_back(mesh.bounds());
    // The part's own voxel or tolerance first, then the job's, then the default.
    double voxel = p.voxel > 0 ? p.voxel : p.tolerance > 0 ? 0 : job.voxel;
    const double tolerance = p.tolerance > 0 ? p.tolerance : job.tolerance;
    if (!(voxel > 0))
      voxel = tolerance > 0 ? voxelSizeForTolerance(tolerance, shape->at(bounds.back().center()))
                            : defaultVoxelSize(machine);
    voxels.push_back(voxel);
    estimates.push_back(estimatePeakBytes(
        mesh, voxel,
        partBandFor(*shape, mesh, voxel, erosionHalfWidth(CompensateOptions{}.halfWidth))));
  }
  checkPartsApart(job, bounds);
  const size_t budget = g.memoryBudgetBytes() > 0 ? g.memoryBudgetBytes()
                                                  : size_t(0.9 * double(availableMemoryBytes()));
  for (size_t i = 0; i < parts.size(); ++i) {
    try {
      checkMemoryBudget(estimates[i], budget, voxels[i]);
    } catch (const ResourceLimit& e) {
      throw ResourceLimit(job.origin + ": " + job.parts[i].jsonPath + " ('" + job.parts[i].name +
                          "'): " + e.what());
    }
  }
  const fs::path out(job.outputDir);
  auto outFile = [&](const std::string& name) { return (out / name).string(); };
  const std::string reportPath = outFile("job_report.json");

  if (f.dryRun) {
    std::printf("%-20s %-10s %-18s %-9s %s\n", "part", "voxel", "at", "est. GiB", "file");
    for (size_t i = 0; i < parts.size(); ++i) {
      const Vec3 c = bounds[i].center();
      std::printf("%-20s %-10g %-18s %-9.2f %s\n", job.parts[i].name.c_str(), voxels[i],
                  (detail::formatNumber(c.x) + "," + detail::formatNumber(c.y)).c_str(),
                  double(estimates[i]) / double(1 << 30), job.parts[i].file.c_str());
    }
    std::printf("memory budget %.2f GiB; outputs in %s\n", double(budget) / double(1 << 30),
                job.outputDir.c_str());
    return 0;
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw IoError(job.outputDir + ": cannot create the output folder: " + ec.message());
  for (const JobPart& p : job.parts) {
    checkOutputPath(outFile(p.name + ".stl"), inputs);
    if (job.vdb) checkOutputPath(outFile(p.name + ".vdb"), inputs);
  }
  checkOutputPath(reportPath, inputs);
  if (layers.wanted()) layers.check(inputs);

  // ---- run the parts, as many at once as the budget allows ----
  std::vector<double> weights(estimates.begin(), estimates.end());
  JobProgress progress(g.quiet, weights);
  std::vector<std::vector<Layer>> partLayers(parts.size()), partTargets(parts.size());
  std::vector<json> partReports(parts.size());
  const int workers =
      g.threads > 0 ? g.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  const ScheduleStats stats = runWithinMemoryBudget(estimates, budget, workers, [&](size_t i) {
    const auto partStart = std::chrono::steady_clock::now();
    const JobPart& jp = job.parts[i];
    CompensateOptions o;
    o.voxelSize = voxels[i];
    o.adaptivity = job.adaptivity;
    o.keepGrids = job.vdb;
    o.keepToolpathField = layers.wanted();
    o.memoryBudget = std::max(budget, estimates[i]);  // checked above for the whole job
    o.progress = progress.forPart(i);
    CompensateResult r = compensate(parts[i].mesh, *shape, o);
    if (r.toolpath.triangles.empty())
      throw BadInput(job.origin + ": " + jp.jsonPath + " ('" + jp.name + "'): " + jp.file +
                     ": nothing is left to draw: the part is thinner than the cure shape");
    const double back = unitScale(machine.unit, parts[i].meshUnit);
    writeStl(r.toolpath, outFile(jp.name + ".stl"), back,
             "vdb_nuoffset " NUOFFSET_VERSION " toolpath " + jp.name + ", unit " +
                 unitName(parts[i].meshUnit));
    if (job.vdb) {
      auto meta = vdbMetadata(machine, *shape, parts[i].meshUnit, r.voxelSize, jp.file);
      meta["part_name"] = jp.name;
      writeCompensationVdb(outFile(jp.name + ".vdb"), r, meta, back);
    }
    if (layers.wanted()) {
      partLayers[i] = sliceToolpath(*r.toolpathField, layers, int(i + 1), {});
      if (!layers.svgDir.empty())
        for (const Layer& L : partLayers[i])
          partTargets[i].push_back({L.z, sliceLevelSet(*r.part, L.z)});
    }
    PartOutputs po;
    po.input = jp.file;
    po.output = outFile(jp.name + ".stl");
    po.layers = layers.output;
    po.layerCount = partLayers[i].size();
    po.layerThickness = layers.thickness;
    po.voxelFlag = voxels[i];
    po.adaptivity = job.adaptivity;
    po.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - partStart).count();
    json rep = json::parse(toJson(partReport(parts[i], jp.placement, machine, *shape, r, po)));
    rep["name"] = jp.name;
    rep["json_path"] = jp.jsonPath;
    rep["vdb"] = job.vdb ? json(outFile(jp.name + ".vdb")) : json(nullptr);
    rep["label_id"] = int(i + 1);
    partReports[i] = std::move(rep);
    progress.partDone(i, jp.name);
  });
  progress.finish();

  // ---- the combined outputs ----
  size_t layerCount = 0;
  if (layers.wanted()) {
    std::vector<std::pair<int, std::string>> labels;
    for (size_t i = 0; i < parts.size(); ++i) labels.push_back({int(i + 1), job.parts[i].name});
    std::vector<Layer> merged = mergeLayers(partLayers);
    layerCount = merged.size();
    // One mesh unit for the file: the first part's (parts may differ; coordinates are
    // converted, so any unit is exact).
    writeLayerOutputs(layers, std::move(merged), mergeLayers(partTargets), labels, machine,
                      parts.front().meshUnit);
  }
  const double totalSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  size_t estimatedSum = 0;
  for (size_t e : estimates) estimatedSum += e;
  json report = {
      {"tool", {{"name", "vdb_nuoffset"}, {"version", NUOFFSET_VERSION}}},
      {"job", f.job},
      {"units", unitName(machine.unit)},
      {"machine", detail::machineJson(machine, shape->name())},
      {"output_folder", job.outputDir},
      {"parts_count", parts.size()},
      {"layers", layers.wanted() ? json{{"file", layers.output},
                                        {"count", layerCount},
                                        {"thickness", layers.thickness},
                                        {"first_layer", layers.firstLayer},
                                        {"format", layers.format}}
                                 : json(nullptr)},
      {"memory_bytes",
       {{"budget", budget},
        {"estimated_sum", estimatedSum},
        {"max_estimated_concurrent", stats.maxReservedBytes},
        {"peak_rss", peakRssBytes()}}},
      {"max_concurrent_parts", stats.maxConcurrent},
      {"total_seconds", totalSeconds},
      {"parts", partReports},
  };
  writeTextAtomically(reportPath, report.dump(2) + "\n", "job report");
  if (!g.quiet)
    std::fprintf(stderr, "job: %zu parts in %.1f s (at most %d at once), outputs in %s\n",
                 parts.size(), totalSeconds, stats.maxConcurrent, job.outputDir.c_str());
  return 0;
}

}  // namespace

Runner addJob(CLI::App& app, const GlobalFlags& global) {
  auto f = std::make_shared<JobFlags>();
  CLI::App* sub = app.add_subcommand(
      "job", "Compensate a whole platform described by a job file (JSON; see README)");
  sub->add_option("jobfile", f->job, "Job file (.json)")->required();
  sub->add_option("-o,--output", f->output, "Output folder (overrides the job's 'output')");
  sub->add_flag("--dry-run", f->dryRun,
                "Validate the job, print the plan and memory estimates, write nothing");
  f->layers.add(*sub, "--layers");
  return [f, &global] { return runJob(*f, global); };
}

}  // namespace cli
