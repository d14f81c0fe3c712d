// The job store on SQLite. Only its files include sqlite3.h: this one, job_store_schema.cpp (the
// schema and its migrations) and sqlite_statement.h (Statement and Transaction).
//
// Concurrency: one connection, opened with SQLITE_OPEN_NOMUTEX (SQLite's own per-connection
// mutex off) and serialised by Impl::mutex instead: every use of the connection, including
// reading sqlite3_errmsg after a failure, happens with that mutex held, so SQLite's mutex
// would only be taken a second time. Other processes (or other JobStore objects on the same
// file) are handled by WAL, BEGIN IMMEDIATE for every write and the busy timeout.
//
// Every statement is a Statement (prepared, finalised in its destructor, every return code
// checked, values only through bound parameters) and every group of statements a
// Transaction (BEGIN IMMEDIATE for writes, rolled back in its destructor unless committed).
#include "job_store.h"

#include <sqlite3.h>

#include "job_store_schema.h"
#include "sqlite_statement.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <initializer_list>
#include <limits>
#include <mutex>
#include <random>
#include <string_view>

namespace sandpile {

using namespace store_sql;

std::string withStoredKlrCounts(const std::string& spec_json) {
  nlohmann::json spec = nlohmann::json::parse(spec_json, nullptr, false);
  if (!spec.is_object()) return spec_json;  // not a spec: left as it is
  if (spec.contains("observables") && !spec["observables"].is_object()) return spec_json;
  nlohmann::json& observables = spec["observables"];
  if (observables.contains("k_lr_counts")) return spec_json;
  observables["k_lr_counts"] = "all";
  return spec.dump();
}

std::string utcNow() {
  const auto now = std::chrono::system_clock::now();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[80];  // room for any int the compiler can imagine in each field
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(ms % 1000));
  return text;
}

namespace {

// Rows of one column in one series_chunks BLOB: 64 KiB of float64 per chunk.
constexpr std::size_t kChunkRows = 8192;


bool allowedTransition(JobStatus from, JobStatus to) {
  switch (from) {
    case JobStatus::Accepted: return to == JobStatus::Running || to == JobStatus::Dismissed;
    // running -> running: a job resumed after a restart (keeps started, adds history).
    case JobStatus::Running: return to != JobStatus::Accepted;
    default: return false;  // a final state never changes
  }
}

// 128 bits from the operating system's random source, as 32 lowercase hex characters.
std::string newJobId() {
  std::random_device device;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  id.reserve(32);
  for (int word = 0; word < 4; ++word) {
    std::uint32_t bits = device();
    for (int nibble = 0; nibble < 8; ++nibble, bits >>= 4) id.push_back(kHex[bits & 0xF]);
  }
  return id;
}

// float64 <-> little-endian bytes (the stored format, whatever the machine).
void appendLittleEndian(std::vector<std::uint8_t>& out, const double* values, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + 8 * n);
  if constexpr (std::endian::native == std::endian::little) {
    if (n != 0) std::memcpy(out.data() + at, values, 8 * n);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto bits = std::bit_cast<std::uint64_t>(values[i]);
      for (int b = 0; b < 8; ++b) out[at + 8 * i + b] = static_cast<std::uint8_t>(bits >> (8 * b));
    }
  }
}

void readLittleEndian(const std::uint8_t* bytes, std::size_t n, std::vector<double>& out) {
  out.resize(n);
  if constexpr (std::endian::native == std::endian::little) {
    if (n != 0) std::memcpy(out.data(), bytes, 8 * n);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t bits = 0;
      for (int b = 0; b < 8; ++b) bits |= std::uint64_t{bytes[8 * i + b]} << (8 * b);
      out[i] = std::bit_cast<double>(bits);
    }
  }
}




constexpr const char* kJobColumns =
    "id, seq, status, spec_json, idempotency_key, created, started, finished, updated, message, "
    "progress, sim_time, steps_per_second, eta_seconds, sweep_id, sweep_point, sweep_replica, executor, "
    "(SELECT COUNT(*) FROM job_attempts WHERE job_attempts.job_id = jobs.id)";

