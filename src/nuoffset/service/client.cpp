#include "nuoffset/service/client.h"

#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "nuoffset/atomic_file.h"
#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"
#include "nuoffset/service/durable_files.h"
#include "nuoffset/service/token_file.h"

namespace nuoffset {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string firstToken(const std::string& file) {
  return file.empty() ? "" : readTokenFile(file).front();
}

/// The job's files, each uploaded once under a unique plain name.
class Uploads {
 public:
  explicit Uploads(fs::path base) : base_(std::move(base)) {}
  /// The upload name for the file @a ref (relative to the job file) at JSON @a path.
  std::string add(const std::string& ref, const std::string& path) {
    const fs::path file = fs::path(ref).is_absolute() ? fs::path(ref) : base_ / ref;
    const std::string key = fs::weakly_canonical(file).string();
    if (auto it = byPath_.find(key); it != byPath_.end()) return it->second;
    if (!fs::is_regular_file(file)) throw BadInput(path + ": '" + ref + "' is not a file");
    std::string name = sanitize(file.filename().string());
    for (int k = 2; taken_.count(name); ++k)
      name = sanitize(file.stem().string()) + "_" + std::to_string(k) + file.extension().string();
    taken_.insert({name, key});
    byPath_[key] = name;
    httplib::MultipartFormData item;
    item.name = name;
    item.content = detail::readTextFile(file.string(), "upload");
    item.filename = name;
    item.content_type = "application/octet-stream";
    items_.push_back(std::move(item));
    return name;
  }
  httplib::MultipartFormDataItems& items() { return items_; }

 private:
  static std::string sanitize(std::string n) {
    for (char& c : n)
      if (!(std::isalnum((unsigned char)c) || c == '.' || c == '_' || c == '-' || c == '+'))
        c = '_';
    while (!n.empty() && n[0] == '.') n.erase(0, 1);
    return n.empty() ? "file" : n.substr(0, 120);
  }
  fs::path base_;
  std::map<std::string, std::string> byPath_, taken_;
  httplib::MultipartFormDataItems items_;
};

[[noreturn]] void unreachable(const std::string& server, httplib::Error e) {
  throw IoError(server + ": " + httplib::to_string(e));
}

/// The server's message of a refusal.
std::string serverMessage(const httplib::Result& r) {
  const json j = json::parse(r->body, nullptr, false);
  if (j.is_object() && j.contains("error") && j["error"].is_string()) return j["error"];
  return "HTTP " + std::to_string(r->status);
}

}  // namespace

SubmitOutcome submitJob(const SubmitOptions& o,
                        const std::function<void(const std::string&, double)>& onProgress) {
  json job;
  try {
    job = json::parse(detail::readTextFile(o.jobFile, "job file"));
  } catch (const json::parse_error& e) {
    throw BadInput(o.jobFile + ": not valid JSON: " + e.what());
  }
  if (!job.is_object()) throw BadInput(o.jobFile + ": a job file is a JSON object");
  const fs::path base = fs::path(o.jobFile).parent_path();
  Uploads uploads(base);
  if (job.contains("parts") && job["parts"].is_array())
    for (size_t i = 0; i < job["parts"].size(); ++i) {
      json& p = job["parts"][i];
      if (p.is_object() && p.contains("file") && p["file"].is_string()) {
        if (!p.contains("name")) p["name"] = fs::path(p["file"].get<std::string>()).stem().string();
        p["file"] = uploads.add(p["file"], o.jobFile + ": parts[" + std::to_string(i) + "].file");
      }
    }
  if (job.contains("machine")) {
    json& m = job["machine"];
    // A profile file is sent inline, with the table it names uploaded.
    if (m.is_string() && fs::path(m.get<std::string>()).extension() == ".json") {
      const fs::path file = base / m.get<std::string>();
      m = json::parse(detail::readTextFile(file.string(), "machine profile"), nullptr, false);
      if (!m.is_object()) throw BadInput(file.string() + ": not a JSON object");
      // A profile's table is relative to the profile's folder.
      for (const char* key : {"calibration_table", "sampled_profiles"})
        if (m.contains(key) && m[key].is_string() &&
            fs::path(m[key].get<std::string>()).is_relative())
          m[key] = fs::absolute(file.parent_path() / m[key].get<std::string>()).string();
    }
    if (m.is_object())
      for (const char* key : {"calibration_table", "sampled_profiles"})
        if (m.contains(key) && m[key].is_string())
          m[key] = uploads.add(m[key], o.jobFile + ": machine." + key);
  }
  httplib::MultipartFormData jobItem;
  jobItem.name = "job";
  jobItem.content = job.dump();
  jobItem.filename = "job.json";
  jobItem.content_type = "application/json";
  uploads.items().push_back(std::move(jobItem));

  httplib::Client http(o.server);
  http.set_read_timeout(300, 0);
  http.set_write_timeout(300, 0);
  httplib::Headers headers;
  const std::string token = firstToken(o.tokenFile);
  if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);

  auto posted = http.Post("/v1/jobs", headers, uploads.items());
  if (!posted) unreachable(o.server, posted.error());
  if (posted->status != 201)
    throw BadInput(o.jobFile + ": the server refused the job (HTTP " +
                   std::to_string(posted->status) + "): " + serverMessage(posted));
  json state = json::parse(posted->body);
  SubmitOutcome out;
  out.id = state.value("id", "");
  out.state = state.value("state", "");
  if (!o.wait && o.outputDir.empty()) return out;

  for (;;) {
    auto r = http.Get("/v1/jobs/" + out.id, headers);
    if (!r) unreachable(o.server, r.error());
    if (r->status != 200) throw IoError(o.server + ": job " + out.id + ": " + serverMessage(r));
    state = json::parse(r->body);
    out.state = state.value("state", "");
    if (onProgress) onProgress(out.state, state.value("progress", 0.0));
    if (out.state != "queued" && out.state != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(int(o.pollSeconds * 1000)));
  }
  if (out.state == "failed" && state["error"].is_object())
    out.error = state["error"].value("error", "");
  if (out.state != "done" || o.outputDir.empty()) return out;

  auto listed = http.Get("/v1/jobs/" + out.id + "/files", headers);
  if (!listed) unreachable(o.server, listed.error());
  const json files = json::parse(listed->body).value("files", json::array());
  for (const json& f : files) {
    const std::string name = f.value("name", "");
    fs::path target = fs::path(o.outputDir);
    for (const auto& seg : fs::path(name)) {
      if (!isSafeFileName(seg.string()))
        throw IoError(o.server + ": job " + out.id + ": refusing the file name '" + name + "'");
      target /= seg;
    }
    fs::create_directories(target.parent_path());
    TemporaryFile tmp(target.string(), "download");
    auto r =
        http.Get("/v1/jobs/" + out.id + "/files/" + name, headers, [&](const char* data, size_t n) {
          tmp.out().write(data, std::streamsize(n));
          return bool(tmp.out());
        });
    if (!r) unreachable(o.server, r.error());
    if (r->status != 200)
      throw IoError(target.string() + ": download failed (HTTP " + std::to_string(r->status) + ")");
    tmp.close();
    if (sha256OfFile(tmp.temporaryPath()) != f.value("sha256", ""))
      throw IoError(target.string() + ": the download does not match the server's SHA-256");
    tmp.commit();
    ++out.filesDownloaded;
  }
  return out;
}

}  // namespace nuoffset
