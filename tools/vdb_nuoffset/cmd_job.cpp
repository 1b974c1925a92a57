// vdb_nuoffset job PLATFORM.json: compensate every part of a build platform, as many at once as
// the memory budget allows; per-part STL and .vdb, one combined report, one CLI file (or one
// SLC file per part: SLC has no part labels).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "commands.h"
#include "job_ranks.h"
#include "layer_output.h"
#include "nuoffset/atomic_file.h"
#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"
#include "nuoffset/job/job_file.h"
#include "nuoffset/job/schedule.h"
#include "nuoffset/layers/layer_spool.h"
#include "nuoffset/memory.h"
#include "nuoffset/report/json_blocks.h"
#include "part_run.h"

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
  JobProgress(bool quiet, bool json, std::vector<double> weights)
      : quiet_(quiet && !json),
        json_(json),
        tty_(!json && ::isatty(2)),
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
          {"mesh", {0.8, 1.0}},
          {"tiles", {0.0, 1.0}}};  // a tiled part: its tiles, each with all stages
      for (const auto& [name, span] : kStages)
        if (stage == name) set(i, span.first + (span.second - span.first) * f, name);
      return true;
    };
  }
  void partDone(size_t i, const std::string& name) {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    fraction_[i] = 1;
    ++done_;
    if (json_) {
      emitJson(true);
      return;
    }
    if (!tty_)
      std::fprintf(stderr, "job: part %zu/%zu done (%s), %5.1f s\n", done_, weights_.size(),
                   name.c_str(), seconds());
    draw();
  }
  void finish() {
    if (!quiet_ && tty_) std::fputc('\n', stderr);
  }

 private:
  void set(size_t i, double f, const char* stage) {
    std::lock_guard<std::mutex> lock(mutex_);
    fraction_[i] = std::max(fraction_[i], f);
    if (json_) {
      const bool newStage = stage_ != stage;
      stage_ = stage;
      emitJson(newStage);
      return;
    }
    draw();
  }
  /// One JSON line per 0.5% of the whole job, per stage change and per part done (caller
  /// holds the lock).
  void emitJson(bool always) {
    double sum = 0;
    for (size_t k = 0; k < weights_.size(); ++k) sum += weights_[k] * fraction_[k];
    const int permille = total_ > 0 ? int(1000 * sum / total_) : 0;
    if (!always && permille < lastPermille_ + 5) return;
    lastPermille_ = permille;
    std::fprintf(stderr,
                 "{\"progress\": %.3f, \"stage\": \"%s\", \"parts_done\": %zu, \"parts\": %zu}\n",
                 permille / 1000.0, stage_.c_str(), done_, weights_.size());
    std::fflush(stderr);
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
  bool quiet_, json_, tty_;
  std::string stage_;
  int lastPermille_ = -1000;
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
  if (job.layers->format == "slc")
    f.layerFormat = "slc";
  else
    f.format = job.layers->format;
  if (job.layers->hatch) f.fill = *job.layers->hatch;
  return f;
}

/// One job's run: every part validated and estimated before any work, then the parts
/// compensated as the memory budget allows, then the combined outputs.
class JobRun {
 public:
  JobRun(const JobFlags& f, const GlobalFlags& g) : f_(f), g_(g), job_(nuoffset::readJob(f.job)) {}

  int run() {
    useOutputFolderFlag();
    if (ranks_.distributed()) checkEveryRankHasThisJob();
    ThreadLimit threads(g_.threads);
    shape_ = nuoffset::makeCureShape(job_.machine, false);
    loadAndEstimateParts();
    checkMemory();
    assignParts();
    if (f_.dryRun) return ranks_.rank() == 0 ? printPlan() : 0;
    if (ranks_.rank() != 0) {
      runAsWorker();
      return 0;
    }
    prepareOutputs();
    compensateParts();
    receiveFromWorkers();
    writeLayers();
    writeReport();
    return 0;
  }

 private:
  std::string outFile(const std::string& name) const {
    return (fs::path(job_.outputDir) / name).string();
  }
  /// "job.json: parts[3] ('name'): " for messages about part @a i.
  std::string partPrefix(size_t i) const {
    return job_.origin + ": " + job_.parts[i].jsonPath + " ('" + job_.parts[i].name + "'): ";
  }

