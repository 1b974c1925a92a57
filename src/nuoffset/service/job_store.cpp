#include "nuoffset/service/job_store.h"

#include <sqlite3.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "nuoffset/errors.h"

namespace nuoffset {

const char* jobStateName(JobState state) {
  switch (state) {
    case JobState::Queued:
      return "queued";
    case JobState::Running:
      return "running";
    case JobState::Done:
      return "done";
    case JobState::Failed:
      return "failed";
    case JobState::Cancelled:
      return "cancelled";
  }
  return "unknown";
}

namespace {

JobState stateFromInt(int v) {
  return v >= 0 && v <= 4 ? JobState(v) : JobState::Failed;
}

/// One prepared statement, finalized on scope exit; binds by position from 1.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql, const std::string& where) : db_(db), where_(where) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) fail("prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement& bind(int i, const std::string& s) {
    sqlite3_bind_text(stmt_, i, s.data(), int(s.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Statement& bind(int i, int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  /// Step once: true while a row is available.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc != SQLITE_DONE) fail("step");
    return false;
  }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(stmt_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }

 private:
  [[noreturn]] void fail(const char* what) const {
    throw IoError(where_ + ": job store " + what + " failed: " + sqlite3_errmsg(db_));
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string where_;
};

constexpr const char* kColumns =
    "id, name, state, created, started, finished, parts, estimate_bytes, attempts, error, "
    "error_path, files";

JobRecord readRow(const Statement& s) {
  JobRecord r;
  r.id = s.text(0);
  r.name = s.text(1);
  r.state = stateFromInt(int(s.integer(2)));
  r.created = s.real(3);
  r.started = s.real(4);
  r.finished = s.real(5);
  r.parts = int(s.integer(6));
  r.estimateBytes = uint64_t(s.integer(7));
  r.attempts = int(s.integer(8));
  r.error = s.text(9);
  r.errorPath = s.text(10);
  const std::string files = s.text(11);
  if (!files.empty())
    for (const auto& f : nlohmann::json::parse(files, nullptr, false))
      if (f.is_object())
        r.files.push_back(
            {f.value("name", ""), f.value("size", uint64_t(0)), f.value("sha256", "")});
  return r;
}

}  // namespace

struct JobStore::Impl {
  sqlite3* db = nullptr;
  std::string path;
  mutable std::mutex mutex;

  void exec(const char* sql) const {
    char* err = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : sqlite3_errmsg(db);
      sqlite3_free(err);
      throw IoError(path + ": job store: " + msg);
    }
  }
  void setState(const std::string& id, JobState s, const char* extra, double now) {
    std::lock_guard<std::mutex> lock(mutex);
    const std::string sql = std::string("UPDATE jobs SET state = ?1") + extra + " WHERE id = ?2";
    Statement st(db, sql.c_str(), path);
    st.bind(1, int64_t(s)).bind(2, id);
    if (now > 0) st.bind(3, now);
    st.step();
  }
};

JobStore::JobStore(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  if (sqlite3_open_v2(path.c_str(), &impl_->db,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    const std::string msg = impl_->db ? sqlite3_errmsg(impl_->db) : "out of memory";
    sqlite3_close(impl_->db);
    throw IoError(path + ": cannot open the job store: " + msg);
  }
  sqlite3_busy_timeout(impl_->db, 5000);
  try {
    impl_->exec("PRAGMA journal_mode = WAL");
    impl_->exec("PRAGMA synchronous = FULL");
    impl_->exec(
        "CREATE TABLE IF NOT EXISTS jobs ("
        " id TEXT PRIMARY KEY, name TEXT NOT NULL, state INTEGER NOT NULL,"
        " created REAL NOT NULL, started REAL NOT NULL DEFAULT 0, finished REAL NOT NULL DEFAULT 0,"
        " parts INTEGER NOT NULL DEFAULT 0, estimate_bytes INTEGER NOT NULL DEFAULT 0,"
        " attempts INTEGER NOT NULL DEFAULT 0, error TEXT NOT NULL DEFAULT '',"
        " error_path TEXT NOT NULL DEFAULT '', files TEXT NOT NULL DEFAULT '',"
        " result_bytes INTEGER NOT NULL DEFAULT 0)");
    impl_->exec("CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs (state, created)");
  } catch (...) {
    sqlite3_close(impl_->db);
    throw;
  }
}

JobStore::~JobStore() {
  sqlite3_close(impl_->db);
}

void JobStore::insert(const JobRecord& j) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(impl_->db,
               "INSERT INTO jobs (id, name, state, created, parts, estimate_bytes) VALUES "
               "(?1, ?2, ?3, ?4, ?5, ?6)",
               impl_->path);
  st.bind(1, j.id).bind(2, j.name).bind(3, int64_t(j.state)).bind(4, j.created);
  st.bind(5, int64_t(j.parts)).bind(6, int64_t(j.estimateBytes));
  st.step();
}

std::optional<JobRecord> JobStore::get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const std::string sql = std::string("SELECT ") + kColumns + " FROM jobs WHERE id = ?1";
  Statement st(impl_->db, sql.c_str(), impl_->path);
  st.bind(1, id);
  if (!st.step()) return std::nullopt;
  return readRow(st);
}

std::vector<JobRecord> JobStore::list(size_t limit) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const std::string sql =
      std::string("SELECT ") + kColumns + " FROM jobs ORDER BY created DESC, id LIMIT ?1";
  Statement st(impl_->db, sql.c_str(), impl_->path);
  st.bind(1, int64_t(limit));
  std::vector<JobRecord> out;
  while (st.step()) out.push_back(readRow(st));
  return out;
}

