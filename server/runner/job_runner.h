// Runs jobs from the store in a worker pool of its own (never in HTTP threads): each worker
// takes an accepted job and runs the job pipeline (sandpile/job_pipeline.h) on it, with
// progress updates, and checkpoints that store the series sampled so far beside the state,
// then stores the outputs. A job found running at start (the process ended during it) resumes
// from its last checkpoint, bit-identically; a damaged checkpoint restarts it from the start
// with a warning in its status message.
//
// Durability and stopping (docs/reliability.md "Durability and shutdown"):
// - dismiss() stops a running job within a second, in any stage (pile build, steps,
//   calibration, analysis); requestStop() (shutdown) has every running job write a final
//   checkpoint and stop, and takes no more work.
// - Each run of a job is an attempt in the store; a job whose attempts ended the process
//   max_process_ends times is failed at start instead of resumed again.
// - Store errors that are transient (SQLITE_BUSY) are retried with backoff for
//   store_retry_seconds. Storage errors (disk full, I/O error, read-only: StoreError::storage)
//   never fail a job: the worker keeps the job's state in memory and retries the write with
//   backoff (20 ms doubling to 1 s) until it succeeds, the job is dismissed or the server
//   stops (the job then stays as the store last recorded it and resumes at the next start);
//   each failure and success is reported to storage() (docs/reliability.md "Storage faults").
//   Any other error fails the job, and an error while failing it is logged: no exception
//   leaves a worker.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "job_store.h"
#include "sandpile/cancel.h"
#include "sandpile/config.h"
#include "sandpile/cost_model.h"
#include "storage_health.h"

namespace sandpile {

struct RunnerOptions {
  int workers = 1;                     // worker threads
  std::string pile_cache = "var/piles";
  double progress_interval = 0.5;      // seconds between progress updates in the store [s]
  double checkpoint_interval = 10.0;   // seconds between checkpoints [s]
  // A job whose runs ended the process (killed, crashed, out of memory) this many times is
  // failed when found at start, with a message saying so, instead of resumed again [1].
  int max_process_ends = 3;
  // How long a store error that is transient (database busy or locked) is retried, with
  // backoff from 20 ms doubling to 1 s, before it counts as a failure [s].
  double store_retry_seconds = 10.0;
  // New work (POST /jobs, POST /sweeps) is refused with 507 while the store takes this many
  // bytes or more on its disk (database and write-ahead log; --max-store-mib) [bytes] ...
  double max_store_bytes = 16384.0 * 1024 * 1024;
  // ... or its filesystem has fewer bytes free than this (--min-free-mib), so that the running
  // jobs, their checkpoints and results still find room [bytes].
  double min_free_bytes = 64.0 * 1024 * 1024;
  // While a place is in a storage episode, it is probed with a small write this often, so that
  // the episode ends within seconds of space returning even when no job writes [s].
  double storage_probe_seconds = 0.5;
  // A finished job's particle-steps per second enter the measured rate (measuredRate, the
  // sweep estimates' rate) when its step loop ran at least this long (shorter runs time
  // mostly overhead) and it neither sleeps nor freezes [s].
  double min_rate_seconds = 0.5;
  // The per-job resource caps of the cost model (sandpile/cost_model.h), checked once more
  // before the job runs (capProblem): a job stored by a server with looser caps, or queued
  // before a restart with tighter ones, is refused, not run. Infinite: no check here. The
  // server sets the caps of its --max-particles, --max-particle-steps, --max-job-memory,
  // --max-profile-values.
  ResourceCaps caps{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
};

class JobRunner {
 public:
  JobRunner(JobStore& store, RunnerOptions options);
  ~JobRunner();  // stop()
  // Queues every accepted job and every job left running, oldest first (jobs of an external
  // executor stay in the store for their batch system). A job whose attempts ended the
  // process max_process_ends times is failed instead.
  // First it takes the measured rate (measuredRate) from the results of the last jobs in the
  // store, so that it survives a restart.
  void resumeFromStore();
  // Queues a job. Jobs are taken fairly across groups, round robin: each sweep is one group
  // (its children in order), each single job a group of its own, so a large sweep does not
  // starve jobs submitted after it. group "" means the job's own id.
  void enqueue(const std::string& id, const std::string& group = "");
  // Dismisses a job: a queued one never starts, a running one stops within a second and its
  // worker is free again. Returns false if the job is unknown or already final.
  bool dismiss(const std::string& id);
  int busyWorkers() const { return busy_.load(); }
  std::uint64_t simulatedSteps() const { return steps_.load(); }
  int workers() const { return static_cast<int>(threads_.size()); }
  // The folder of the initial piles' cache ("" for none).
  const std::string& pileCache() const { return options_.pile_cache; }
  // The engine's speed on this machine: median particle-steps per second of one worker over
  // the last (up to 20) jobs this runner finished; 0 when none has finished yet.
  double measuredRate(int* jobs = nullptr) const;
  // Jobs waiting in the queue.
  std::size_t queued() const;
  // Shutdown, without waiting: no job starts any more, and each running job writes a final
  // checkpoint and stops (it stays "running" in the store and resumes at the next start).
  void requestStop();
  // requestStop(), then waits for the workers.
  void stop();

