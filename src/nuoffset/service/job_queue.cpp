#include "nuoffset/service/job_queue.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "nuoffset/errors.h"
#include "nuoffset/service/child_process.h"
#include "nuoffset/service/durable_files.h"

namespace nuoffset {

namespace fs = std::filesystem;

double unixSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

namespace {

/// The job's output folder as its process sees it (it runs in `jobs/ID/input`).
const std::string kWork = "../work";

void removeAll(const fs::path& p) {
  std::error_code ec;
  fs::remove_all(p, ec);
}

}  // namespace

/// The job report names its outputs as the process saw them ("../work/cube.stl"): as result
/// names ("cube.stl") instead.
void relativizeReport(const fs::path& file) {
  std::ifstream in(file);
  nlohmann::json rep = nlohmann::json::parse(in, nullptr, false);
  in.close();
  if (rep.is_discarded()) return;
  std::function<void(nlohmann::json&)> walk = [&](nlohmann::json& v) {
    if (v.is_string()) {
      std::string s = v.get<std::string>();
      if (s == kWork)
        v = ".";
      else if (s.rfind(kWork + "/", 0) == 0)
        v = s.substr(kWork.size() + 1);
    } else if (v.is_structured()) {
      for (auto& child : v) walk(child);
    }
  };
  walk(rep);
  writeFileDurably(file.string(), rep.dump(2) + "\n");
}

struct JobQueue::Impl {
  struct Running {
    std::unique_ptr<ChildProcess> child;
    size_t reserved = 0;
    JobProgressState progress;
    bool cancelRequested = false;
    bool drainStop = false;
    double progressScale = 1;               ///< 0.5 when an evaluation follows the job
    std::vector<std::string> evaluateArgs;  ///< the evaluate process ("" = none)
    std::thread monitor;
  };

  JobStore& store;
  JobQueueOptions options;
  mutable std::mutex mutex;
  std::condition_variable wake;
  std::deque<std::string> queue;
  std::map<std::string, std::unique_ptr<Running>> running;
  std::vector<std::thread> finishedMonitors;
  std::map<std::string, double> stageSeconds;
  size_t reserved = 0;
  bool draining = false, stopping = false;
  std::thread scheduler;

  Impl(JobStore& s, JobQueueOptions o) : store(s), options(std::move(o)) {}

  fs::path jobDir(const std::string& id) const { return fs::path(options.dataDir) / "jobs" / id; }

  void schedule() {
    std::unique_lock<std::mutex> lock(mutex);
    while (!stopping) {
      if (!draining) startWhatFits();
      if (options.keepSeconds > 0) forgetExpired();
      for (std::thread& t : finishedMonitors) t.join();
      finishedMonitors.clear();
      wake.wait_for(lock, std::chrono::milliseconds(500));
    }
    for (std::thread& t : finishedMonitors) t.join();
    finishedMonitors.clear();
  }

  /// Finished jobs past --keep-days: the row first (a crash then leaves only a folder, which
  /// the next start removes), then the folder.
  void forgetExpired() {
    try {
      for (const std::string& id : store.finishedBefore(unixSeconds() - options.keepSeconds)) {
        store.remove(id);
        removeAll(jobDir(id));
      }
    } catch (const std::exception&) {
      // The store is busy or the disk full: try again at the next pass.
    }
  }

  /// Start queued jobs, oldest first, while they fit (caller holds the lock). Children are
  /// started from this thread, which lives as long as the queue (their PDEATHSIG follows it).
  void startWhatFits() {
    for (auto it = queue.begin(); it != queue.end() && int(running.size()) < options.maxRunning;) {
      const std::optional<JobRecord> job = store.get(*it);
      if (!job || job->state != JobState::Queued) {
        it = queue.erase(it);
        continue;
      }
      const size_t need = size_t(job->estimateBytes);
      if (!running.empty() && reserved + need > options.memoryBudget) {
        ++it;
        continue;
      }
      it = queue.erase(it);
      start(*job, need);
    }
  }