std::vector<std::string> JobStore::queuedIds() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(impl_->db, "SELECT id FROM jobs WHERE state = ?1 ORDER BY created, id", impl_->path);
  st.bind(1, int64_t(JobState::Queued));
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.text(0));
  return out;
}

std::vector<std::string> JobStore::requeueInterrupted() {
  std::vector<std::string> ids;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    Statement st(impl_->db, "SELECT id FROM jobs WHERE state = ?1", impl_->path);
    st.bind(1, int64_t(JobState::Running));
    while (st.step()) ids.push_back(st.text(0));
  }
  for (const std::string& id : ids) markQueued(id);
  return ids;
}

void JobStore::markRunning(const std::string& id, double now) {
  impl_->setState(id, JobState::Running, ", started = ?3, attempts = attempts + 1", now);
}
void JobStore::markQueued(const std::string& id) {
  impl_->setState(id, JobState::Queued, ", started = 0", 0);
}
void JobStore::markCancelled(const std::string& id, double now) {
  impl_->setState(id, JobState::Cancelled, ", finished = ?3", now);
}

void JobStore::markDone(const std::string& id, double now, const std::vector<StoredFile>& files) {
  nlohmann::json list = nlohmann::json::array();
  uint64_t bytes = 0;
  for (const StoredFile& f : files) {
    list.push_back({{"name", f.name}, {"size", f.size}, {"sha256", f.sha256}});
    bytes += f.size;
  }
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(impl_->db,
               "UPDATE jobs SET state = ?1, finished = ?3, files = ?4, result_bytes = ?5, "
               "error = '', error_path = '' WHERE id = ?2",
               impl_->path);
  st.bind(1, int64_t(JobState::Done)).bind(2, id).bind(3, now).bind(4, list.dump());
  st.bind(5, int64_t(bytes));
  st.step();
}

void JobStore::markFailed(const std::string& id, double now, const std::string& error,
                          const std::string& errorPath) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(
      impl_->db,
      "UPDATE jobs SET state = ?1, finished = ?3, error = ?4, error_path = ?5 WHERE id = ?2",
      impl_->path);
  st.bind(1, int64_t(JobState::Failed)).bind(2, id).bind(3, now).bind(4, error).bind(5, errorPath);
  st.step();
}

std::vector<std::string> JobStore::finishedBefore(double unixTime) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(impl_->db,
               "SELECT id FROM jobs WHERE state IN (?1, ?2, ?3) AND finished > 0 AND finished < ?4",
               impl_->path);
  st.bind(1, int64_t(JobState::Done)).bind(2, int64_t(JobState::Failed));
  st.bind(3, int64_t(JobState::Cancelled)).bind(4, unixTime);
  std::vector<std::string> out;
  while (st.step()) out.push_back(st.text(0));
  return out;
}

void JobStore::remove(const std::string& id) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(impl_->db, "DELETE FROM jobs WHERE id = ?1", impl_->path);
  st.bind(1, id);
  st.step();
}

StoreTotals JobStore::totals() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  StoreTotals t;
  Statement st(impl_->db,
               "SELECT state, COUNT(*), COALESCE(SUM(result_bytes), 0) FROM jobs GROUP BY state",
               impl_->path);
  while (st.step()) {
    t.jobs[stateFromInt(int(st.integer(0)))] = st.integer(1);
    t.resultBytes += uint64_t(st.integer(2));
  }
  return t;
}

std::string JobStore::integrityCheck() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  Statement st(impl_->db, "PRAGMA integrity_check", impl_->path);
  std::string out;
  while (st.step()) out += (out.empty() ? "" : "; ") + st.text(0);
  return out;
}

}  // namespace nuoffset
