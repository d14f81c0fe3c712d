// What the store's files share (job_store.cpp: jobs, status and attempts; job_store_sweeps.cpp:
// sweeps; job_store_outputs.cpp: checkpoints, series and outputs): the connection and its
// mutex, the job row and the few statements more than one of them runs. Internal to the store:
// only server/store/*.cpp include it.
#pragma once

#include <sqlite3.h>

#include <initializer_list>
#include <mutex>
#include <optional>
#include <string>

#include "job_store.h"
#include "sqlite_statement.h"

namespace sandpile {

struct JobStore::Impl {
  std::mutex mutex;  // serialises every use of db (opened with SQLITE_OPEN_NOMUTEX)
  sqlite3* db = nullptr;
  std::string path;
};

namespace store_sql {

// The columns readJob reads, in its order.
inline constexpr const char* kJobColumns =
    "id, seq, status, spec_json, idempotency_key, created, started, finished, updated, message, "
    "progress, sim_time, steps_per_second, eta_seconds, sweep_id, sweep_point, sweep_replica, executor, "
    "(SELECT COUNT(*) FROM job_attempts WHERE job_attempts.job_id = jobs.id)";

// One row of SELECT kJobColumns.
JobRecord readJob(const Statement& s);
std::optional<JobStatus> selectStatus(sqlite3* db, const std::string& id);
// One more row of the job's status history.
void insertHistory(sqlite3* db, const std::string& id, JobStatus status, const std::string& message,
                   const std::string& at);
// Deletes the job's rows in each of the tables (keyed by job_id).
void deleteRows(sqlite3* db, const std::string& id, std::initializer_list<const char*> tables);
// 128 bits from the operating system's random source, as 32 lowercase hex characters (the id
// of a job or a sweep).
std::string newJobId();

}  // namespace store_sql
}  // namespace sandpile
