// The job store: one SQLite file holding jobs, their specs (canonical JSON), status history,
// progress, attempts, the latest engine checkpoint of each running job (state only: the
// series rows sampled so far are stored beside it, as chunked float64 BLOBs, in the same
// transaction), and the outputs (the whole series, spectrum, results). Job state lives only
// here. sqlite3 appears in the store's own files alone (server/store: job_store.cpp for jobs,
// status and attempts, job_store_sweeps.cpp, job_store_outputs.cpp for checkpoints, series and
// outputs, job_store_schema.cpp, and the internal job_store_impl.h and sqlite_statement.h).
// Every method is safe to call from several threads (one connection per call site is not
// needed: the store serialises on an internal mutex and SQLite's busy timeout).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "job_document.h"  // JobStatus, toString, parseJobStatus
#include "sandpile/series.h"

namespace sandpile {


struct StoreError : std::runtime_error {
  explicit StoreError(const std::string& what, bool transient_ = false, bool storage_ = false)
      : std::runtime_error(what), transient(transient_), storage(storage_) {}
  // The database was busy or locked by another connection past the busy timeout: trying again
  // later may succeed (JobRunner retries these with backoff for a while).
  bool transient = false;
  // The store's storage could not write: disk or quota full (SQLITE_FULL), an I/O error
  // (SQLITE_IOERR: ENOSPC, EIO, EROFS of a read-only remount), a read-only file or folder
  // (SQLITE_READONLY), a file it cannot open or create (SQLITE_CANTOPEN: EACCES). SQLite keeps
  // the database intact; the write succeeds once the storage can take it again, so JobRunner
  // keeps the job's state and retries until it does (docs/reliability.md "Storage faults").
  // A damaged file (SQLITE_CORRUPT, SQLITE_NOTADB) is neither.
  bool storage = false;
};

struct StoreOptions {
  int busy_timeout_ms = 5000;  // how long a statement waits for another connection's lock [ms]
};

// One run of a job by a worker: started, and how it ended ("running" while it runs, or
// when the process ended during it and no server has looked since).
struct JobAttempt {
  int number = 0;  // 1, 2, ...
  std::string started, ended;  // RFC 3339 UTC; ended "" while running
  // running | finished | failed | dismissed | suspended (the server shut down in order) |
  // process_ended (the process died during it: killed, crashed, out of memory)
  std::string outcome;
};

struct JobRecord {
  std::string id;               // 32 lowercase hex characters
  std::int64_t seq = 0;         // creation order, for cursor paging
  JobStatus status = JobStatus::Accepted;
  std::string spec_json;        // canonical job spec
  std::string idempotency_key;  // empty when none was given
  std::string created, started, finished, updated;  // RFC 3339 UTC ("" when not yet)
  std::string message;
  double progress = 0;          // 0..100
  double sim_time = 0;          // simulated time reached [sqrt(d/g)]
  double steps_per_second = 0;  // recent speed
  double eta_seconds = -1;      // estimated seconds to finish, -1 when unknown
  // Sweeps (server/spec/sweep.h): the sweep a child job belongs to ("" for a single job), its grid
  // point and replica (-1 for a single job), and who runs it: "local" (this server's worker
  // pool) or "external" (exported to a batch system, e.g. SLURM, and imported back).
  std::string sweep_id;
  int sweep_point = -1, sweep_replica = -1;
  std::string executor = "local";
  int attempts = 0;             // runs started by a worker so far (job_attempts)
};

// A sweep: its request as submitted (canonical JSON), the cost estimate made before
// queueing, and whether it was dismissed. Its children are ordinary jobs.
struct SweepRecord {
  std::string id;
  std::int64_t seq = 0;
  std::string request_json, estimate_json;
  std::string executor = "local";
  std::string idempotency_key;
  std::string created, dismissed;  // RFC 3339 UTC; dismissed "" when not
};

// One child of a new sweep.
struct SweepChildSpec {
  std::string spec_json;
  int point = 0, replica = 0;
};

// What a finished job produced.
struct JobOutputs {
  Series series;                // names, units and values of every column
  std::string results_json;     // results.json content
  std::string spectrum_csv;     // spectrum.csv content ("" when none)
  std::string spectrum_json;    // the same as JSON ("" when none)
};

class JobStore {
 public:
  // Opens or creates the database at path (its folder must exist), sets WAL and a busy
  // timeout, and migrates the schema (PRAGMA user_version) from any earlier version. An
  // existing file is checked first through a read-only connection, which writes nothing to
  // it: a file that is not SQLite, is damaged (PRAGMA quick_check) or has a schema newer than
  // this build's is refused with a StoreError naming the file and the problem, left as it was.
  explicit JobStore(const std::string& path, StoreOptions options = {});
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  static constexpr int kSchemaVersion = 4;  // 3: job_attempts; 4: stored specs say k_lr_counts "all"
  int schemaVersion();

  // The database file's path as opened.
  const std::string& path() const;
  // Bytes the store takes on its disk: the database file and its write-ahead log.
  std::uint64_t diskBytes() const;
  // Bytes of the store's pages in use (page_count - freelist_count, in the latest snapshot):
  // what its data takes. Pages freed by deleteOutputs stay in the file (SQLite reuses them for
  // new rows) and the write-ahead log keeps its size (SQLite checkpoints it every 1000 pages and
  // reuses it), so this, not diskBytes, is what deleting data brings down; --max-store-mib is
  // held against it.
  std::uint64_t usedBytes();
  // One small write transaction (the schema version written again): whether the store can
  // write now. Throws the StoreError of the write that failed.
  void probeWrite();

