#include "nuoffset/service/server.h"

#include <httplib.h>
#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"
#include "nuoffset/machine/machine_profile.h"
#include "nuoffset/memory.h"
#include "nuoffset/service/durable_files.h"
#include "nuoffset/service/job_queue.h"
#include "nuoffset/service/job_store.h"
#include "nuoffset/service/submission.h"
#include "nuoffset/service/token_file.h"

namespace nuoffset {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Digest = std::array<unsigned char, SHA256_DIGEST_LENGTH>;

Digest digestOf(const std::string& s) {
  Digest d;
  SHA256(reinterpret_cast<const unsigned char*>(s.data()), s.size(), d.data());
  return d;
}

/// Bearer tokens, kept as SHA-256 digests and compared in constant time (CRYPTO_memcmp over
/// fixed-size digests, every token tried), so neither content nor length leaks by timing.
class TokenCheck {
 public:
  explicit TokenCheck(const std::string& file) {
    if (file.empty()) return;
    for (const std::string& token : readTokenFile(file)) {
      if (token.size() < 16)
        throw BadInput(file + ": a token is shorter than 16 characters; use long random tokens");
      digests_.push_back(digestOf(token));
    }
  }
  bool enabled() const { return !digests_.empty(); }
  bool accepts(const std::string& authorization) const {
    if (!enabled()) return true;
    static const std::string kScheme = "Bearer ";
    if (authorization.size() <= kScheme.size() || authorization.compare(0, kScheme.size(), kScheme))
      return false;
    const Digest given = digestOf(authorization.substr(kScheme.size()));
    int match = 0;
    for (const Digest& d : digests_) match |= CRYPTO_memcmp(d.data(), given.data(), d.size()) == 0;
    return match != 0;
  }

 private:
  std::vector<Digest> digests_;
};

bool isLoopback(const std::string& host) {
  return host == "127.0.0.1" || host == "::1" || host == "localhost" || host.rfind("127.", 0) == 0;
}

void sendError(httplib::Response& res, int status, const std::string& message,
               const std::string& path = "") {
  res.status = status;
  res.set_content(
      json{{"error", message}, {"path", path.empty() ? json(nullptr) : json(path)}}.dump() + "\n",
      "application/json");
}

void sendJson(httplib::Response& res, const json& body, int status = 200) {
  res.status = status;
  res.set_content(body.dump(2) + "\n", "application/json");
}

std::string contentType(const std::string& name) {
  const std::string ext = fs::path(name).extension().string();
  static const std::map<std::string, std::string> kTypes = {
      {".json", "application/json"},
      {".stl", "model/stl"},
      {".3mf", "model/3mf"},
      {".vdb", "application/octet-stream"},
      {".cli", "application/octet-stream"},
      {".slc", "application/octet-stream"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".csv", "text/csv"}};
  auto it = kTypes.find(ext);
  return it == kTypes.end() ? "application/octet-stream" : it->second;
}

/// The service: routes over the store and the queue.
class Service {
 public:
  explicit Service(const ServeOptions& o)
      : o_(o),
        tokens_(o.tokenFile),
        store_(
            (fs::create_directories(o.dataDir), (fs::path(o.dataDir) / "store.sqlite").string())),
        budget_(memoryBudgetOrDefault(o.memoryBudget)),
        limits_{o.dataDir,      o.executable,   budget_, o.maxParts,
                o.maxTriangles, o.maxJsonDepth, 1u << 20},
        queue_(store_,
               JobQueueOptions{o.dataDir, o.executable, budget_, o.maxRunning, o.keepDays * 86400}),
        webDir_(o.webDir.empty() ? (fs::path(assetsDirectory()) / "web").string() : o.webDir) {
    cleanIncoming();
    routes();
  }

  httplib::Server& http() { return http_; }
  JobQueue& queue() { return queue_; }
  /// From now on new jobs are refused (503) while the running ones finish.
  void startDraining() { draining_ = true; }
  size_t budget() const { return budget_; }

