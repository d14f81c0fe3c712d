// A sweep request (api/sweep.schema.json): a base job spec, a grid of values for named spec
// fields and a number of replicas per grid point, expanded into child job specs, validated as a
// whole, and costed before anything is queued. Pure: JSON in, child specs and errors out; no
// store, no HTTP.
//
//   {"base": {job spec}, "grid": [{"field": "scene.feed.interval", "values": [1, 2, 5]}, ...],
//    "replicas": 12, "executor": "local" | "external", "t_star_reference_interval": 80,
//    "pile_seeds": "per_child" | "per_replica", "run_seeds": "per_child" | "per_replica",
//    "replica_offset": 0}
//
// Grid points are the Cartesian product of the axes, the last axis varying fastest. Replica r
// of a point (r from replica_offset, default 0) runs with run.seed = replicaSeed(base run.seed,
// the point's values, r): distinct
// for every child, and the same for the same request (a re-submitted sweep, or the same sweep
// run locally and on SLURM, gives bit-identical children). With "pile_seeds": "per_replica"
// replica r of every point also gets scene.pile.seed = pileReplicaSeed(base run.seed, r), the
// same at every point, so that the points of one replica start from one prepared pile
// (unless the base or the grid sets scene.pile.seed); "per_child" (the default) leaves it
// absent: each child's pile comes from its own run.seed. With "run_seeds": "per_replica"
// replica r of every point runs with run.seed = commonReplicaSeed(base run.seed, r): common
// random numbers, so that points that differ only in what is measured (an observable's
// reading, without feed pauses, whose end reads k_l and k_r) are the same trajectory, and a
// difference between points can be taken replica by replica. Under "per_child" (the default)
// every child's seed is distinct.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sandpile/config.h"

namespace sandpile {

struct SweepAxis {
  std::string field;                   // a job-spec field path, e.g. "scene.feed.interval"
  std::vector<nlohmann::json> values;  // as given
};

struct SweepChild {
  int point = 0, replica = 0;
  std::uint64_t seed = 0;
  JobConfig config;                    // the valid child spec
  std::string spec_json;               // its canonical JSON (what the store keeps)
};

// The paper's feed interval for the T_a and f(w) of T* = T_a / f(w) (§5.1: "(H, T) = (20d,
// 80)"), the default of a sweep's t_star_reference_interval (sweep_t_star.h) [sqrt(d/g)].
inline constexpr double kTStarReferenceInterval = 80.0;

struct SweepPlan {
  nlohmann::json base;                 // the base spec as given
  std::vector<SweepAxis> axes;
  int replicas = 1;
  std::string executor = "local";
  // The feed interval whose grid point gives each group's T* in the results (sweep_t_star.h)
  // [sqrt(d/g)]. In the canonical request only when not the default.
  double t_star_reference_interval = kTStarReferenceInterval;
  // "per_child" or "per_replica" (above). In the canonical request only when not the default.
  std::string pile_seeds = "per_child";
  // "per_child" or "per_replica" (above). In the canonical request only when not the default.
  std::string run_seeds = "per_child";
  // The first replica's index: replicas replica_offset .. replica_offset + replicas - 1, so that
  // a second sweep of the same request with replica_offset = the first's replicas gives new
  // seeds (and piles under "per_replica"). In the canonical request only when not 0.
  int replica_offset = 0;
  std::vector<nlohmann::json> points;  // per grid point: {"field": value, ...}
  std::vector<SweepChild> children;    // point-major, replica-minor
  nlohmann::json request;              // the request, canonical (what the store keeps)
};

struct SweepPlanResult {
  SweepPlan plan;
  std::vector<FieldError> errors;      // paths as the request spells them, e.g. "grid[0].values[2]"
  bool ok() const { return errors.empty(); }
};

// Limits of one request.
constexpr int kMaxSweepAxes = 8;
constexpr int kMaxSweepReplicas = 1000;
constexpr int kMaxSweepChildren = 10000;
constexpr int kMaxSweepReplicaOffset = 1000000;

// Nesting deeper than this in a request is refused before anything is built from it (a
// request nests 6 deep: grid, an axis, its values, a wall; deeper input is pathological, and
// the recursive dump and copy of a 400 000-deep document overflow the stack: issue 13,
// finding 1).
constexpr int kMaxSweepDepth = 32;

// Reads the JSON text of a request into `document`. On failure returns false with one error
// at path "" naming what is wrong (malformed JSON at byte N, a number that overflows a double
// such as 1e400, nesting deeper than kMaxSweepDepth), and `malformed` true when nlohmann's
// acceptor refuses the text too (the server answers 400 then, as for POST /jobs: 1e400 is
// one; 422 otherwise: too deep nesting of valid JSON).
bool parseSweepRequest(const std::string& text, nlohmann::json& document, FieldError& error, bool& malformed);

// Validates the request and every child spec. An error in a grid value is reported at
// "grid[i].values[j]" with the child-spec field's own allowed range; an error of the base spec
// at "base.<path>" (once, not once per child).
SweepPlanResult planSweep(const nlohmann::json& request);

// splitmix64 of the base seed, an FNV-1a hash of the point's canonical values and the replica
// index, kept to 53 bits (exact in every JSON reader).
std::uint64_t replicaSeed(std::uint64_t base_seed, const nlohmann::json& point_values, int replica);
// The run seed of replica r at every point under "run_seeds": "per_replica".
std::uint64_t commonReplicaSeed(std::uint64_t base_seed, int replica);
// The pile seed of replica r under "pile_seeds": "per_replica": splitmix64(base_seed xor
// splitmix64(0x70696c65 ("pile") + r)), kept to 53 bits; independent of the point.
std::uint64_t pileReplicaSeed(std::uint64_t base_seed, int replica);

// What a job will cost, from its spec alone: the cost model's (sandpile/cost_model.h) peak
// particles (the initial pile's lattice sites in 2D or 3D, the table, the fed particles),
// steps ((scene.pile.settle_time + run.transient + run.duration) / run.dt, plus the fed
// preparation's (scene.pile.feed_max_time + settle_time) / run.dt) and particle-steps, of
// which pile_particle_steps build the pile.
struct JobCostEstimate {
  double particles = 0, steps = 0, particle_steps = 0, pile_particle_steps = 0;
};
JobCostEstimate estimateJobCost(const JobConfig& config);

// The sweep's cost at `rate` particle-steps per second per worker, each pile counted once (the
// children that share a pile fingerprint, as "per_replica" pile seeds make them, build it
// once and load it from the pile cache): {"children", "piles",
// "particle_steps", "cpu_seconds", "cpu_hours", "wall_seconds" (on `workers` workers, the
// children spread evenly), "rate", "rate_source", "formula"}.
// pile_cached: whether the server's pile cache holds a child's initial pile already, so that
// no child builds it (counted in "cached_piles"); empty: every distinct pile is built once.
nlohmann::json estimateSweepCost(const SweepPlan& plan, double rate, const std::string& rate_source,
                                 int workers, const std::function<bool(const JobConfig&)>& pile_cached = {});

}  // namespace sandpile