  void useOutputFolderFlag() {
    if (!f_.output.empty()) {
      job_.outputDir = f_.output;
      std::error_code ec;
      const fs::path parent = fs::path(f_.output).parent_path();
      if (!fs::is_directory(f_.output, ec) && !parent.empty() && !fs::is_directory(parent, ec))
        throw nuoffset::BadInput(f_.output +
                                 ": the parent folder of the output folder does not exist");
    }
    layers_ = jobLayerFlags(job_, f_.layers);
    inputs_ = {f_.job};
    for (const nuoffset::JobPart& p : job_.parts) inputs_.push_back(p.file);
  }

  /// Read, validate and place every part; its voxel (its own voxel or tolerance first, then
  /// the job's, then the default) and its memory estimate.
  void loadAndEstimateParts() {
    using namespace nuoffset;
    for (size_t i = 0; i < job_.parts.size(); ++i) {
      const JobPart& p = job_.parts[i];
      try {
        parts_.push_back(
            loadPart(p.file, job_.machine, p.placement, job_.meshUnit(p), {}, true, shape_.get()));
      } catch (const BadInput& e) {
        throw BadInput(partPrefix(i) + e.what());
      }
      const TriangleMesh& mesh = parts_.back().mesh;
      bounds_.push_back(mesh.bounds());
      CompensateOptions o;
      ResolutionFlags::apply(p.voxel > 0       ? p.voxel
                             : p.tolerance > 0 ? 0
                                               : job_.voxel,
                             p.tolerance > 0 ? p.tolerance : job_.tolerance, o, job_.machine);
      const double voxel = resolvedVoxelSize(o, *shape_, bounds_.back());
      voxels_.push_back(voxel);
      // Whole, with the grids the job keeps (.vdb, layers) held while the mesh is written.
      o.voxelSize = voxel;
      o.sharpFeatures = job_.sharpFeatures;  // its normals grid counts
      o.keepGrids = job_.vdb;
      o.keepToolpathField = layers_.wanted();
      estimates_.push_back(estimateCompensateBytes(mesh, *shape_, o));
    }
    checkPartsApart(job_, bounds_);
  }

  /// Under mpirun: every rank must have been given the same job (file bytes, path and
  /// output folder); a rank that was not stops them all with exit 2.
  void checkEveryRankHasThisJob() const {
    std::ifstream in(f_.job, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const uint64_t mine = fingerprint(f_.job + "\n" + job_.outputDir + "\n", fingerprint(bytes));
    const std::vector<uint64_t> all = ranks_.allGather(mine);
    for (int r = 0; r < ranks_.size(); ++r)
      if (all[size_t(r)] != all[0])
        throw nuoffset::BadInput(
            f_.job + ": rank " + std::to_string(r) + " of " + std::to_string(ranks_.size()) +
            " was given a different job (file contents, path or output folder) than rank 0; "
            "every rank of an MPI job must run the same job file");
  }

  /// Which rank compensates which part. Under MPI, a part that runs in tiles (over the
  /// budget whole) is shared: every rank computes some of its tiles and rank 0 writes it
  /// (TileExchange). The others go whole to one rank each: the largest estimates first, to
  /// the rank with the least estimated work so far, a shared part counting 1/N on each.
  /// The same on every rank: no message needed.
  void assignParts() {
    owner_.assign(parts_.size(), 0);
    shared_.assign(parts_.size(), false);
    if (!ranks_.distributed()) return;
    const double n = double(ranks_.size());
    std::vector<double> load(size_t(ranks_.size()), 0.0);
    std::vector<size_t> order;
    for (size_t i = 0; i < parts_.size(); ++i) {
      shared_[i] = wholeEstimates_[i] > budget_;
      if (shared_[i])
        for (double& l : load) l += double(wholeEstimates_[i]) / n;
      else
        order.push_back(i);
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return wholeEstimates_[a] > wholeEstimates_[b]; });
    for (size_t i : order) {
      const int r = int(std::min_element(load.begin(), load.end()) - load.begin());
      owner_[i] = r;
      load[size_t(r)] += double(wholeEstimates_[i]);
    }
    tileExchange_.processes = ranks_.size();
    tileExchange_.self = ranks_.rank();
    tileExchange_.send = [this](size_t, const std::string& bytes) {
      ranks_.send(0, kTileTag, bytes);
    };
    tileExchange_.receive = [this](size_t, int from) { return ranks_.receive(from, kTileTag); };
  }