JobRecord readJob(const Statement& s) {
  JobRecord r;
  r.id = s.text(0);
  r.seq = s.int64(1);
  const std::string status = s.text(2);
  const auto parsed = parseJobStatus(status);
  if (!parsed) throw StoreError("job store: job " + r.id + " has an unknown status \"" + status + "\"");
  r.status = *parsed;
  r.spec_json = s.text(3);
  r.idempotency_key = s.text(4);
  r.created = s.text(5);
  r.started = s.text(6);
  r.finished = s.text(7);
  r.updated = s.text(8);
  r.message = s.text(9);
  r.progress = s.real(10);
  r.sim_time = s.real(11);
  r.steps_per_second = s.real(12);
  r.eta_seconds = s.real(13);
  r.sweep_id = s.text(14);
  r.sweep_point = static_cast<int>(s.int64(15));
  r.sweep_replica = static_cast<int>(s.int64(16));
  r.executor = s.text(17);
  r.attempts = static_cast<int>(s.int64(18));
  return r;
}

constexpr const char* kSweepColumns =
    "id, seq, request_json, estimate_json, executor, idempotency_key, created, dismissed";

SweepRecord readSweep(const Statement& s) {
  SweepRecord r;
  r.id = s.text(0);
  r.seq = s.int64(1);
  r.request_json = s.text(2);
  r.estimate_json = s.text(3);
  r.executor = s.text(4);
  r.idempotency_key = s.text(5);
  r.created = s.text(6);
  r.dismissed = s.text(7);
  return r;
}

std::optional<SweepRecord> selectSweep(sqlite3* db, const char* where, const std::string& key) {
  Statement s(db, std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE " + where + " = ?");
  s.bindText(1, key);
  if (!s.step()) return std::nullopt;
  return readSweep(s);
}

std::optional<JobRecord> selectJob(sqlite3* db, const std::string& id) {
  Statement s(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?");
  s.bindText(1, id);
  if (!s.step()) return std::nullopt;
  return readJob(s);
}

std::optional<JobStatus> selectStatus(sqlite3* db, const std::string& id) {
  Statement s(db, "SELECT status FROM jobs WHERE id = ?");
  s.bindText(1, id);
  if (!s.step()) return std::nullopt;
  return parseJobStatus(s.text(0));
}

void insertHistory(sqlite3* db, const std::string& id, JobStatus status, const std::string& message,
                   const std::string& at) {
  Statement s(db,
              "INSERT INTO status_history (job_id, seq, status, message, at) VALUES "
              "(?1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM status_history WHERE job_id = ?1), ?2, ?3, ?4)");
  s.bindText(1, id).bindText(2, toString(status)).bindText(3, message).bindText(4, at);
  s.run();
}

// The one text column of a (job_id -> text) row; nothing when there is no row or it is NULL.
std::optional<std::string> selectText(sqlite3* db, const char* sql, const std::string& id) {
  Statement s(db, sql);
  s.bindText(1, id);
  if (!s.step() || s.isNull(0)) return std::nullopt;
  return s.text(0);
}

// Rows of the job's stored series (those of its first column; all columns are stored
// together) and the next chunk index.
std::pair<std::size_t, std::int64_t> storedRows(sqlite3* db, const std::string& id) {
  Statement s(db,
              "SELECT COALESCE(SUM(rows), 0), COUNT(*) FROM series_chunks"
              " WHERE job_id = ? AND column_index = 0");
  s.bindText(1, id);
  if (!s.step()) throw StoreError("job store: counting series chunks returned nothing");
  return {static_cast<std::size_t>(s.int64(0)), s.int64(1)};
}

// Appends the rows of `series` beyond those stored (series is the whole series so far), and
// the columns when none are stored yet; inside the caller's write transaction.
void appendSeries(sqlite3* db, const std::string& id, const Series& series) {
  const auto& columns = series.columns();
  std::vector<std::pair<std::string, std::string>> stored;
  {
    Statement s(db, "SELECT name, unit FROM series_columns WHERE job_id = ? ORDER BY column_index");
    s.bindText(1, id);
    while (s.step()) stored.emplace_back(s.text(0), s.text(1));
  }
  if (stored.empty()) {
    Statement s(db, "INSERT INTO series_columns (job_id, column_index, name, unit) VALUES (?, ?, ?, ?)");
    for (std::size_t c = 0; c < columns.size(); ++c) {
      s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(c));
      s.bindText(3, columns[c].name).bindText(4, columns[c].unit);
      s.run();
      s.reset();
    }
  } else {
    bool same = stored.size() == columns.size();
    for (std::size_t c = 0; same && c < columns.size(); ++c)
      same = stored[c].first == columns[c].name && stored[c].second == columns[c].unit;
    if (!same) throw StoreError("job store: job " + id + ": the series' columns differ from the stored ones");
  }
  const auto [have, nextChunk] = storedRows(db, id);
  const std::size_t rows = series.rows();
  if (rows < have)
    throw StoreError("job store: job " + id + " has " + std::to_string(have) +
                     " series rows stored, more than the " + std::to_string(rows) + " given");
  Statement s(db,
              "INSERT INTO series_chunks (job_id, column_index, chunk_index, rows, data)"
              " VALUES (?, ?, ?, ?, ?)");
  std::vector<std::uint8_t> bytes;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::vector<double>& values = columns[c].values;
    std::int64_t chunk = nextChunk;
    for (std::size_t first = have; first < rows; first += kChunkRows, ++chunk) {
      const std::size_t n = std::min(kChunkRows, rows - first);
      bytes.clear();
      appendLittleEndian(bytes, values.data() + first, n);
      s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(c));
      s.bindInt64(3, chunk).bindInt64(4, static_cast<std::int64_t>(n));
      s.bindBlob(5, bytes.data(), bytes.size());
      s.run();
      s.reset();
    }
  }
}