  void start(const JobRecord& job, size_t need) {
    const fs::path dir = jobDir(job.id), work = dir / "work";
    removeAll(work);
    removeAll(dir / "results");
    auto r = std::make_unique<Running>();
    r->reserved = need;
    r->progress.started = unixSeconds();
    try {
      fs::create_directories(work / "svg");
      std::vector<std::string> argv = workerCommand(options.executable, need);
      for (const std::string& a :
           {std::string("job"), std::string("job.json"), std::string("-o"), kWork})
        argv.push_back(a);
      std::ifstream in(dir / "input" / "job.json");
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_object() && j.contains("layers")) {
        argv.push_back("--svg");
        argv.push_back(kWork + "/svg");
      }
      std::ifstream extra(dir / "input" / "service.json");
      const nlohmann::json service = nlohmann::json::parse(extra, nullptr, false);
      if (service.is_object() && service.contains("evaluate_args")) {
        r->evaluateArgs = workerCommand(options.executable, need);
        r->evaluateArgs.push_back("evaluate");
        for (const auto& a : service["evaluate_args"])
          r->evaluateArgs.push_back(a.get<std::string>());
        for (const std::string& a : {std::string("--report"), kWork + "/evaluation_report.json",
                                     std::string("--png"), kWork + "/accuracy.png"})
          r->evaluateArgs.push_back(a);
        r->progressScale = 0.5;
      }
      store.markRunning(job.id, r->progress.started);
      r->child = std::make_unique<ChildProcess>(argv, (dir / "input").string());
    } catch (const std::exception& e) {
      removeAll(work);
      try {
        store.markFailed(job.id, unixSeconds(), std::string("cannot start: ") + e.what(), "");
      } catch (const std::exception&) {
      }
      return;
    }
    Running* raw = r.get();
    reserved += need;
    running[job.id] = std::move(r);
    raw->monitor = std::thread([this, id = job.id, raw] { monitor(id, raw); });
  }

  /// Follow one job's process to its end, then file its outcome.
  void monitor(const std::string& id, Running* r) {
    auto onLine = [&](const std::string& line) {
      const nlohmann::json p = nlohmann::json::parse(line, nullptr, false);
      if (!p.is_object()) return;
      std::lock_guard<std::mutex> lock(mutex);
      r->progress.fraction = p.value("progress", r->progress.fraction) * r->progressScale;
      r->progress.stage = p.value("stage", r->progress.stage);
      r->progress.partsDone = p.value("parts_done", r->progress.partsDone);
      r->progress.parts = p.value("parts", r->progress.parts);
    };
    ChildExit exit = r->child->wait(onLine);
    bool cancel, drainStop;
    {
      std::lock_guard<std::mutex> lock(mutex);
      cancel = r->cancelRequested;
      drainStop = r->drainStop;
      // The accuracy picture, when asked for: `evaluate` over the same parts, a second
      // process (its PDEATHSIG follows this thread, which outlives it).
      if (exit.code == 0 && !cancel && !drainStop && !r->evaluateArgs.empty()) {
        r->progress.fraction = 0.5;
        r->progress.stage = "evaluate";
        try {
          r->child =
              std::make_unique<ChildProcess>(r->evaluateArgs, (jobDir(id) / "input").string());
        } catch (const std::exception& e) {
          exit = ChildExit{1, 0,
                           std::string("vdb_nuoffset: error: cannot start evaluate: ") + e.what()};
        }
      }
    }
    if (exit.code == 0 && !cancel && !drainStop && !r->evaluateArgs.empty()) {
      // evaluate reports stages, not an overall fraction: the stage is shown, the bar waits
      // at half way.
      exit = r->child->wait([&](const std::string& line) {
        const nlohmann::json p = nlohmann::json::parse(line, nullptr, false);
        if (!p.is_object() || !p.contains("stage") || !p["stage"].is_string()) return;
        std::lock_guard<std::mutex> lock(mutex);
        r->progress.stage = "evaluate: " + p["stage"].get<std::string>();
      });
      std::lock_guard<std::mutex> lock(mutex);
      cancel = r->cancelRequested;
      drainStop = r->drainStop;
    }
    const fs::path dir = jobDir(id), work = dir / "work";
    try {
      if (drainStop) {
        removeAll(work);
        store.markQueued(id);
      } else if (cancel) {
        removeAll(work);
        store.markCancelled(id, unixSeconds());
      } else if (exit.code == 0) {
        finishDone(id, work, dir / "results");
      } else {
        removeAll(work);  // frees the space first: a full disk must not stop the record
        const CliMessage m = lastCliMessage(exit.tail);
        std::string message = m.message;
        // Messages name files as the user named them, never by the server's folders.
        for (const std::string& p :
             {work.string() + "/", (dir / "input").string() + "/", kWork + "/"})
          for (size_t at; (at = message.find(p)) != std::string::npos;) message.erase(at, p.size());
        if (exit.signal)
          message = "the job's process was killed by signal " + std::to_string(exit.signal) +
                    (exit.signal == 9 ? " (out of memory?)" : "") +
                    (message.empty() ? "" : "; it last wrote: " + message);
        if (message.empty())
          message = "the job's process exited with code " + std::to_string(exit.code);
        store.markFailed(id, unixSeconds(), message, m.path);
      }
    } catch (const std::exception& e) {
      removeAll(work);
      removeAll(dir / "results");
      try {
        store.markFailed(id, unixSeconds(), e.what(), "");
      } catch (const std::exception&) {
        // The store itself failed (disk full): the job stays Running in it and is re-run at
        // the next start, from its stored inputs.
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    auto it = running.find(id);
    reserved -= it->second->reserved;
    finishedMonitors.push_back(std::move(it->second->monitor));
    running.erase(it);
    wake.notify_all();
  }

  /// Results flushed, checksummed, renamed into place, and only then recorded as Done.
  void finishDone(const std::string& id, const fs::path& work, const fs::path& results) {
    relativizeReport(work / "job_report.json");
    syncTree(work.string());
    const std::vector<StoredFile> files = checksumTree(work.string());
    std::map<std::string, double> stages;
    std::ifstream in(work / "job_report.json");
    const nlohmann::json rep = nlohmann::json::parse(in, nullptr, false);
    if (rep.is_object() && rep.contains("parts") && rep["parts"].is_array())
      for (const auto& p : rep["parts"])
        if (p.is_object() && p.contains("timings_seconds") && p["timings_seconds"].is_object())
          for (const auto& [stage, s] : p["timings_seconds"].items())
            if (s.is_number()) stages[stage] += s.get<double>();
    renameFolderDurably(work.string(), results.string());
    store.markDone(id, unixSeconds(), files);
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& [stage, s] : stages) stageSeconds[stage] += s;
  }
};

JobQueue::JobQueue(JobStore& store, JobQueueOptions options)
    : impl_(std::make_unique<Impl>(store, std::move(options))) {
  store.requeueInterrupted();
  for (const std::string& id : store.queuedIds()) impl_->queue.push_back(id);
  impl_->scheduler = std::thread([this] { impl_->schedule(); });
}

JobQueue::~JobQueue() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (auto& [id, r] : impl_->running) {
      r->drainStop = true;
      r->child->kill();
    }
  }
  // Monitors finish (their children are dead) and hand their threads to the scheduler.
  for (;;) {
    std::unique_lock<std::mutex> lock(impl_->mutex);
    if (impl_->running.empty()) break;
    impl_->wake.wait_for(lock, std::chrono::milliseconds(50));
  }
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stopping = true;
    impl_->wake.notify_all();
  }
  impl_->scheduler.join();
}