  /// The output files of part @a i (names in the output folder), as compensateParts()
  /// writes them.
  std::vector<std::string> outputNames(size_t i) const {
    const nuoffset::JobPart& p = job_.parts[i];
    std::vector<std::string> names = {p.name + "." + job_.meshFormat};
    if (job_.vdb) names.push_back(p.name + ".vdb");
    if (layers_.wanted() && layers_.slc()) names.push_back(fs::path(slcFile(p)).filename());
    return names;
  }

  /// A rank other than 0: compensate its parts into a private folder, then send rank 0 each
  /// part's report, files and layer spool, in part order, and remove them.
  void runAsWorker() {
    const char* base = std::getenv("TMPDIR");
    std::string dir = (fs::path(base && *base ? base : "/tmp") / "vdb_nuoffset_rank.XXXXXX");
    if (!::mkdtemp(dir.data()))
      throw nuoffset::IoError(dir + ": cannot create this rank's working folder");
    struct Remove {
      std::string d;
      ~Remove() {
        std::error_code ec;
        fs::remove_all(d, ec);
      }
    } remove{dir};
    job_.outputDir = dir;
    if (layers_.wanted()) layers_.output = outFile(fs::path(layers_.output).filename());
    quietProgress_ = true;
    prepareOutputs();
    compensateParts();
    for (size_t i = 0; i < parts_.size(); ++i) {
      if (owner_[i] != ranks_.rank()) continue;
      const std::vector<std::string> names = outputNames(i);
      const nlohmann::json manifest = {
          {"part", i},
          {"folder", dir},
          {"report", partReports_[i].dump()},
          {"files", names},
          {"spooled_layers", spools_[i] ? nlohmann::json(spools_[i]->layerCount()) : nullptr}};
      ranks_.send(0, kManifestTag, manifest.dump());
      for (const std::string& n : names) {
        ranks_.sendFile(0, kFileTag, outFile(n));
        fs::remove(outFile(n));
      }
      if (spools_[i]) {
        spools_[i]->finish();
        ranks_.sendFile(0, kFileTag, spools_[i]->path());
        spools_[i].reset();
      }
    }
  }

  /// Rank 0: every other rank's parts, in part order: their files written in the output
  /// folder (each atomically), their spools and reports taken as if computed here.
  void receiveFromWorkers() {
    for (size_t i = 0; i < parts_.size(); ++i) {
      const int from = owner_[i];
      if (from == 0) continue;
      const nlohmann::json manifest = nlohmann::json::parse(ranks_.receive(from, kManifestTag));
      if (manifest["part"].get<size_t>() != i)
        throw std::logic_error("rank " + std::to_string(from) + " sent part " +
                               manifest["part"].dump() + " where part " + std::to_string(i) +
                               " was due");
      for (const auto& n : manifest["files"]) {
        nuoffset::TemporaryFile file(outFile(n.get<std::string>()), "part output");
        ranks_.receive(from, kFileTag, file.out());
        file.commit();
      }
      if (!manifest["spooled_layers"].is_null()) {
        std::ostringstream bytes;
        ranks_.receive(from, kFileTag, bytes);
        spools_[i] = std::make_unique<nuoffset::LayerSpool>(outFile(job_.parts[i].name));
        spools_[i]->addSpooled(bytes.str(), manifest["spooled_layers"].get<size_t>());
      }
      // The report names the rank's private folder: it names the output folder here.
      std::string report = manifest["report"].get<std::string>();
      const std::string folder = manifest["folder"].get<std::string>();
      for (size_t at = report.find(folder); at != std::string::npos;
           at = report.find(folder, at + job_.outputDir.size()))
        report.replace(at, folder.size(), job_.outputDir);
      partReports_[i] = nlohmann::json::parse(report);
      partReports_[i]["rank"] = from;
    }
  }

