#include "nuoffset/service/submission.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/service/child_process.h"
#include "nuoffset/service/durable_files.h"
#include "nuoffset/service/job_queue.h"

namespace nuoffset {

namespace fs = std::filesystem;
using nlohmann::json;

std::string heldMachineProfile(const std::string& dataDir, const std::string& name) {
  const fs::path held = fs::path(dataDir) / "machines" / (name + ".json");
  std::error_code ec;
  return fs::exists(held, ec) ? fs::absolute(held).string() : "";
}

std::vector<std::string> knownMachines(const std::string& dataDir) {
  std::set<std::string> names;
  for (const fs::path& dir :
       {fs::path(assetsDirectory()) / "machines", fs::path(dataDir) / "machines"}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().extension() == ".json") names.insert(e.path().stem().string());
  }
  return {names.begin(), names.end()};
}

namespace {

/// Parse with a cap on nesting: a too-deep document is refused before it is built.
json parseBounded(const std::string& text, const SubmissionLimits& limits) {
  if (text.size() > limits.maxJobJsonBytes)
    throw SubmissionError(413, "job: the job JSON is " + std::to_string(text.size()) +
                                   " bytes, more than the server's limit of " +
                                   std::to_string(limits.maxJobJsonBytes));
  const int maxDepth = limits.maxJsonDepth;
  json::parser_callback_t depthCheck = [maxDepth](int depth, json::parse_event_t, json&) {
    if (depth > maxDepth)
      throw SubmissionError(400, "job: the job JSON nests deeper than the server's limit of " +
                                     std::to_string(maxDepth) + " levels");
    return true;
  };
  try {
    json j = json::parse(text, depthCheck);
    if (!j.is_object()) throw SubmissionError(400, "job: the job JSON must be an object");
    return j;
  } catch (const json::parse_error& e) {
    throw SubmissionError(400, std::string("job: not valid JSON: ") + e.what());
  }
}

/// Checks the job's file references and rewrites what the server decides: the machine
/// (a server-held profile by its stored path), the output folder.
class JobRewriter {
 public:
  JobRewriter(const std::map<std::string, size_t>& uploads, const SubmissionLimits& limits)
      : uploads_(uploads), limits_(limits) {}