  // A new accepted job, or, when idempotency_key is not empty and already used, the job
  // created with it (created = false).
  JobRecord createJob(const std::string& spec_json, const std::string& idempotency_key,
                      bool* created = nullptr);
  std::optional<JobRecord> job(const std::string& id);
  // Jobs in creation order with seq > after_seq, at most limit, optionally of one status and
  // of one sweep.
  std::vector<JobRecord> jobs(std::optional<JobStatus> status, int limit, std::int64_t after_seq,
                              const std::string& sweep_id = "");
  std::vector<std::string> idsWithStatus(JobStatus status);
  std::map<JobStatus, std::int64_t> countsByStatus();

  // A new sweep and all its children (accepted) in one transaction: either all are stored or
  // none. With an idempotency key already used, the sweep created with it (created = false).
  SweepRecord createSweep(const std::string& request_json, const std::string& estimate_json,
                          const std::string& executor, const std::vector<SweepChildSpec>& children,
                          const std::string& idempotency_key, bool* created = nullptr);
  std::optional<SweepRecord> sweep(const std::string& id);
  // Sweeps in creation order with seq > after_seq, at most limit.
  std::vector<SweepRecord> sweeps(int limit, std::int64_t after_seq);
  // A sweep's children ordered by grid point and replica.
  std::vector<JobRecord> sweepJobs(const std::string& sweep_id);
  // Marks the sweep dismissed (its children are dismissed one by one by the caller); false
  // when unknown or already dismissed.
  bool markSweepDismissed(const std::string& id);

  // Status change with its history row; sets started (running), finished (successful,
  // failed, dismissed) and updated. Returns false when the job does not exist or is already
  // in a final state (successful, failed, dismissed): a final state never changes.
  bool setStatus(const std::string& id, JobStatus status, const std::string& message);
  std::vector<std::pair<JobStatus, std::string>> statusHistory(const std::string& id);  // (status, at)
  // Allowed: accepted -> running | dismissed; running -> running (resumed after a restart:
  // keeps started) | successful | failed | dismissed. Any other change returns false.
  // Only a running job's progress moves (otherwise a no-op); a non-finite eta is stored as -1.
  void setProgress(const std::string& id, double progress, double sim_time,
                   double steps_per_second, double eta_seconds);

  // The latest checkpoint of a job replaces the previous one (a no-op for an unknown job).
  void saveCheckpoint(const std::string& id, std::uint64_t step, const std::vector<std::uint8_t>& bytes);
  // A running job's checkpoint of the state at `step` and, in the same transaction, the rows
  // of `series` (the whole series so far) that are not stored yet: what is stored is always a
  // checkpoint and the series up to it, whenever the process dies. False (nothing stored)
  // when the job is not running. StoreError when `series` does not extend the stored one.
  bool saveCheckpoint(const std::string& id, std::uint64_t step, const std::vector<std::uint8_t>& bytes,
                      const Series& series);
  std::optional<std::vector<std::uint8_t>> checkpoint(const std::string& id);
  // Deletes a job's checkpoint and stored series rows (its run starts again from the start).
  void discardProgress(const std::string& id);
  // Every stored column and row of a job's series (empty for an unknown job).
  Series series(const std::string& id);

  // Stores the outputs and marks the job successful in one transaction; false (and nothing
  // stored) when the job is no longer running (e.g. dismissed meanwhile). Series rows stored
  // already by saveCheckpoint are kept and the rest appended (outputs.series is the whole
  // series); the checkpoint is deleted. Reaching any final state deletes the checkpoint, and
  // a final state other than successful the stored series too.
  bool finishJob(const std::string& id, const JobOutputs& outputs, const std::string& message);

  // Deletes a final job's stored data (series, results, spectrum, any checkpoint), keeping the
  // job, its status and history; its message says when. False (nothing deleted) when the job
  // is unknown or not final. The space freed is reused by the store for new data.
  bool deleteOutputs(const std::string& id);

  // Attempts: beginAttempt records a new run of a job and returns its number; endAttempt
  // records how it ended (outcome as in JobAttempt). abandonAttempts marks the job's attempts
  // still "running" as process_ended (call it before running a job found running at start)
  // and returns how many of its attempts ended the process, these included.
  int beginAttempt(const std::string& id);
  void endAttempt(const std::string& id, int attempt, const std::string& outcome);
  int abandonAttempts(const std::string& id);
  std::vector<JobAttempt> attempts(const std::string& id);

  std::optional<std::string> results(const std::string& id);
  std::optional<std::string> spectrumCsv(const std::string& id);
  std::optional<std::string> spectrumJson(const std::string& id);
  // Column names and units of the stored series, in order (empty when none stored).
  std::vector<std::pair<std::string, std::string>> seriesColumns(const std::string& id);
  // Streams the stored series in row blocks: f(first_row, block) where block[c] holds the
  // values of columns[c] for rows first_row .. first_row + block[c].size(). Columns are the
  // requested names, in the requested order (each must exist, else StoreError naming it).
  // One block per stored chunk (8192 rows); the store is not locked while f runs, so f may
  // be slow or use the store. Returns the number of rows; 0 (f never called) for an unknown job.
  std::size_t readSeries(const std::string& id, const std::vector<std::string>& columns,
                         const std::function<void(std::size_t, const std::vector<std::vector<double>>&)>& f);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// RFC 3339 UTC timestamp of now, e.g. "2026-12-12T10:24:41.123Z".
std::string utcNow();

// Schema 4's rewrite of a job spec stored before it (canonical JSON): observables.k_lr_counts
// set to "all", what k_l and k_r counted then (the default is "pile" since issue 16), unless
// the spec names it; a text that is not a JSON object, or whose observables is not one, is
// returned as it is. Applied to every stored job and each sweep's base spec when the store
// migrates; the stored jobs' run fingerprints stay those they were written with.
std::string withStoredKlrCounts(const std::string& spec_json);

}  // namespace sandpile