 private:
  /// Uploads that never became jobs (the server died while storing them).
  void cleanIncoming() {
    std::error_code ec;
    fs::remove_all(fs::path(o_.dataDir) / "incoming", ec);
    fs::create_directories(fs::path(o_.dataDir) / "incoming");
    fs::create_directories(fs::path(o_.dataDir) / "jobs");
    for (const auto& e : fs::directory_iterator(fs::path(o_.dataDir) / "jobs", ec))
      if (!store_.get(e.path().filename().string())) fs::remove_all(e.path(), ec);
  }

  void routes() {
    http_.set_payload_max_length(o_.maxUploadBytes);
    // Polling clients hold keep-alive connections; a submission holds its thread through the
    // dry run. 32 threads keep GETs answered while uploads are checked.
    http_.new_task_queue = [] { return new httplib::ThreadPool(32); };
    http_.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      const bool api = req.path.rfind("/v1/", 0) == 0 || req.path == "/metrics";
      if (api && !tokens_.accepts(req.get_header_value("Authorization"))) {
        res.set_header("WWW-Authenticate", "Bearer");
        sendError(res, 401, "missing or wrong bearer token (Authorization: Bearer TOKEN)");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    http_.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      if (res.status == 413)
        sendError(res, 413, "the request is larger than the server's upload limit (--max-upload)");
      else if (res.status == 404)
        sendError(res, 404, "no route " + req.method + " " + req.path);
      else
        sendError(res, res.status, "HTTP " + std::to_string(res.status));
    });
    http_.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
          try {
            std::rethrow_exception(ep);
          } catch (const std::exception& e) {
            sendError(res, 500, std::string("internal error: ") + e.what());
          } catch (...) {
            sendError(res, 500, "internal error");
          }
        });
    if (!o_.quiet)
      http_.set_logger([](const httplib::Request& req, const httplib::Response& res) {
        std::fprintf(stderr, "serve: %s %s %d\n", req.method.c_str(), req.path.c_str(), res.status);
      });

    http_.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
      sendJson(res, {{"status", "ok"}});
    });
    for (const char* page : {"/", "/index.html", "/app.js", "/style.css"})
      http_.Get(page, [this](const httplib::Request& req, httplib::Response& res) {
        webFile(req.path == "/" ? "index.html" : req.path.substr(1), res);
      });
    http_.Post("/v1/jobs",
               [this](const httplib::Request& req, httplib::Response& res,
                      const httplib::ContentReader& reader) { submit(req, res, reader); });
    http_.Get("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) {
      size_t limit = 200;
      if (req.has_param("limit"))
        limit = std::clamp<size_t>(std::atoi(req.get_param_value("limit").c_str()), 1, 10000);
      json list = json::array();
      for (const JobRecord& r : store_.list(limit)) list.push_back(jobJson(r));
      sendJson(res, {{"jobs", list}});
    });
    static const std::string kId = "([0-9a-f]{32})";
    http_.Get("/v1/jobs/" + kId, [this](const httplib::Request& req, httplib::Response& res) {
      const auto job = store_.get(req.matches[1]);
      if (!job) return sendError(res, 404, "no job " + std::string(req.matches[1]));
      sendJson(res, jobJson(*job));
    });
    http_.Delete("/v1/jobs/" + kId, [this](const httplib::Request& req, httplib::Response& res) {
      const std::string id = req.matches[1];
      switch (queue_.cancel(id)) {
        case JobQueue::CancelOutcome::NotFound:
          return sendError(res, 404, "no job " + id);
        case JobQueue::CancelOutcome::AlreadyFinal: {
          const auto job = store_.get(id);
          return sendError(res, 409,
                           "job " + id + " is " + jobStateName(job->state) + "; nothing to cancel");
        }
        case JobQueue::CancelOutcome::Cancelled:
        case JobQueue::CancelOutcome::Stopping: {
          const auto job = store_.get(id);
          json body = jobJson(*job);
          sendJson(res, body, 202);
        }
      }
    });
    http_.Get(
        "/v1/jobs/" + kId + "/files", [this](const httplib::Request& req, httplib::Response& res) {
          const auto job = store_.get(req.matches[1]);
          if (!job) return sendError(res, 404, "no job " + std::string(req.matches[1]));
          json files = json::array();
          for (const StoredFile& f : job->files)
            files.push_back({{"name", f.name},
                             {"size", f.size},
                             {"sha256", f.sha256},
                             {"url", "/v1/jobs/" + job->id + "/files/" + f.name}});
          sendJson(res, {{"id", job->id}, {"state", jobStateName(job->state)}, {"files", files}});
        });
    http_.Get("/v1/jobs/" + kId + "/files/(.+)",
              [this](const httplib::Request& req, httplib::Response& res) { download(req, res); });
    http_.Get("/v1/machines", [this](const httplib::Request&, httplib::Response& res) {
      json list = json::array();
      for (const std::string& name : knownMachines(o_.dataDir)) {
        const std::string held = heldMachineProfile(o_.dataDir, name);
        try {
          const MachineProfile m = loadMachineProfile(held.empty() ? name : held);
          list.push_back({{"name", name},
                          {"description", m.description},
                          {"unit", unitName(m.unit)},
                          {"platform", {m.platformX, m.platformY}},
                          {"layer_thickness", m.layerThickness},
                          {"calibrated", !m.calibrationTable.empty() || !m.sampledProfiles.empty()},
                          {"held_by_server", !held.empty()}});
        } catch (const std::exception& e) {
          list.push_back({{"name", name}, {"error", e.what()}});
        }
      }
      sendJson(res, {{"machines", list}});
    });
    http_.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
      res.set_content(metrics(), "text/plain; version=0.0.4");
    });
  }

  void webFile(const std::string& name, httplib::Response& res) {
    try {
      res.set_content(detail::readTextFile((fs::path(webDir_) / name).string(), "web page"),
                      contentType(name));
    } catch (const std::exception& e) {
      sendError(res, 500, e.what());
    }
  }

  void submit(const httplib::Request& req, httplib::Response& res,
              const httplib::ContentReader& reader) {
    if (draining_) {
      res.set_header("Retry-After", "60");
      return sendError(res, 503, "the server is shutting down; submit again when it is back");
    }
    if (queue_.totals().queued >= o_.maxQueue) {
      res.set_header("Retry-After", "30");
      return sendError(
          res, 429,
          "the queue is full (" + std::to_string(o_.maxQueue) + " jobs waiting); retry later");
    }
    if (!req.is_multipart_form_data())
      return sendError(res, 400,
                       "POST /v1/jobs takes multipart/form-data: a 'job' field (the job JSON) and "
                       "the mesh files it names");
    try {
      IncomingSubmission in(limits_);
      std::optional<SubmissionError> refused;
      // The parts go to disk as they arrive; a refusal stops the reading.
      const bool read = reader(
          [&](const httplib::MultipartFormData& part) {
            try {
              in.beginPart(part.name, part.filename);
              return true;
            } catch (const SubmissionError& e) {
              refused = e;
              return false;
            }
          },
          [&](const char* data, size_t size) {
            try {
              in.append(data, size);
              return true;
            } catch (const SubmissionError& e) {
              refused = e;
              return false;
            }
          });
      if (refused) throw *refused;
      if (!read) {
        if (res.status == 413) return;  // over --max-upload: the error handler answers
        return sendError(res, 400, "the upload was cut short or is not valid multipart");
      }
      JobRecord r = in.accept();
      try {
        store_.insert(r);
      } catch (const IoError& e) {
        std::error_code ec;
        fs::remove_all(fs::path(o_.dataDir) / "jobs" / r.id, ec);
        return sendError(res, 507, std::string("the server cannot store the job: ") + e.what());
      }
      queue_.enqueue(r.id);
      res.set_header("Location", "/v1/jobs/" + r.id);
      sendJson(res, jobJson(r), 201);
    } catch (const SubmissionError& e) {
      sendError(res, e.status(), e.what(), e.path());
    }
  }

  void download(const httplib::Request& req, httplib::Response& res) {
    const std::string id = req.matches[1], name = req.matches[2];
    const auto job = store_.get(id);
    if (!job) return sendError(res, 404, "no job " + id);
    const auto it = std::find_if(job->files.begin(), job->files.end(),
                                 [&](const StoredFile& f) { return f.name == name; });
    if (it == job->files.end())
      return sendError(res, 404,
                       "job " + id + " has no file '" + name + "'" +
                           (job->state == JobState::Done ? "" : " (it is not done)"));
    // cpp-httplib 0.11 answers a range past the end with a broken length: 416 here instead.
    for (const auto& [first, last] : req.ranges)
      if ((first >= 0 && uint64_t(first) >= it->size) || (first < 0 && last == 0) ||
          (first >= 0 && last >= 0 && last < first)) {
        res.set_header("Content-Range", "bytes */" + std::to_string(it->size));
        return sendError(
            res, 416,
            "the range is outside '" + name + "' (" + std::to_string(it->size) + " bytes)");
      }
    const fs::path path = fs::path(o_.dataDir) / "jobs" / id / "results" / it->name;
    auto file = std::make_shared<std::ifstream>(path, std::ios::binary);
    if (!*file) return sendError(res, 500, "job " + id + ": '" + name + "' cannot be read");
    res.set_header("ETag", "\"" + it->sha256 + "\"");
    res.set_header("Content-Disposition",
                   "attachment; filename=\"" + fs::path(it->name).filename().string() + "\"");
    res.set_content_provider(size_t(it->size), contentType(name),
                             [file](size_t offset, size_t length, httplib::DataSink& sink) {
                               std::vector<char> buf(std::min<size_t>(length, 1 << 20));
                               file->clear();
                               file->seekg(std::streamoff(offset));
                               file->read(buf.data(), std::streamsize(buf.size()));
                               const std::streamsize n = file->gcount();
                               if (n <= 0) return false;
                               sink.write(buf.data(), size_t(n));
                               return true;
                             });
  }

  json jobJson(const JobRecord& r) const {
    json j = {{"id", r.id},
              {"name", r.name},
              {"state", jobStateName(r.state)},
              {"parts", r.parts},
              {"created", r.created},
              {"started", r.started > 0 ? json(r.started) : json(nullptr)},
              {"finished", r.finished > 0 ? json(r.finished) : json(nullptr)},
              {"attempts", r.attempts},
              {"memory_reserved_bytes", r.estimateBytes},
              {"url", "/v1/jobs/" + r.id},
              {"files_url", "/v1/jobs/" + r.id + "/files"}};
    double progress = r.state == JobState::Done ? 1.0 : 0.0;
    json stage = nullptr, estimate = nullptr;
    const double now = unixSeconds();
    double elapsed = r.started > 0 ? (r.finished > 0 ? r.finished : now) - r.started : 0;
    if (r.state == JobState::Running) {
      if (const auto p = queue_.progress(r.id)) {
        progress = p->fraction;
        stage = p->stage.empty() ? json(nullptr) : json(p->stage);
        j["parts_done"] = p->partsDone;
        if (progress > 0.02) estimate = elapsed * (1 - progress) / progress;
      }
    }
    j["progress"] = progress;
    j["stage"] = stage;
    j["elapsed_seconds"] = elapsed;
    j["remaining_seconds_estimate"] = estimate;
    j["error"] = r.error.empty()
                     ? json(nullptr)
                     : json{{"error", r.error},
                            {"path", r.errorPath.empty() ? json(nullptr) : json(r.errorPath)}};
    return j;
  }

  std::string metrics() const {
    const StoreTotals t = store_.totals();
    const QueueTotals q = queue_.totals();
    std::ostringstream m;
    m.precision(15);
    auto gauge = [&](const char* name, const char* help, double v) {
      m << "# HELP " << name << ' ' << help << "\n# TYPE " << name << " gauge\n"
        << name << ' ' << v << '\n';
    };
    gauge("nuoffset_queue_length", "Jobs waiting to run.", double(q.queued));
    gauge("nuoffset_jobs_running", "Jobs running now.", double(q.running));
    gauge("nuoffset_memory_reserved_bytes", "Memory reserved by the running jobs.",
          double(q.reservedBytes));
    gauge("nuoffset_memory_budget_bytes", "The server's memory budget for jobs.", double(budget_));
    gauge("nuoffset_result_bytes", "Bytes of stored results of finished jobs.",
          double(t.resultBytes));
    gauge("nuoffset_process_peak_rss_bytes", "The server process's peak resident memory.",
          double(peakRssBytes()));
    m << "# HELP nuoffset_jobs Jobs in the store by state.\n# TYPE nuoffset_jobs gauge\n";
    for (JobState s : {JobState::Queued, JobState::Running, JobState::Done, JobState::Failed,
                       JobState::Cancelled}) {
      auto it = t.jobs.find(s);
      m << "nuoffset_jobs{state=\"" << jobStateName(s) << "\"} "
        << (it == t.jobs.end() ? 0 : it->second) << '\n';
    }
    m << "# HELP nuoffset_stage_seconds_total Wall seconds of pipeline stages of jobs finished "
         "since the server started.\n# TYPE nuoffset_stage_seconds_total counter\n";
    for (const auto& [stage, s] : q.stageSeconds)
      m << "nuoffset_stage_seconds_total{stage=\"" << stage << "\"} " << s << '\n';
    return m.str();
  }

  const ServeOptions& o_;
  TokenCheck tokens_;
  JobStore store_;
  size_t budget_;
  SubmissionLimits limits_;
  JobQueue queue_;
  std::string webDir_;
  httplib::Server http_;
  std::atomic<bool> draining_{false};
};

}  // namespace

