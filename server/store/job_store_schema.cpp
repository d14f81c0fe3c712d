// The job store's schema (job_store_schema.h): one migration per version, each taking the schema
// from version i to version i + 1, and the rewrite of stored specs that version 4 makes
// (withStoredKlrCounts, job_store.h).
#include "job_store_schema.h"

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "job_store.h"
#include "sqlite_statement.h"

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

namespace {

// Migration i takes the schema from version i to version i + 1, inside the migration's
// transaction. A new schema version is one more function here and kSchemaVersion + 1.
void migrateTo1(sqlite3* db) {
  const char* statements[] = {
      R"(CREATE TABLE jobs (
           id TEXT PRIMARY KEY NOT NULL,
           seq INTEGER NOT NULL UNIQUE,
           status TEXT NOT NULL
             CHECK (status IN ('accepted', 'running', 'successful', 'failed', 'dismissed')),
           spec_json TEXT NOT NULL,
           idempotency_key TEXT UNIQUE,
           created TEXT NOT NULL,
           started TEXT NOT NULL DEFAULT '',
           finished TEXT NOT NULL DEFAULT '',
           updated TEXT NOT NULL,
           message TEXT NOT NULL DEFAULT '',
           progress REAL NOT NULL DEFAULT 0,
           sim_time REAL NOT NULL DEFAULT 0,
           steps_per_second REAL NOT NULL DEFAULT 0,
           eta_seconds REAL NOT NULL DEFAULT -1))",
      "CREATE INDEX jobs_status_seq ON jobs (status, seq)",
      R"(CREATE TABLE status_history (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           seq INTEGER NOT NULL,
           status TEXT NOT NULL,
           message TEXT NOT NULL,
           at TEXT NOT NULL,
           PRIMARY KEY (job_id, seq)))",
      R"(CREATE TABLE checkpoints (
           job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           step INTEGER NOT NULL,
           bytes BLOB NOT NULL,
           at TEXT NOT NULL))",
      R"(CREATE TABLE series_columns (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           column_index INTEGER NOT NULL,
           name TEXT NOT NULL,
           unit TEXT NOT NULL,
           PRIMARY KEY (job_id, column_index)))",
      R"(CREATE TABLE series_chunks (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           column_index INTEGER NOT NULL,
           chunk_index INTEGER NOT NULL,
           rows INTEGER NOT NULL,
           data BLOB NOT NULL,
           PRIMARY KEY (job_id, column_index, chunk_index)))",
      R"(CREATE TABLE results (
           job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           json TEXT NOT NULL))",
      R"(CREATE TABLE spectra (
           job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           csv TEXT,
           json TEXT))",
  };
  for (const char* sql : statements) execute(db, sql);
}

// Version 2: sweeps, and each job's sweep, grid point, replica and executor.
void migrateTo2(sqlite3* db) {
  const char* statements[] = {
      R"(CREATE TABLE sweeps (
           id TEXT PRIMARY KEY NOT NULL,
           seq INTEGER NOT NULL UNIQUE,
           request_json TEXT NOT NULL,
           estimate_json TEXT NOT NULL,
           executor TEXT NOT NULL CHECK (executor IN ('local', 'external')),
           idempotency_key TEXT UNIQUE,
           created TEXT NOT NULL,
           dismissed TEXT NOT NULL DEFAULT ''))",
      "ALTER TABLE jobs ADD COLUMN sweep_id TEXT REFERENCES sweeps (id)",
      "ALTER TABLE jobs ADD COLUMN sweep_point INTEGER NOT NULL DEFAULT -1",
      "ALTER TABLE jobs ADD COLUMN sweep_replica INTEGER NOT NULL DEFAULT -1",
      "ALTER TABLE jobs ADD COLUMN executor TEXT NOT NULL DEFAULT 'local'"
      " CHECK (executor IN ('local', 'external'))",
      "CREATE INDEX jobs_sweep ON jobs (sweep_id, sweep_point, sweep_replica)",
  };
  for (const char* sql : statements) execute(db, sql);
}

// Version 3: each job's attempts (runs started by a worker, and how each ended), so that a
// job whose runs keep ending the process is failed instead of resumed for ever.
void migrateTo3(sqlite3* db) {
  execute(db, R"(CREATE TABLE job_attempts (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           attempt INTEGER NOT NULL,
           started TEXT NOT NULL,
           ended TEXT NOT NULL DEFAULT '',
           outcome TEXT NOT NULL DEFAULT 'running'
             CHECK (outcome IN ('running', 'finished', 'failed', 'dismissed', 'suspended',
                                'process_ended')),
           PRIMARY KEY (job_id, attempt)))");
}