  void rewrite(json& j) {
    if (j.contains("machine")) machine(j["machine"]);
    j["output"] = "out";  // ignored: the server gives the process its own output folder
    if (j.contains("parts") && j["parts"].is_array()) {
      if (j["parts"].size() > limits_.maxParts)
        throw SubmissionError(400,
                              "job.json: parts: " + std::to_string(j["parts"].size()) +
                                  " parts, more than the server's limit of " +
                                  std::to_string(limits_.maxParts),
                              "parts");
      for (size_t i = 0; i < j["parts"].size(); ++i) {
        json& p = j["parts"][i];
        if (p.is_object() && p.contains("file"))
          uploadName(p["file"], "parts[" + std::to_string(i) + "].file");
      }
    }
    if (j.contains("layers") && j["layers"].is_object() && j["layers"].contains("file")) {
      const json& f = j["layers"]["file"];
      if (f.is_string() && !isSafeFileName(f.get<std::string>()))
        fail("layers.file", "'" + f.get<std::string>() +
                                "' is not a plain file name (letters, digits, '.', '_', '-', '+')");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw SubmissionError(400, "job.json: " + path + ": " + what, path);
  }
  /// A reference to an uploaded file: a safe name that was uploaded. Server paths never.
  void uploadName(const json& v, const std::string& path) const {
    if (!v.is_string()) return;  // the CLI's validation names the type
    const std::string name = v.get<std::string>();
    if (!isSafeFileName(name))
      fail(path, "'" + name +
                     "' is not an upload name: files are referred to by the name they were "
                     "uploaded under, never by a path");
    if (!uploads_.count(name)) fail(path, "'" + name + "' was not uploaded with the job");
  }
  void machineName(json& v, const std::string& path) const {
    if (!v.is_string()) return;
    const std::string name = v.get<std::string>();
    const std::vector<std::string> known = knownMachines(limits_.dataDir);
    if (!isSafeFileName(name) || !std::count(known.begin(), known.end(), name)) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(path, "unknown machine '" + name + "' (this server knows: " + list +
                     "; give other profiles inline)");
    }
    const std::string held = heldMachineProfile(limits_.dataDir, name);
    if (!held.empty()) v = held;
  }
  void machine(json& m) const {
    if (m.is_string()) return machineName(m, "machine");
    if (!m.is_object()) return;
    if (m.contains("profile")) machineName(m["profile"], "machine.profile");
    for (const char* key : {"calibration_table", "sampled_profiles"})
      if (m.contains(key)) uploadName(m[key], std::string("machine.") + key);
  }
  const std::map<std::string, size_t>& uploads_;
  const SubmissionLimits& limits_;
};

/// The service's own key "evaluate": true (taken out of the job, which the CLI validates) as
/// the arguments of an `evaluate` run over the same parts: the accuracy picture. It needs
/// what `evaluate` takes: a named machine, one mesh unit and one lift for all parts.
json evaluationArguments(json& job) {
  if (!job.contains("evaluate")) return json::array();
  const json flag = job["evaluate"];
  job.erase("evaluate");
  if (!flag.is_boolean())
    throw SubmissionError(400, "job.json: evaluate: must be true or false", "evaluate");
  if (!flag.get<bool>()) return json::array();
  auto refuse = [](const std::string& path, const std::string& what) {
    throw SubmissionError(400, "job.json: " + path + ": " + what + " (with \"evaluate\": true)",
                          path);
  };
  if (!job.contains("machine") || !job["machine"].is_string())
    refuse("machine", "the accuracy picture needs a machine by name (GET /v1/machines)");
  if (!job.contains("parts") || !job["parts"].is_array() || job["parts"].empty())
    return json::array();
  json files = json::array(), at = json::array();
  std::string rotate;
  for (size_t i = 0; i < job["parts"].size(); ++i) {
    const json& p = job["parts"][i];
    const std::string path = "parts[" + std::to_string(i) + "]";
    if (!p.is_object() || !p.contains("file") || !p["file"].is_string()) return json::array();
    for (const char* key : {"units", "voxel", "tolerance"})
      if (p.contains(key)) refuse(path + "." + key, "give it for the whole job instead");
    if (p.contains("lift"))
      refuse(path + ".lift", "the accuracy picture takes parts on the platform");
    if (!p.contains("at") || !p["at"].is_array() || p["at"].size() != 2 ||
        !p["at"][0].is_number() || !p["at"][1].is_number())
      refuse(path + ".at", "every part needs its place [x, y]");
    files.push_back(p["file"]);
    char text[80];
    std::snprintf(text, sizeof text, "%.17g,%.17g", p["at"][0].get<double>(),
                  p["at"][1].get<double>());
    at.push_back(text);
    std::snprintf(
        text, sizeof text, "%.17g",
        p.contains("rotate") && p["rotate"].is_number() ? p["rotate"].get<double>() : 0.0);
    rotate += (rotate.empty() ? "" : ",") + std::string(text);
  }
  json args = files;
  args.push_back("--machine");
  args.push_back(job["machine"]);
  for (const auto& a : at) {
    args.push_back("--at");
    args.push_back(a);
  }
  args.push_back("--rotate");
  args.push_back(rotate);
  for (const char* key : {"units", "voxel", "tolerance"})
    if (job.contains(key) && (job[key].is_string() || job[key].is_number())) {
      args.push_back(std::string("--") + key);
      args.push_back(job[key].is_string() ? job[key].get<std::string>() : job[key].dump());
    }
  return args;
}

/// The dry run's plan: every part's estimate and triangles, or the CLI's refusal.
struct Plan {
  size_t reservation = 0;
  int parts = 0;
};

Plan dryRun(const fs::path& dir, const SubmissionLimits& limits) {
  std::vector<std::string> argv = workerCommand(limits.executable, limits.memoryBudget);
  for (const char* a : {"job", "job.json", "--dry-run"}) argv.push_back(a);
  ChildProcess child(argv, dir.string());
  json plan;
  const ChildExit exit = child.wait([&](const std::string& line) {
    json j = json::parse(line, nullptr, false);
    if (j.is_object() && j.contains("plan")) plan = std::move(j["plan"]);
  });
  if (exit.code != 0 || !plan.is_object()) {
    const CliMessage m = lastCliMessage(exit.tail);
    throw SubmissionError(m.kind == "I/O error" ? 507 : 400,
                          m.message.empty() ? "the job could not be checked" : m.message, m.path);
  }
  Plan p;
  size_t sum = 0, largest = 0;
  const json& parts = plan.value("parts", json::array());
  for (size_t i = 0; i < parts.size(); ++i) {
    const size_t bytes = parts[i].value("estimated_bytes", size_t(0));
    const size_t triangles = parts[i].value("triangles", size_t(0));
    if (triangles > limits.maxTriangles)
      throw SubmissionError(
          400,
          "job.json: parts[" + std::to_string(i) + "]: the mesh has " + std::to_string(triangles) +
              " triangles, more than the server's limit of " + std::to_string(limits.maxTriangles),
          "parts[" + std::to_string(i) + "]");
    sum += bytes;
    largest = std::max(largest, bytes);
  }
  p.parts = int(parts.size());
  p.reservation = std::max(largest, std::min(sum, limits.memoryBudget));
  return p;
}

}  // namespace

struct IncomingSubmission::Impl {
  const SubmissionLimits& limits;
  std::string id = randomId128();
  fs::path incoming;
  std::string jobText;
  bool haveJob = false, inJob = false, accepted = false;
  std::map<std::string, size_t> names;
  int fd = -1;
  std::string current;  ///< the file being written

