// Runs jobs from the store in a worker pool of its own (never in HTTP threads): each worker
// takes an accepted job, runs the engine with periodic progress updates and checkpoints in the
// store, analyses the series, and stores the outputs. A job found running at start (the
// server was killed) resumes from its last checkpoint, bit-identically.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "job_store.h"

namespace sandpile {

struct RunnerOptions {
  int workers = 1;                     // worker threads
  std::string pile_cache = "var/piles";
  double progress_interval = 0.5;      // seconds between progress updates in the store
  double checkpoint_interval = 10.0;   // seconds between checkpoints
};

class JobRunner {
 public:
  JobRunner(JobStore& store, RunnerOptions options);
  ~JobRunner();  // stops the workers (running jobs stay "running" and resume next start)
  // Queues every accepted job and every job left running, oldest first (jobs of an external
  // executor stay in the store for their batch system).
  void resumeFromStore();
  // Queues a job. Jobs are taken fairly across groups, round robin: each sweep is one group
  // (its children in order), each single job a group of its own, so a large sweep does not
  // starve jobs submitted after it. group "" means the job's own id.
  void enqueue(const std::string& id, const std::string& group = "");
  // Dismisses a job: a queued one never starts, a running one stops within a second.
  // Returns false if the job is unknown or already final.
  bool dismiss(const std::string& id);
  int busyWorkers() const { return busy_.load(); }
  std::uint64_t simulatedSteps() const { return steps_.load(); }
  int workers() const { return static_cast<int>(threads_.size()); }
  // The engine's speed on this machine: median particle-steps per second of one worker over
  // the last (up to 20) jobs this runner finished; 0 when none has finished yet.
  double measuredRate(int* jobs = nullptr) const;
  // Jobs waiting in the queue.
  std::size_t queued() const;
  void stop();

 private:
  void work();
  void runJob(const std::string& id);
  void fail(const std::string& id, const std::string& message);

  JobStore& store_;
  RunnerOptions options_;
  bool takeNext(std::string& id);  // under mutex_

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::map<std::string, std::deque<std::string>> queues_;  // per group
  std::deque<std::string> turns_;                          // groups with queued jobs, in turn
  std::deque<double> rates_;                               // recent jobs' particle-steps/s
  std::set<std::string> cancelled_;
  bool stopping_ = false;
  std::atomic<int> busy_{0};
  std::atomic<std::uint64_t> steps_{0};
  std::vector<std::thread> threads_;
};

}  // namespace sandpile