  /// Every part must fit the budget alone: whole, or else in tiles. Under MPI the budget is
  /// the smallest rank's.
  void checkMemory() {
    budget_ = nuoffset::memoryBudgetOrDefault(g_.memoryBudgetBytes());
    // Ranks must agree on which parts tile, and how: the smallest rank's budget holds for all.
    if (ranks_.distributed()) {
      const std::vector<uint64_t> all = ranks_.allGather(budget_);
      budget_ = size_t(*std::min_element(all.begin(), all.end()));
    }
    wholeEstimates_ = estimates_;
    for (size_t i = 0; i < parts_.size(); ++i) {
      try {
        if (estimates_[i] > budget_) {
          nuoffset::CompensateOptions o;
          o.voxelSize = voxels_[i];
          o.memoryBudget = budget_;
          o.tileWhenNeeded = true;
          o.sharpFeatures = job_.sharpFeatures;
          o.keepGrids = job_.vdb;  // what the tiles assemble counts (run() asks the same)
          o.keepToolpathField = layers_.wanted();
          if (layers_.wanted()) o.layersByTile = layers_.thickness;  // as compensateAndWrite
          o.layersWithReference = !layers_.svgDir.empty();
          o.streamToolpath = job_.meshFormat != "3mf";  // as compensateAndWrite writes it
          estimates_[i] = nuoffset::estimateCompensateBytes(parts_[i].mesh, *shape_, o);
        }
        nuoffset::checkMemoryBudget(estimates_[i], budget_, voxels_[i]);
      } catch (const nuoffset::ResourceLimit& e) {
        throw nuoffset::ResourceLimit(partPrefix(i) + e.what());
      }
    }
  }

  int printPlan() const {
    if (g_.progressJson) {  // the service's check of a submitted job
      nlohmann::json parts = nlohmann::json::array();
      for (size_t i = 0; i < parts_.size(); ++i)
        parts.push_back({{"name", job_.parts[i].name},
                         {"voxel", voxels_[i]},
                         {"estimated_bytes", estimates_[i]},
                         {"triangles", parts_[i].mesh.triangles.size()}});
      std::fprintf(
          stderr, "%s\n",
          nlohmann::json{{"plan", {{"parts", parts}, {"budget", budget_}}}}.dump().c_str());
      return 0;
    }
    std::printf("%-20s %-10s %-18s %-9s %s\n", "part", "voxel", "at", "est. GiB", "file");
    for (size_t i = 0; i < parts_.size(); ++i) {
      const nuoffset::Vec3 c = bounds_[i].center();
      std::printf(
          "%-20s %-10g %-18s %-9.2f %s\n", job_.parts[i].name.c_str(), voxels_[i],
          (nuoffset::detail::formatNumber(c.x) + "," + nuoffset::detail::formatNumber(c.y)).c_str(),
          double(estimates_[i]) / double(1 << 30), job_.parts[i].file.c_str());
    }
    std::printf("memory budget %.2f GiB; outputs in %s\n", double(budget_) / double(1 << 30),
                job_.outputDir.c_str());
    return 0;
  }

  /// The output folder, and every output path checked before any work.
  void prepareOutputs() const {
    std::error_code ec;
    fs::create_directories(job_.outputDir, ec);
    if (ec)
      throw nuoffset::IoError(job_.outputDir +
                              ": cannot create the output folder: " + ec.message());
    for (const nuoffset::JobPart& p : job_.parts) {
      nuoffset::checkOutputPath(outFile(p.name + "." + job_.meshFormat), inputs_);
      if (job_.vdb) nuoffset::checkOutputPath(outFile(p.name + ".vdb"), inputs_);
    }
    nuoffset::checkOutputPath(outFile("job_report.json"), inputs_);
    if (layers_.wanted()) {
      layers_.check(inputs_, bounds_);
      if (layers_.slc())
        for (const nuoffset::JobPart& p : job_.parts)
          nuoffset::checkOutputPath(slcFile(p), inputs_);
    }
  }

  /// A part's SLC file: the job's layer file name with the part's name, beside it.
  std::string slcFile(const nuoffset::JobPart& p) const {
    const fs::path f(layers_.output);
    return (f.parent_path() / (f.stem().string() + "_" + p.name + ".slc")).string();
  }
  /// The combined CLI file, or the SVGs, need every part's layers merged by height at the end.
  bool spoolLayers() const {
    return layers_.wanted() && (!layers_.slc() || !layers_.svgDir.empty());
  }

