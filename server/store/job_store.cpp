// The job store on SQLite: opening (WAL, busy timeout, migrations), jobs, their status and
// history, progress and attempts. Sweeps are in job_store_sweeps.cpp, checkpoints, series and
// outputs in job_store_outputs.cpp. Only the store's files include sqlite3.h: these,
// job_store_schema.cpp (the schema and its migrations) and sqlite_statement.h (Statement and
// Transaction).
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

#include "job_store_impl.h"
#include "job_store_schema.h"
#include "sqlite_statement.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <initializer_list>
#include <mutex>
#include <random>

namespace sandpile {

using namespace store_sql;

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

namespace store_sql {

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

void deleteRows(sqlite3* db, const std::string& id, std::initializer_list<const char*> tables) {
  for (const char* table : tables) {
    Statement s(db, std::string("DELETE FROM ") + table + " WHERE job_id = ?");
    s.bindText(1, id);
    s.run();
  }
}

}  // namespace store_sql

namespace {

bool allowedTransition(JobStatus from, JobStatus to) {
  switch (from) {
    case JobStatus::Accepted: return to == JobStatus::Running || to == JobStatus::Dismissed;
    // running -> running: a job resumed after a restart (keeps started, adds history).
    case JobStatus::Running: return to != JobStatus::Accepted;
    default: return false;  // a final state never changes
  }
}

std::optional<JobRecord> selectJob(sqlite3* db, const std::string& id) {
  Statement s(db, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?");
  s.bindText(1, id);
  if (!s.step()) return std::nullopt;
  return readJob(s);
}

}  // namespace

JobStore::JobStore(const std::string& path, StoreOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  if (path != ":memory:") checkStoreFile(path);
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

const std::string& JobStore::path() const { return impl_->path; }

std::uint64_t JobStore::diskBytes() const {
  std::uint64_t bytes = 0;
  for (const std::string& file : {impl_->path, impl_->path + "-wal"}) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    if (!ec) bytes += size;
  }
  return bytes;
}

void JobStore::probeWrite() {
  std::lock_guard lock(impl_->mutex);
  Transaction transaction(impl_->db, Transaction::Kind::Write);
  // Writes the database header's page (the same value): a page into the write-ahead log.
  execute(impl_->db, "PRAGMA user_version = " + std::to_string(kSchemaVersion));
  transaction.commit();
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

}  // namespace sandpile
