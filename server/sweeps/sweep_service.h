// Sweeps on top of the store and the runner (no HTTP here): submitting a planned sweep, its
// status document, dismissing it, and its results table (one row per grid point, the
// replicas pooled by aggregateReplicas) with the plots of alpha. A sweep's children are
// ordinary jobs; this class only groups them.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "job_runner.h"
#include "job_store.h"
#include "sweep.h"

namespace sandpile {

struct SweepOptions {
  // A sweep whose estimate exceeds this is refused [CPU hours].
  double max_cpu_hours = 48.0;
  // particle-steps per second per worker used for estimates until this server has timed
  // jobs of its own. Measured on the 2-core AMD EPYC of docs/sweeps.md: the 70 children of
  // api/examples/sweep-alpha-w20.json ran at a median 3.9e7 (1.3e7 at T = 1, where falling
  // grains force list rebuilds), and the pile, calibration and analysis add to it; 2e7 made
  // that sweep's estimate 1.3x its real time.
  double default_rate = 2.0e7;
};

// A sweep's results table and plots as computed once for one state of its children.
struct SweepOutputs {
  std::pair<int, int> generation{-1, -1};  // children successful, children final
  nlohmann::json results;                  // results()
  std::string results_csv;                 // resultsCsv(results)
  std::string alpha_svg;                   // alphaSvg(results, "")
  std::string ratio_svg;                   // alphaVsRatioSvg(results): against the paper's T / T*
};

// One child of a sweep as the sweep's time to finish sees it.
struct ChildTime {
  JobStatus status = JobStatus::Accepted;
  double cost = 0;          // estimated particle-steps (sandpile/cost_model.h)
  double fraction = 0;      // of it done, 0..1
  double eta_seconds = -1;  // a running child's own estimate (from its engine's speed), -1 unknown
  double seconds = -1;      // a successful child's worker seconds (protocol/job_cost.h), -1 unknown
};

struct SweepEta {
  double seconds = 0;  // until every child is final
  std::string basis;   // "children finished" or "rate"; "" when every child is final
};

// A local sweep's time to finish on `workers` workers. A child left takes its own ETA while
// it runs and has one; otherwise its cost not yet done times the seconds per particle-step
// of this sweep's successful children when any has its seconds (basis "children finished":
// the estimate's error is the same for siblings), else 1 / rate (basis "rate", the server's
// particle-steps per second). Running children hold a worker each; the queued ones go, in
// order, to the worker free first. Workers busy with other jobs are not counted.
SweepEta sweepEta(const std::vector<ChildTime>& children, int workers, double rate);

class SweepService {
 public:
  SweepService(JobStore& store, JobRunner& runner, SweepOptions options);
  ~SweepService();  // stops the outputs worker
  SweepService(const SweepService&) = delete;
  SweepService& operator=(const SweepService&) = delete;

  const SweepOptions& options() const { return options_; }
  // The estimate of a plan at this server's rate (measured, else the default).
  nlohmann::json estimate(const SweepPlan& plan) const;

  // Stores the sweep and its children, and queues them on the local workers (executor
  // "local"); an "external" sweep's children wait for sandpile-sweep export/import.
  SweepRecord submit(const SweepPlan& plan, const nlohmann::json& estimate,
                     const std::string& idempotency_key, bool* created);

  // {"sweepID", "status", "counts", "progress", "eta_seconds", ...} (api/openapi.yaml).
  nlohmann::json status(const SweepRecord& sweep) const;
  // Dismisses every child not yet final and marks the sweep dismissed; the children dismissed.
  int dismiss(const SweepRecord& sweep);

  // {"sweepID", "complete", "axes", "rows": [...]}: one row per grid point, from its
  // successful replicas; rows are recomputed only when a point gains a finished replica.
  nlohmann::json results(const SweepRecord& sweep);
  // results() with its CSV and plots, for the request threads: computed by one worker thread
  // of this service, once for each state of the children (a child that finishes makes a new
  // one), and kept for every later request; concurrent requests for a state not computed yet
  // wait for the one computation. Null if the worker did not answer within wait_seconds.
  std::shared_ptr<const SweepOutputs> outputs(const SweepRecord& sweep, double wait_seconds = 120);
  // Outputs computed by the worker so far (each a results table, its CSV and two plots).
  std::uint64_t outputsComputed() const { return computed_.load(); }

  // The same table as CSV, one row per grid point, under a '# units:' line.
  static std::string resultsCsv(const nlohmann::json& results);
  // alpha against x_field (default the feed interval when on the grid, else the first
  // axis), one line per combination of the other axes, error bars of one standard error.
  static std::string alphaSvg(const nlohmann::json& results, const std::string& x_field);
  // alpha against T / T* (the paper's Fig. aTaTs: T* = T_a / f(w) of the line's point at the
  // sweep's t_star_reference_interval, sweep_t_star.h), one line per combination of the axes
  // other than the feed interval; a line without T* is left out and named in the note.
  // t_star "point": against each point's own T_s / T_a (Ts_over_Ta) instead.
  static std::string alphaVsRatioSvg(const nlohmann::json& results, const std::string& t_star = "reference");

 private:
  nlohmann::json pointRow(int point, const nlohmann::json& parameters,
                          const std::vector<JobRecord>& children);

  JobStore& store_;
  JobRunner& runner_;
  SweepOptions options_;
  struct CachedRow {
    int successful = -1;
    int finished = -1;
    nlohmann::json row;
  };
  // A child's estimated particle-steps, all and those of preparing its initial pile, and its
  // pile's cache file ("" without a cache), by job id (its spec never changes): status()
  // needs every child's, and parsing thousands of specs per poll would be wasted work.
  struct ChildCost {
    double total = 0, pile = 0;
    std::string pile_file;
  };
  ChildCost childCost(const JobRecord& job) const;
  // A successful child's worker seconds from its results (-1 unknown) and whether it built its
  // pile (its seconds hold the preparation), by job id: final.
  struct ChildSeconds {
    double seconds = -1;
    bool built_pile = true;
  };
  ChildSeconds childSeconds(const JobRecord& job) const;
  mutable std::mutex cost_mutex_;
  mutable std::map<std::string, ChildCost> costs_;
  mutable std::map<std::string, ChildSeconds> seconds_;
  std::mutex cache_mutex_;
  std::map<std::string, std::map<int, CachedRow>> cache_;  // sweep id -> point -> row

  // The outputs worker: sweep ids asked for, and the latest outputs of each sweep.
  void publish();
  std::mutex outputs_mutex_;
  std::condition_variable outputs_wake_, outputs_done_;
  std::set<std::string> outputs_pending_;    // asked for, not started
  std::set<std::string> outputs_computing_;  // in the worker's hands
  std::map<std::string, std::shared_ptr<const SweepOutputs>> outputs_;
  bool outputs_stopping_ = false;
  std::uint64_t failures_ = 0;  // computations that threw
  std::atomic<std::uint64_t> computed_{0};
  std::thread publisher_;
};

// The stored series of a successful job, every column.
Series loadSeries(JobStore& store, const std::string& job_id);

}  // namespace sandpile