  // The storage episodes of the store and the pile cache (storage_health.h).
  StorageHealth& storage() { return storage_; }
  const StorageHealth& storage() const { return storage_; }
  // Why new work must be refused with 507 now (the store cannot write, is at
  // max_store_bytes, or its filesystem is under min_free_bytes free), or nothing.
  std::optional<std::string> storageRefusal() const;
  double maxStoreBytes() const { return options_.max_store_bytes; }

  // The one place where a job is checked against the service's caps before it runs (the
  // HTTP layer refuses at POST; this catches jobs stored under other caps): why the job may
  // not run, or nothing.
  std::optional<std::string> capProblem(const JobConfig& config) const;

 private:
  void work();
  void runJob(const std::string& id, const CancelToken& token);
  // Marks the job failed (and its attempt, when > 0); never throws: a store that cannot
  // record it is logged and the job stays as the store has it.
  void fail(const std::string& id, const std::string& message, int attempt = 0) noexcept;
  // f(), retried with backoff while it throws a transient StoreError, for up to
  // options_.store_retry_seconds, or a storage StoreError, until f() succeeds, `token` (the
  // job's) is set or the runner stops (the last error is then thrown). Reports to storage_.
  template <class F>
  auto withRetry(F&& f, const CancelToken* token = nullptr) -> decltype(f());
  // Probes the places in an episode every options_.storage_probe_seconds until stop().
  void watchStorage();
  // After a run that built its pile: whether the pile cache took it (reported to storage_).
  void checkPileCache(const JobConfig& config);

  JobStore& store_;
  RunnerOptions options_;
  bool takeNext(std::string& id);  // under mutex_

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::map<std::string, std::deque<std::string>> queues_;  // per group
  std::deque<std::string> turns_;                          // groups with queued jobs, in turn
  std::deque<double> rates_;                               // recent jobs' particle-steps/s
  void seedRatesFromStore();                               // rates_ from the store's last jobs
  void seedRates(std::deque<double>& found);               // its reading, which may throw
  std::set<std::string> cancelled_;
  std::map<std::string, std::shared_ptr<CancelToken>> running_;  // the token of each running job
  bool stopping_ = false;
  std::atomic<bool> stop_requested_{false};  // stopping_, readable without mutex_
  StorageHealth storage_;
  std::thread watcher_;                      // watchStorage()
  std::condition_variable watch_wake_;       // wakes watcher_ to stop
  std::atomic<int> busy_{0};
  std::atomic<std::uint64_t> steps_{0};
  std::vector<std::thread> threads_;
};

}  // namespace sandpile