void serve(const ServeOptions& options) {
  if (options.tokenFile.empty() && !isLoopback(options.bind))
    throw BadInput("--bind " + options.bind +
                   ": without --token-file the server binds only to loopback (127.0.0.1 or ::1)");
  if (options.dataDir.empty()) throw BadInput("--data: give the service's data folder");
  // SIGTERM and SIGINT go to one thread that drains; every other thread blocks them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  ::signal(SIGPIPE, SIG_IGN);

  ServeOptions o = options;
  if (o.executable.empty()) o.executable = fs::read_symlink("/proc/self/exe").string();
  std::error_code ec;
  fs::create_directories(o.dataDir, ec);
  if (ec) throw IoError(o.dataDir + ": cannot create the data folder: " + ec.message());
  Service service(o);
  httplib::Server& http = service.http();
  // cpp-httplib listens with a backlog of 5: many clients connecting at once would wait for
  // SYN retransmits (a second each). Keep the listening socket and listen again with more.
  int listenFd = -1;
  http.set_socket_options([&listenFd](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    listenFd = sock;
  });
  int port = o.port;
  if (port == 0) {
    port = http.bind_to_any_port(o.bind);
    if (port < 0) throw IoError("--bind " + o.bind + ": cannot listen");
  } else if (!http.bind_to_port(o.bind, port)) {
    throw IoError("--bind " + o.bind + " --port " + std::to_string(port) +
                  ": cannot listen (in use, or not an address of this machine)");
  }
  if (listenFd >= 0) ::listen(listenFd, SOMAXCONN);
  // The start line (scripts and tests read the port from it).
  std::fprintf(stderr, "serve: listening on http://%s:%d/ (data %s, memory budget %.2f GiB%s)\n",
               o.bind.c_str(), port, o.dataDir.c_str(), double(service.budget()) / double(1 << 30),
               o.tokenFile.empty() ? ", no token: loopback only" : "");
  std::fflush(stderr);

  std::atomic<bool> listening{true}, signalled{false};
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    if (!listening) return;  // woken by serve() itself: the listener had failed
    signalled = true;
    std::fprintf(stderr, "serve: %s: draining (no new job starts; running ones get %g s)\n",
                 sig == SIGTERM ? "SIGTERM" : "SIGINT", o.drainSeconds);
    service.startDraining();
    service.queue().drain(o.drainSeconds);
    http.stop();
  });
  const bool listened = http.listen_after_bind();
  listening = false;
  if (!signalled) pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  if (!listened && !signalled)
    throw IoError("--port " + std::to_string(port) + ": the listener failed");
  std::fprintf(stderr, "serve: stopped\n");
}

}  // namespace nuoffset