void deleteRows(sqlite3* db, const std::string& id, std::initializer_list<const char*> tables) {
  for (const char* table : tables) {
    Statement s(db, std::string("DELETE FROM ") + table + " WHERE job_id = ?");
    s.bindText(1, id);
    s.run();
  }
}

}  // namespace

struct JobStore::Impl {
  std::mutex mutex;  // serialises every use of db (opened with SQLITE_OPEN_NOMUTEX)
  sqlite3* db = nullptr;
};

JobStore::JobStore(const std::string& path, StoreOptions options) : impl_(std::make_unique<Impl>()) {
  sqlite3*& db = impl_->db;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
  if (sqlite3_open_v2(path.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    const std::string why = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    db = nullptr;
    throw StoreError("job store: cannot open database \"" + path + "\": " + why +
                     " (its folder must exist and be writable)");
  }
  try {
    if (sqlite3_extended_result_codes(db, 1) != SQLITE_OK) fail(db, "cannot enable extended result codes");
    // The busy timeout first, so that switching to WAL waits for other connections too.
    execute(db, "PRAGMA busy_timeout = " + std::to_string(std::max(0, options.busy_timeout_ms)));
    {
      Statement s(db, "PRAGMA journal_mode = WAL");
      const std::string mode = s.step() ? s.text(0) : "";
      if (mode != "wal" && mode != "memory")  // ":memory:" databases have no WAL
        throw StoreError("job store: cannot switch \"" + path + "\" to WAL (journal mode is \"" +
                         mode + "\")");
    }
    execute(db, "PRAGMA foreign_keys = ON");
    execute(db, "PRAGMA synchronous = NORMAL");  // safe with WAL: a crash loses no committed state,
                                                // a power loss at most the last transactions

    const int found = userVersion(db);
    if (found > kSchemaVersion)
      throw StoreError("job store: \"" + path + "\" has schema version " + std::to_string(found) +
                       ", newer than this build's " + std::to_string(kSchemaVersion));
    if (found < 0)
      throw StoreError("job store: \"" + path + "\" has schema version " + std::to_string(found) +
                       ", not a version of this store (0 to " + std::to_string(kSchemaVersion) + ")");
    if (found < kSchemaVersion) {
      Transaction transaction(db, Transaction::Kind::Write);
      migrateSchema(db);  // from the version read again under the write lock: another process
                          // may have migrated meanwhile
      transaction.commit();
    }
  } catch (...) {
    sqlite3_close(db);
    db = nullptr;
    throw;
  }
}

JobStore::~JobStore() {
  // Every Statement is finalised by then, so close succeeds (and checkpoints the WAL when
  // this is the last connection).
  if (impl_ && impl_->db != nullptr) sqlite3_close(impl_->db);
}

int JobStore::schemaVersion() {
  std::lock_guard lock(impl_->mutex);
  return userVersion(impl_->db);
}

JobRecord JobStore::createJob(const std::string& spec_json, const std::string& idempotency_key,
                              bool* created) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  // Under the write lock, the look-up and the insert cannot interleave with another
  // connection's; the UNIQUE constraint on idempotency_key backs this up.
  Transaction transaction(db, Transaction::Kind::Write);
  if (!idempotency_key.empty()) {
    Statement s(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE idempotency_key = ?");
    s.bindText(1, idempotency_key);
    if (s.step()) {
      JobRecord existing = readJob(s);
      if (created != nullptr) *created = false;
      return existing;  // the transaction rolls back: nothing was written
    }
  }
  const std::string id = newJobId();
  const std::string now = utcNow();
  {
    // seq: one more than the largest (jobs are never deleted, so it never repeats).
    Statement s(db,
                "INSERT INTO jobs (id, seq, status, spec_json, idempotency_key, created, updated) "
                "VALUES (?1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM jobs), ?2, ?3, ?4, ?5, ?5)");
    s.bindText(1, id).bindText(2, toString(JobStatus::Accepted)).bindText(3, spec_json);
    s.bindTextOrNull(4, idempotency_key).bindText(5, now);
    s.run();
  }
  insertHistory(db, id, JobStatus::Accepted, "", now);
  auto record = selectJob(db, id);
  if (!record) throw StoreError("job store: job " + id + " vanished after its insert");
  transaction.commit();
  if (created != nullptr) *created = true;
  return *record;
}

std::optional<JobRecord> JobStore::job(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectJob(impl_->db, id);
}

std::vector<JobRecord> JobStore::jobs(std::optional<JobStatus> status, int limit, std::int64_t after_seq,
                                      const std::string& sweep_id) {
  std::vector<JobRecord> out;
  if (limit <= 0) return out;
  std::lock_guard lock(impl_->mutex);
  // "?2 IS NULL OR status = ?2" keeps one statement; with a status, jobs_status_seq serves it.
  Statement s(impl_->db, std::string("SELECT ") + kJobColumns +
                             " FROM jobs WHERE seq > ?1 AND (?2 IS NULL OR status = ?2)"
                             " AND (?4 IS NULL OR sweep_id = ?4) ORDER BY seq LIMIT ?3");
  s.bindInt64(1, after_seq);
  if (status) s.bindText(2, toString(*status));
  else s.bindNull(2);
  s.bindInt64(3, limit);
  s.bindTextOrNull(4, sweep_id);
  while (s.step()) out.push_back(readJob(s));
  return out;
}

std::vector<std::string> JobStore::idsWithStatus(JobStatus status) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT id FROM jobs WHERE status = ? ORDER BY seq");
  s.bindText(1, toString(status));
  std::vector<std::string> ids;
  while (s.step()) ids.push_back(s.text(0));
  return ids;
}