void JobQueue::enqueue(const std::string& id) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->queue.push_back(id);
  impl_->wake.notify_all();
}

JobQueue::CancelOutcome JobQueue::cancel(const std::string& id) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto it = impl_->running.find(id);
  if (it != impl_->running.end()) {
    it->second->cancelRequested = true;
    it->second->child->terminate();
    return CancelOutcome::Stopping;
  }
  const std::optional<JobRecord> job = impl_->store.get(id);
  if (!job) return CancelOutcome::NotFound;
  if (job->state != JobState::Queued) return CancelOutcome::AlreadyFinal;
  impl_->store.markCancelled(id, unixSeconds());
  for (auto q = impl_->queue.begin(); q != impl_->queue.end(); ++q)
    if (*q == id) {
      impl_->queue.erase(q);
      break;
    }
  return CancelOutcome::Cancelled;
}

std::optional<JobProgressState> JobQueue::progress(const std::string& id) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto it = impl_->running.find(id);
  if (it == impl_->running.end()) return std::nullopt;
  return it->second->progress;
}

QueueTotals JobQueue::totals() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  QueueTotals t;
  t.queued = impl_->queue.size();
  t.running = impl_->running.size();
  t.reservedBytes = impl_->reserved;
  t.stageSeconds = impl_->stageSeconds;
  return t;
}

void JobQueue::drain(double seconds) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(int64_t(std::max(0.0, seconds) * 1000));
  std::unique_lock<std::mutex> lock(impl_->mutex);
  impl_->draining = true;
  while (!impl_->running.empty() && std::chrono::steady_clock::now() < deadline)
    impl_->wake.wait_until(lock, deadline);
  for (auto& [id, r] : impl_->running) {
    r->drainStop = true;
    r->child->terminate();
  }
  while (!impl_->running.empty()) impl_->wake.wait_for(lock, std::chrono::milliseconds(50));
}

}  // namespace nuoffset