  /// The parts, as many at once as the budget allows; each writes its own files. Shared
  /// parts (MPI) come first, one at a time, on this thread, in part order on every rank.
  void compensateParts() {
    // This rank's parts (all of them in one process).
    std::vector<size_t> mine(estimates_.size(), 0);
    for (size_t i = 0; i < mine.size(); ++i)
      if (owner_[i] == ranks_.rank()) mine[i] = estimates_[i];
    JobProgress progress(g_.quiet || quietProgress_, g_.progressJson,
                         std::vector<double>(mine.begin(), mine.end()));
    spools_.resize(parts_.size());
    partReports_.resize(parts_.size());
    for (size_t i = 0; i < parts_.size(); ++i)
      if (shared_[i]) {
        runPart(i, progress);
        mine[i] = 0;
      }
    const int workers =
        g_.threads > 0 ? g_.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    schedule_ = nuoffset::runWithinMemoryBudget(mine, budget_, workers, [&](size_t i) {
      if (owner_[i] == ranks_.rank() && !shared_[i]) runPart(i, progress);
    });
    progress.finish();
  }

  /// Compensate part @a i and write its files (a shared part on a rank other than 0: only
  /// compute this rank's tiles of it and hand them to rank 0).
  void runPart(size_t i, JobProgress& progress) {
    using namespace nuoffset;
    const bool computeOnly = shared_[i] && ranks_.rank() != 0;
    const JobPart& jp = job_.parts[i];
    PartRun run;
    run.input = jp.file;
    run.stl = outFile(jp.name + "." + job_.meshFormat);
    run.vdb = job_.vdb ? outFile(jp.name + ".vdb") : "";
    run.name = jp.name;
    run.layers = &layers_;
    run.labelId = int(i + 1);
    // SLC: the part's own file, written as it is sliced. CLI and SVGs: a spool, merged by
    // height with the other parts' at the end.
    std::unique_ptr<LayerOutputs> slc;
    LayerFanOut layerSinks;
    if (computeOnly) {
      // No sinks: rank 0 slices and writes this part.
    } else if (layers_.wanted() && layers_.slc()) {
      run.layerFile = slcFile(jp);
      slc = std::make_unique<LayerOutputs>(
          layers_, run.layerFile, true, false, std::vector<std::pair<int, std::string>>{},
          parts_[i].meshUnit, nuoffset::unitScale(job_.machine.unit, parts_[i].meshUnit),
          planBounds({bounds_[i]}));
      layerSinks.attach(&slc->sink());
    } else if (layers_.wanted()) {
      run.layerFile = layers_.output;
    }
    if (spoolLayers() && !computeOnly) {
      spools_[i] = std::make_unique<LayerSpool>(outFile(jp.name));
      layerSinks.attach(spools_[i].get());
    }
    if (!layerSinks.empty()) run.layerSink = &layerSinks;
    run.layerReference = !layers_.svgDir.empty();
    run.voxelFlag = voxels_[i];
    CompensateOptions o;
    o.voxelSize = voxels_[i];
    o.adaptivity = job_.adaptivity;
    if (!job_.adaptivity)
      o.maxDeviation =
          job_.maxDeviation > 0 ? job_.maxDeviation : kDefaultMaxDeviationVoxels * voxels_[i];
    o.sharpFeatures = job_.sharpFeatures;
    o.measureDeviation = true;  // the job report states every part's
    o.keepGrids = job_.vdb;
    o.keepToolpathField = layers_.wanted();
    o.memoryBudget = budget_;  // a part over it alone runs in tiles (checkMemory)
    o.tileWhenNeeded = true;
    o.progress = progress.forPart(i);
    o.tileExchange = shared_[i] ? &tileExchange_ : nullptr;
    PartOutcome out;
    try {
      out = compensateAndWrite(parts_[i], job_.machine, *shape_, o, run, {});
    } catch (const BadInput& e) {
      throw BadInput(partPrefix(i) + e.what());
    }
    if (computeOnly) return;
    if (run.layerSink) layerSinks.finish();
    nlohmann::json& rep = out.report;
    rep["name"] = jp.name;
    rep["json_path"] = jp.jsonPath;
    rep["vdb"] = job_.vdb ? nlohmann::json(run.vdb) : nlohmann::json(nullptr);
    rep["label_id"] = int(i + 1);
    if (shared_[i]) {
      rep["rank"] = nlohmann::json::array();
      for (int r = 0; r < ranks_.size(); ++r) rep["rank"].push_back(r);
    } else if (ranks_.distributed()) {
      rep["rank"] = ranks_.rank();
    }
    partReports_[i] = std::move(rep);
    progress.partDone(i, jp.name);
  }