std::map<JobStatus, std::int64_t> JobStore::countsByStatus() {
  std::map<JobStatus, std::int64_t> counts;
  for (JobStatus s : {JobStatus::Accepted, JobStatus::Running, JobStatus::Successful,
                      JobStatus::Failed, JobStatus::Dismissed})
    counts[s] = 0;  // every status present, zero when no job has it
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT status, COUNT(*) FROM jobs GROUP BY status");
  while (s.step()) {
    const std::string status = s.text(0);
    const auto parsed = parseJobStatus(status);
    if (!parsed) throw StoreError("job store: a job has an unknown status \"" + status + "\"");
    counts[*parsed] = s.int64(1);
  }
  return counts;
}

SweepRecord JobStore::createSweep(const std::string& request_json, const std::string& estimate_json,
                                  const std::string& executor,
                                  const std::vector<SweepChildSpec>& children,
                                  const std::string& idempotency_key, bool* created) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  if (!idempotency_key.empty()) {
    if (auto existing = selectSweep(db, "idempotency_key", idempotency_key)) {
      if (created != nullptr) *created = false;
      return *existing;  // rolls back: nothing written
    }
  }
  const std::string id = newJobId();
  const std::string now = utcNow();
  {
    Statement s(db,
                "INSERT INTO sweeps (id, seq, request_json, estimate_json, executor, idempotency_key,"
                " created) VALUES (?1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM sweeps), ?2, ?3, ?4, ?5, ?6)");
    s.bindText(1, id).bindText(2, request_json).bindText(3, estimate_json).bindText(4, executor);
    s.bindTextOrNull(5, idempotency_key).bindText(6, now);
    s.run();
  }
  {
    Statement s(db,
                "INSERT INTO jobs (id, seq, status, spec_json, created, updated, sweep_id, sweep_point,"
                " sweep_replica, executor) VALUES (?1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM jobs),"
                " 'accepted', ?2, ?3, ?3, ?4, ?5, ?6, ?7)");
    for (const SweepChildSpec& child : children) {
      const std::string childId = newJobId();
      s.bindText(1, childId).bindText(2, child.spec_json).bindText(3, now).bindText(4, id);
      s.bindInt64(5, child.point).bindInt64(6, child.replica).bindText(7, executor);
      s.run();
      s.reset();
      insertHistory(db, childId, JobStatus::Accepted, "child of sweep " + id, now);
    }
  }
  auto record = selectSweep(db, "id", id);
  if (!record) throw StoreError("job store: sweep " + id + " vanished after its insert");
  transaction.commit();
  if (created != nullptr) *created = true;
  return *record;
}

