// Sweeps on top of the store and the runner (no HTTP here): submitting a planned sweep, its
// status document, dismissing it, and its results table (one row per grid point, the
// replicas pooled by aggregateReplicas) with the plots of alpha. A sweep's children are
// ordinary jobs; this class only groups them.
#pragma once

#include <map>
#include <mutex>
#include <string>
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

class SweepService {
 public:
  SweepService(JobStore& store, JobRunner& runner, SweepOptions options);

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
  // The same table as CSV, one row per grid point, under a '# units:' line.
  static std::string resultsCsv(const nlohmann::json& results);
  // alpha against x_field (default the feed interval when on the grid, else the first
  // axis), one line per combination of the other axes, error bars of one standard error.
  static std::string alphaSvg(const nlohmann::json& results, const std::string& x_field);
  // alpha against T_s / T_a, one line per combination of the axes other than the feed interval.
  static std::string alphaVsRatioSvg(const nlohmann::json& results);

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
  // A child's estimated cost, by job id (its spec never changes): status() needs every
  // child's, and parsing thousands of specs per poll would be wasted work.
  double childCost(const JobRecord& job) const;
  mutable std::mutex cost_mutex_;
  mutable std::map<std::string, double> costs_;
  std::mutex cache_mutex_;
  std::map<std::string, std::map<int, CachedRow>> cache_;  // sweep id -> point -> row
};

// The stored series of a successful job, every column.
Series loadSeries(JobStore& store, const std::string& job_id);

}  // namespace sandpile