// Version 4: since issue 16 k_l and k_r count the particles over the table by default
// (observables.k_lr_counts "table"); every job stored before counted every mobile particle, so
// its spec now says "all" (withStoredKlrCounts): it keeps its meaning, its results match its
// spec, and its run fingerprint and checkpoints stay valid. The same for each sweep's base
// spec, which its children were made from.
void migrateTo4(sqlite3* db) {
  std::vector<std::pair<std::string, std::string>> rows;
  {
    Statement s(db, "SELECT id, spec_json FROM jobs");
    while (s.step()) rows.emplace_back(s.text(0), s.text(1));
  }
  {
    Statement update(db, "UPDATE jobs SET spec_json = ? WHERE id = ?");
    for (const auto& [id, spec] : rows) {
      const std::string rewritten = withStoredKlrCounts(spec);
      if (rewritten == spec) continue;
      update.bindText(1, rewritten).bindText(2, id);
      update.run();
      update.reset();
    }
  }
  rows.clear();
  {
    Statement s(db, "SELECT id, request_json FROM sweeps");
    while (s.step()) rows.emplace_back(s.text(0), s.text(1));
  }
  Statement update(db, "UPDATE sweeps SET request_json = ? WHERE id = ?");
  for (const auto& [id, text] : rows) {
    nlohmann::json request = nlohmann::json::parse(text, nullptr, false);
    if (!request.is_object() || !request.contains("base") || !request["base"].is_object()) continue;
    const std::string base = request["base"].dump();
    const std::string rewritten = withStoredKlrCounts(base);
    if (rewritten == base) continue;
    request["base"] = nlohmann::json::parse(rewritten);
    update.bindText(1, request.dump()).bindText(2, id);
    update.run();
    update.reset();
  }
}

using Migration = void (*)(sqlite3*);
constexpr std::array<Migration, 4> kMigrations = {&migrateTo1, &migrateTo2, &migrateTo3, &migrateTo4};
static_assert(kMigrations.size() == JobStore::kSchemaVersion, "one migration per schema version");

}  // namespace

int userVersion(sqlite3* db) {
  Statement s(db, "PRAGMA user_version");
  if (!s.step()) throw StoreError("job store: PRAGMA user_version returned nothing");
  return static_cast<int>(s.int64(0));
}

void checkStoreFile(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size == 0) return;  // a new store (or no file): created by the store
  const std::string file = "job store: \"" + path + "\"";
  {
    // SQLite's own magic, before SQLite sees the file: its message for a foreign file ("file
    // is not a database") names neither the file nor what it lacks.
    std::ifstream in(path, std::ios::binary);
    char magic[16] = {};
    in.read(magic, sizeof magic);
    if (!in || std::memcmp(magic, "SQLite format 3", 16) != 0)
      throw StoreError(file + " is not an SQLite database (its first 16 bytes are not \"SQLite format 3\", "
                       "the header of every SQLite file): give --db a new path or this server's store; the file "
                       "was not changed");
  }
  sqlite3* db = nullptr;
  const int flags = SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags, nullptr);
  // The connection is closed on every way out.
  const std::unique_ptr<sqlite3, int (*)(sqlite3*)> close(db, &sqlite3_close);
  if (rc != SQLITE_OK)
    throw StoreError(file + " cannot be opened: " + (db ? sqlite3_errmsg(db) : "out of memory"));
  try {
    const int found = userVersion(db);
    if (found > JobStore::kSchemaVersion)
      throw StoreError(file + " has schema version " + std::to_string(found) + ", newer than this build's " +
                       std::to_string(JobStore::kSchemaVersion) +
                       " (a newer sandpile-server wrote it): run that version, or give --db another path; "
                       "the file was not changed");
    if (found < 0)
      throw StoreError(file + " has schema version " + std::to_string(found) +
                       ", not a version of this store (0 to " + std::to_string(JobStore::kSchemaVersion) +
                       "); the file was not changed");
    Statement check(db, "PRAGMA quick_check(1)");
    const std::string verdict = check.step() ? check.text(0) : "no answer from PRAGMA quick_check";
    if (verdict != "ok")
      throw StoreError(file + " is damaged (SQLite's PRAGMA quick_check: " + verdict +
                       "): restore it from a backup, or give --db another path; the file was not changed");
  } catch (const StoreError& e) {
    const std::string what = e.what();
    if (what.rfind(file, 0) == 0) throw;
    // SQLITE_CORRUPT or SQLITE_NOTADB from reading it: damaged past its header.
    throw StoreError(file + " is damaged (" + what + "): restore it from a backup, or give --db another path; "
                     "the file was not changed");
  }
}

void migrateSchema(sqlite3* db) {
  // Read under the caller's write lock: another process may have migrated meanwhile, and a
  // hostile file may say anything (a negative version would index before the first migration).
  const int found = userVersion(db);
  if (found < 0 || found > JobStore::kSchemaVersion)
    throw StoreError("job store: schema version " + std::to_string(found) + " is not one this build knows (0 to " +
                     std::to_string(JobStore::kSchemaVersion) + ")");
  for (int version = found; version < JobStore::kSchemaVersion; ++version) kMigrations[version](db);
  // PRAGMA takes no bound parameters; the value is our own constant.
  execute(db, "PRAGMA user_version = " + std::to_string(JobStore::kSchemaVersion));
}

}  // namespace sandpile