std::optional<SweepRecord> JobStore::sweep(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectSweep(impl_->db, "id", id);
}

std::vector<SweepRecord> JobStore::sweeps(int limit, std::int64_t after_seq) {
  std::vector<SweepRecord> out;
  if (limit <= 0) return out;
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, std::string("SELECT ") + kSweepColumns +
                             " FROM sweeps WHERE seq > ?1 ORDER BY seq LIMIT ?2");
  s.bindInt64(1, after_seq).bindInt64(2, limit);
  while (s.step()) out.push_back(readSweep(s));
  return out;
}

std::vector<JobRecord> JobStore::sweepJobs(const std::string& sweep_id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, std::string("SELECT ") + kJobColumns +
                             " FROM jobs WHERE sweep_id = ? ORDER BY sweep_point, sweep_replica");
  s.bindText(1, sweep_id);
  std::vector<JobRecord> out;
  while (s.step()) out.push_back(readJob(s));
  return out;
}

bool JobStore::markSweepDismissed(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "UPDATE sweeps SET dismissed = ?2 WHERE id = ?1 AND dismissed = ''");
  s.bindText(1, id).bindText(2, utcNow());
  s.run();
  return sqlite3_changes(impl_->db) > 0;
}

bool JobStore::setStatus(const std::string& id, JobStatus status, const std::string& message) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  const auto current = selectStatus(db, id);
  if (!current || !allowedTransition(*current, status)) return false;
  const std::string now = utcNow();
  {
    // started: the first time the job runs; finished: when it reaches a final state.
    // Successful means complete (progress 100, nothing left); otherwise no estimate is left.
    Statement s(db,
                "UPDATE jobs SET status = ?2, message = ?3, updated = ?4,"
                " started = CASE WHEN ?2 = 'running' AND started = '' THEN ?4 ELSE started END,"
                " finished = CASE WHEN ?5 THEN ?4 ELSE finished END,"
                " progress = CASE WHEN ?2 = 'successful' THEN 100 ELSE progress END,"
                " eta_seconds = CASE WHEN ?2 = 'successful' THEN 0"
                "   WHEN ?5 THEN -1 ELSE eta_seconds END"
                " WHERE id = ?1");
    s.bindText(1, id).bindText(2, toString(status)).bindText(3, message).bindText(4, now);
    s.bindInt64(5, isFinal(status) ? 1 : 0);
    s.run();
  }
  // A final job keeps no checkpoint; one that did not succeed no partial series either.
  if (status == JobStatus::Successful) deleteRows(db, id, {"checkpoints"});
  else if (isFinal(status)) deleteRows(db, id, {"checkpoints", "series_chunks", "series_columns"});
  insertHistory(db, id, status, message, now);
  transaction.commit();
  return true;
}