  /// One CLI file for the platform, a `$$LABEL` per part, in the first part's mesh unit
  /// (parts may differ; coordinates are converted, so any unit is exact), and the SVGs: the
  /// parts' spools merged by height, a layer at a time.
  void writeLayers() {
    if (!spoolLayers()) return;
    std::vector<std::pair<int, std::string>> labels;
    for (size_t i = 0; i < parts_.size(); ++i) labels.push_back({int(i + 1), job_.parts[i].name});
    const nuoffset::Unit unit = parts_.front().meshUnit;
    LayerOutputs out(layers_, layers_.output, !layers_.slc(), true, labels, unit,
                     nuoffset::unitScale(job_.machine.unit, unit), planBounds(bounds_));
    std::vector<const nuoffset::LayerSpool*> spools;
    for (const auto& s : spools_) spools.push_back(s.get());
    layerCount_ = nuoffset::mergeLayerSpools(spools, out.sink());
    out.finish();
    spools_.clear();
  }

  /// The job report's layers block: the CLI file (or, for SLC, every part's file).
  nlohmann::json layersReport() const {
    using nlohmann::json;
    if (!layers_.wanted()) return nullptr;
    json files = json::array();
    if (layers_.slc())
      for (const nuoffset::JobPart& p : job_.parts) files.push_back(slcFile(p));
    else
      files.push_back(layers_.output);
    return {{"file", layers_.slc() ? json(nullptr) : json(layers_.output)},
            {"files", files},
            {"format", layers_.resolvedFormat()},
            {"count", layers_.slc() ? json(nullptr) : json(layerCount_)},
            {"thickness", layers_.thickness},
            {"first_layer", layers_.firstLayer},
            {"hatch_spacing", layers_.hatch() ? json(layers_.fill.spacing) : json(nullptr)}};
  }

  void writeReport() const {
    using nlohmann::json;
    const double totalSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    size_t estimatedSum = 0;
    for (size_t e : estimates_) estimatedSum += e;
    const json report = {
        {"tool", {{"name", "vdb_nuoffset"}, {"version", NUOFFSET_VERSION}}},
        {"job", f_.job},
        {"units", nuoffset::unitName(job_.machine.unit)},
        {"machine", nuoffset::detail::machineJson(job_.machine, shape_->name())},
        {"output_folder", job_.outputDir},
        {"parts_count", parts_.size()},
        {"layers", layersReport()},
        {"memory_bytes",
         {{"budget", budget_},
          {"estimated_sum", estimatedSum},
          {"max_estimated_concurrent", schedule_.maxReservedBytes},
          {"peak_rss", nuoffset::peakRssBytes()}}},
        {"max_concurrent_parts", schedule_.maxConcurrent},
        {"ranks", ranks_.size()},
        {"total_seconds", totalSeconds},
        {"parts", partReports_},
    };
    nuoffset::writeTextAtomically(outFile("job_report.json"), report.dump(2) + "\n", "job report");
    if (!g_.quiet)
      std::fprintf(stderr, "job: %zu parts in %.1f s (at most %d at once), outputs in %s\n",
                   parts_.size(), totalSeconds, schedule_.maxConcurrent, job_.outputDir.c_str());
  }

  static constexpr int kManifestTag = 1, kFileTag = 2, kTileTag = 3;
  const JobFlags& f_;
  const GlobalFlags& g_;
  const Ranks& ranks_ = Ranks::world();
  std::vector<int> owner_;               ///< the rank that compensates (shared: writes) each part
  std::vector<bool> shared_;             ///< parts whose tiles every rank computes (MPI)
  nuoffset::TileExchange tileExchange_;  ///< for shared parts: tiles to rank 0
  bool quietProgress_ = false;           ///< ranks other than 0 draw no progress
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  nuoffset::JobSpec job_;
  LayerFlags layers_;
  std::vector<std::string> inputs_;
  std::unique_ptr<nuoffset::CureShape> shape_;
  std::vector<LoadedPart> parts_;
  std::vector<nuoffset::Box3> bounds_;
  std::vector<double> voxels_;
  std::vector<size_t> estimates_;       ///< peak bytes as run: whole, or one tile's plan
  std::vector<size_t> wholeEstimates_;  ///< peak bytes of each part run whole (its work)
  size_t budget_ = 0;
  nuoffset::ScheduleStats schedule_;
  std::vector<std::unique_ptr<nuoffset::LayerSpool>> spools_;
  std::vector<nlohmann::json> partReports_;
  size_t layerCount_ = 0;
};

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
  return [f, &global] { return JobRun(*f, global).run(); };
}

}  // namespace cli