  explicit Impl(const SubmissionLimits& l)
      : limits(l), incoming(fs::path(l.dataDir) / "incoming" / id) {}

  void closeCurrent() {
    if (fd < 0) return;
    const int f = fd;
    fd = -1;
    if (::fsync(f) != 0 || ::close(f) != 0)
      throw SubmissionError(
          507, "the server cannot store the upload '" + current + "': " + std::strerror(errno));
  }
};

IncomingSubmission::IncomingSubmission(const SubmissionLimits& limits)
    : impl_(std::make_unique<Impl>(limits)) {
  std::error_code ec;
  fs::create_directories(impl_->incoming, ec);
  if (ec) throw SubmissionError(507, "the server cannot store the job: " + ec.message());
}

IncomingSubmission::~IncomingSubmission() {
  if (impl_->fd >= 0) ::close(impl_->fd);
  std::error_code ec;
  if (!impl_->accepted) fs::remove_all(impl_->incoming, ec);
}

void IncomingSubmission::beginPart(const std::string& field, const std::string& filename) {
  Impl& m = *impl_;
  m.closeCurrent();
  m.inJob = field == "job";
  if (m.inJob) {
    if (m.haveJob) throw SubmissionError(400, "the 'job' field is given twice");
    m.haveJob = true;
    return;
  }
  const std::string n = filename.empty() ? field : filename;
  if (n.find('\0') != std::string::npos)
    throw SubmissionError(400, "upload: a file name contains a NUL byte");
  if (!isSafeFileName(n) || n == "job.json" || n == "service.json")
    throw SubmissionError(400, "upload '" + n +
                                   "': not a plain file name (1-128 letters, digits, '.', '_', "
                                   "'-', '+'; no path, no leading '.'; not job.json)");
  if (!m.names.emplace(n, m.names.size()).second)
    throw SubmissionError(400, "upload '" + n + "': uploaded twice");
  m.current = n;
  m.fd = ::open((m.incoming / n).c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (m.fd < 0)
    throw SubmissionError(
        507, "the server cannot store the upload '" + n + "': " + std::strerror(errno));
}

void IncomingSubmission::append(const char* data, size_t size) {
  Impl& m = *impl_;
  if (m.inJob) {
    if (m.jobText.size() + size > m.limits.maxJobJsonBytes)
      throw SubmissionError(413, "job: the job JSON is larger than the server's limit of " +
                                     std::to_string(m.limits.maxJobJsonBytes) + " bytes");
    m.jobText.append(data, size);
    return;
  }
  if (m.fd < 0) return;  // bytes before any part (the preamble)
  if (!writeAll(m.fd, data, size))
    throw SubmissionError(
        507, "the server cannot store the upload '" + m.current + "': " + std::strerror(errno));
}

JobRecord IncomingSubmission::accept() {
  Impl& m = *impl_;
  m.closeCurrent();
  if (!m.haveJob) throw SubmissionError(400, "missing the 'job' field (the job JSON)");
  json job = parseBounded(m.jobText, m.limits);
  JobRewriter(m.names, m.limits).rewrite(job);
  const json evaluateArgs = evaluationArguments(job);

  JobRecord r;
  r.id = m.id;
  r.created = unixSeconds();
  r.state = JobState::Queued;
  r.name = job.contains("parts") && job["parts"].is_array() && !job["parts"].empty() &&
                   job["parts"][0].is_object() && job["parts"][0].contains("file") &&
                   job["parts"][0]["file"].is_string()
               ? job["parts"][0]["file"].get<std::string>()
               : "job";
  const fs::path jobDir = fs::path(m.limits.dataDir) / "jobs" / r.id;
  std::error_code ec;
  try {
    writeFileDurably((m.incoming / "job.json").string(), job.dump(2) + "\n");
    if (!evaluateArgs.empty())
      writeFileDurably((m.incoming / "service.json").string(),
                       json{{"evaluate_args", evaluateArgs}}.dump(2) + "\n");
    syncFolder(m.incoming.string());
    const Plan plan = dryRun(m.incoming, m.limits);
    r.parts = plan.parts;
    // The evaluation compensates twice and predicts both: its own check refuses what does
    // not fit; reserve twice the job's estimate for it.
    r.estimateBytes =
        evaluateArgs.empty()
            ? plan.reservation
            : std::min(2 * plan.reservation, std::max(plan.reservation, m.limits.memoryBudget));
    fs::create_directories(jobDir);
    renameFolderDurably(m.incoming.string(), (jobDir / "input").string());
    syncFolder(jobDir.parent_path().string());
    m.accepted = true;
  } catch (const SubmissionError&) {
    fs::remove_all(jobDir, ec);
    throw;
  } catch (const std::exception& e) {  // IoError, filesystem_error: the disk
    fs::remove_all(jobDir, ec);
    throw SubmissionError(507, std::string("the server cannot store the job: ") + e.what());
  }
  return r;
}

}  // namespace nuoffset