std::vector<std::pair<JobStatus, std::string>> JobStore::statusHistory(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT status, at FROM status_history WHERE job_id = ? ORDER BY seq");
  s.bindText(1, id);
  std::vector<std::pair<JobStatus, std::string>> history;
  while (s.step()) {
    const std::string status = s.text(0);
    const auto parsed = parseJobStatus(status);
    if (!parsed) throw StoreError("job store: job " + id + " has an unknown status \"" + status + "\" in its history");
    history.emplace_back(*parsed, s.text(1));
  }
  return history;
}

void JobStore::setProgress(const std::string& id, double progress, double sim_time,
                           double steps_per_second, double eta_seconds) {
  // SQLite stores NaN as NULL; keep the columns numbers (-1 is "unknown" for the estimate).
  const auto finiteOr = [](double v, double fallback) { return std::isfinite(v) ? v : fallback; };
  std::lock_guard lock(impl_->mutex);
  // Only a running job moves: a final state never changes, also not by a late update.
  Statement s(impl_->db,
              "UPDATE jobs SET progress = ?2, sim_time = ?3, steps_per_second = ?4, eta_seconds = ?5,"
              " updated = ?6 WHERE id = ?1 AND status = 'running'");
  s.bindText(1, id).bindDouble(2, finiteOr(progress, 0)).bindDouble(3, finiteOr(sim_time, 0));
  s.bindDouble(4, finiteOr(steps_per_second, 0)).bindDouble(5, finiteOr(eta_seconds, -1));
  s.bindText(6, utcNow());
  s.run();
}

void JobStore::saveCheckpoint(const std::string& id, std::uint64_t step,
                              const std::vector<std::uint8_t>& bytes) {
  if (step > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    throw StoreError("job store: checkpoint step " + std::to_string(step) + " out of range");
  std::lock_guard lock(impl_->mutex);
  // Replaces the previous checkpoint; nothing happens for an unknown job.
  Statement s(impl_->db,
              "INSERT INTO checkpoints (job_id, step, bytes, at)"
              " SELECT ?1, ?2, ?3, ?4 WHERE EXISTS (SELECT 1 FROM jobs WHERE id = ?1)"
              " ON CONFLICT (job_id) DO UPDATE SET step = excluded.step, bytes = excluded.bytes,"
              " at = excluded.at");
  s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(step));
  s.bindBlob(3, bytes.data(), bytes.size()).bindText(4, utcNow());
  s.run();
}

bool JobStore::saveCheckpoint(const std::string& id, std::uint64_t step,
                              const std::vector<std::uint8_t>& bytes, const Series& series) {
  if (step > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    throw StoreError("job store: checkpoint step " + std::to_string(step) + " out of range");
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  if (selectStatus(db, id) != JobStatus::Running) return false;  // rolls back: nothing stored
  appendSeries(db, id, series);
  Statement s(db,
              "INSERT INTO checkpoints (job_id, step, bytes, at) VALUES (?1, ?2, ?3, ?4)"
              " ON CONFLICT (job_id) DO UPDATE SET step = excluded.step, bytes = excluded.bytes,"
              " at = excluded.at");
  s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(step));
  s.bindBlob(3, bytes.data(), bytes.size()).bindText(4, utcNow());
  s.run();
  transaction.commit();
  return true;
}

void JobStore::discardProgress(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  deleteRows(db, id, {"checkpoints", "series_chunks", "series_columns"});
  transaction.commit();
}

Series JobStore::series(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Read);  // one snapshot: columns and chunks
  Series out;
  {
    Statement s(db, "SELECT name, unit FROM series_columns WHERE job_id = ? ORDER BY column_index");
    s.bindText(1, id);
    while (s.step()) out.addColumn(s.text(0), s.text(1));
  }
  Statement s(db,
              "SELECT column_index, rows, data FROM series_chunks WHERE job_id = ?"
              " ORDER BY column_index, chunk_index");
  s.bindText(1, id);
  std::vector<double> block;
  while (s.step()) {
    const auto c = static_cast<std::size_t>(s.int64(0));
    const auto n = static_cast<std::size_t>(s.int64(1));
    const auto [data, size] = s.blob(2);
    if (c >= out.columns().size() || size != 8 * n)
      throw StoreError("job store: a series chunk of job " + id + " is damaged");
    readLittleEndian(data, n, block);
    auto& values = out.columns()[c].values;
    values.insert(values.end(), block.begin(), block.end());
  }
  for (const auto& column : out.columns())
    if (column.values.size() != out.rows())
      throw StoreError("job store: the series columns of job " + id + " differ in length");
  transaction.commit();
  return out;
}

int JobStore::beginAttempt(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  int number = 1;
  {
    Statement s(db, "SELECT COALESCE(MAX(attempt), 0) + 1 FROM job_attempts WHERE job_id = ?");
    s.bindText(1, id);
    if (s.step()) number = static_cast<int>(s.int64(0));
  }
  Statement s(db, "INSERT INTO job_attempts (job_id, attempt, started) VALUES (?, ?, ?)");
  s.bindText(1, id).bindInt64(2, number).bindText(3, utcNow());
  s.run();
  transaction.commit();
  return number;
}

void JobStore::endAttempt(const std::string& id, int attempt, const std::string& outcome) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "UPDATE job_attempts SET ended = ?3, outcome = ?4 WHERE job_id = ?1 AND attempt = ?2");
  s.bindText(1, id).bindInt64(2, attempt).bindText(3, utcNow()).bindText(4, outcome);
  s.run();
}

int JobStore::abandonAttempts(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  {
    Statement s(db,
                "UPDATE job_attempts SET outcome = 'process_ended'"
                " WHERE job_id = ? AND outcome = 'running'");
    s.bindText(1, id);
    s.run();
  }
  Statement s(db, "SELECT COUNT(*) FROM job_attempts WHERE job_id = ? AND outcome = 'process_ended'");
  s.bindText(1, id);
  const int ended = s.step() ? static_cast<int>(s.int64(0)) : 0;
  s.reset();
  transaction.commit();
  return ended;
}

std::vector<JobAttempt> JobStore::attempts(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db,
              "SELECT attempt, started, ended, outcome FROM job_attempts WHERE job_id = ? ORDER BY attempt");
  s.bindText(1, id);
  std::vector<JobAttempt> out;
  while (s.step())
    out.push_back({static_cast<int>(s.int64(0)), s.text(1), s.text(2), s.text(3)});
  return out;
}

std::optional<std::vector<std::uint8_t>> JobStore::checkpoint(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT bytes FROM checkpoints WHERE job_id = ?");
  s.bindText(1, id);
  if (!s.step()) return std::nullopt;
  const auto [data, size] = s.blob(0);
  return std::vector<std::uint8_t>(data, data + size);
}

bool JobStore::finishJob(const std::string& id, const JobOutputs& outputs, const std::string& message) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  if (selectStatus(db, id) != JobStatus::Running) return false;  // rolls back: nothing stored

  appendSeries(db, id, outputs.series);
  deleteRows(db, id, {"checkpoints"});
  if (!outputs.results_json.empty()) {
    Statement s(db, "INSERT INTO results (job_id, json) VALUES (?, ?)");
    s.bindText(1, id).bindText(2, outputs.results_json);
    s.run();
  }
  if (!outputs.spectrum_csv.empty() || !outputs.spectrum_json.empty()) {
    Statement s(db, "INSERT INTO spectra (job_id, csv, json) VALUES (?, ?, ?)");
    s.bindText(1, id).bindTextOrNull(2, outputs.spectrum_csv).bindTextOrNull(3, outputs.spectrum_json);
    s.run();
  }
  const std::string now = utcNow();
  {
    Statement s(db,
                "UPDATE jobs SET status = 'successful', message = ?2, updated = ?3, finished = ?3,"
                " progress = 100, eta_seconds = 0 WHERE id = ?1");
    s.bindText(1, id).bindText(2, message).bindText(3, now);
    s.run();
  }
  insertHistory(db, id, JobStatus::Successful, message, now);
  transaction.commit();
  return true;
}

std::optional<std::string> JobStore::results(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectText(impl_->db, "SELECT json FROM results WHERE job_id = ?", id);
}

std::optional<std::string> JobStore::spectrumCsv(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectText(impl_->db, "SELECT csv FROM spectra WHERE job_id = ?", id);
}

std::optional<std::string> JobStore::spectrumJson(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectText(impl_->db, "SELECT json FROM spectra WHERE job_id = ?", id);
}

std::vector<std::pair<std::string, std::string>> JobStore::seriesColumns(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT name, unit FROM series_columns WHERE job_id = ? ORDER BY column_index");
  s.bindText(1, id);
  std::vector<std::pair<std::string, std::string>> columns;
  while (s.step()) columns.emplace_back(s.text(0), s.text(1));
  return columns;
}

std::size_t JobStore::readSeries(
    const std::string& id, const std::vector<std::string>& columns,
    const std::function<void(std::size_t, const std::vector<std::vector<double>>&)>& f) {
  // First the column indices and sizes, in one snapshot.
  std::vector<std::int64_t> indices;
  std::int64_t chunks = 0;
  std::size_t rows = 0;
  {
    std::lock_guard lock(impl_->mutex);
    sqlite3* db = impl_->db;
    Transaction transaction(db, Transaction::Kind::Read);
    if (!selectStatus(db, id)) return 0;  // unknown job: no rows
    std::vector<std::string> stored;
    {
      Statement s(db, "SELECT name FROM series_columns WHERE job_id = ? ORDER BY column_index");
      s.bindText(1, id);
      while (s.step()) stored.push_back(s.text(0));
    }
    for (const std::string& name : columns) {
      const auto it = std::find(stored.begin(), stored.end(), name);
      if (it == stored.end())
        throw StoreError("job store: job " + id + " has no series column \"" + name + "\"");
      indices.push_back(it - stored.begin());
    }
    Statement s(db,
                "SELECT COUNT(*), COALESCE(SUM(rows), 0) FROM series_chunks"
                " WHERE job_id = ? AND column_index = ?");
    for (std::int64_t index : indices) {
      s.bindText(1, id).bindInt64(2, index);
      if (!s.step()) throw StoreError("job store: counting series chunks returned nothing");
      chunks = std::max(chunks, s.int64(0));
      rows = std::max(rows, static_cast<std::size_t>(s.int64(1)));
      s.reset();
    }
    transaction.commit();
  }

  // Then one chunk index at a time across the requested columns. The store's lock is not
  // held while f runs (f may be slow, e.g. writing to a network client, or use the store);
  // the outputs of a successful job are written once, in finishJob, and never change, so
  // the chunks read under separate locks belong together.
  std::size_t first_row = 0;
  std::vector<std::vector<double>> block(indices.size());
  for (std::int64_t chunk = 0; chunk < chunks; ++chunk) {
    {
      std::lock_guard lock(impl_->mutex);
      Statement s(impl_->db,
                  "SELECT rows, data FROM series_chunks"
                  " WHERE job_id = ? AND column_index = ? AND chunk_index = ?");
      for (std::size_t c = 0; c < indices.size(); ++c) {
        s.bindText(1, id).bindInt64(2, indices[c]).bindInt64(3, chunk);
        block[c].clear();
        if (s.step()) {
          const auto n = static_cast<std::size_t>(s.int64(0));
          const auto [data, size] = s.blob(1);
          if (size != 8 * n)
            throw StoreError("job store: series chunk " + std::to_string(chunk) + " of column \"" +
                             columns[c] + "\" of job " + id + " is damaged");
          readLittleEndian(data, n, block[c]);
        }
        s.reset();
      }
    }
    std::size_t block_rows = 0;
    for (const auto& values : block) block_rows = std::max(block_rows, values.size());
    f(first_row, block);
    first_row += block_rows;
  }
  return rows;
}

}  // namespace sandpile
