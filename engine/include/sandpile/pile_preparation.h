// The "fed" preparation of the initial pile (scene.pile.preparation; issue 16, "The pile's
// state at large T"; docs/model.md "The initial pile"). At a large feed interval a run adds
// few grains to the pile it starts from (125 to ~1000 over 1e4 time units at T = 80, w = 80),
// so it measures that pile as much as the feeding. The fed preparation takes the settled
// lattice heap, feeds it with the scene's own drops (position, H, contact laws; removal on) at
// scene.pile.feed_interval, and watches two window means, the particles over the table and
// the slope, until they stop drifting; then it stops feeding, settles for
// scene.pile.settle_time, and that state is the initial pile. In 3D (issue 29 item 5) the same
// on the plate: the lattice cone fed above the origin, surveyed in cylindrical coordinates.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sandpile/cancel.h"
#include "sandpile/config.h"
#include "sandpile/simulation.h"

namespace sandpile {

// Time between two looks at the pile inside a drift window [sqrt(d/g)].
inline constexpr double kPileSurveyInterval = 1.0;

// One look at a pile (3D: the same over the plate with rho = sqrt(x^2 + y^2) for |x|: the
// count with rho <= w/2, h in annuli of 1 d from the axis, floor(w/2) of them, 0 where empty,
// fitted against rho over w/8 <= rho <= 3w/8).
struct PileSurvey {
  // Mobile particles touching another particle, a table disk or a wall (the pile, not the
  // grains in flight) with |x| <= w/2 [1].
  double count = 0;
  // The heap's slope: the surface height h(x) in bins of 1 d from -w/2 (floor(w) bins, the
  // last reaching w/2) is the top y + r of the highest pile particle over the table in the bin
  // (the table's top, 0.5, where none is); slope = minus the least-squares gradient of h
  // against |x| over the bins whose centre lies in the middle half of each half-table,
  // w/8 <= |x| <= 3w/8, both halves in one fit (the top and the feet are left out) [1].
  double slope = 0;
};
PileSurvey surveyPile(const Simulation& sim);

// One drift window: its end (feeding time since the lattice heap settled) and the means of
// the surveys inside it (every kPileSurveyInterval).
struct PileWindow {
  double end_time = 0;     // [sqrt(d/g)]
  double mean_count = 0;   // [1]
  double mean_slope = 0;   // [1]
};

// What the fed preparation did: results.json's "pile_preparation", stored beside the pile in
// the pile cache.
struct PilePreparationRecord {
  std::uint64_t seed = 0;          // the pile seed (pileSeed())
  PileSurvey lattice;              // the settled lattice heap, as the feeding starts
  std::vector<PileWindow> windows; // every window, in order
  double converged_at = 0;         // end of the window that completed the convergence [sqrt(d/g)]
  std::uint64_t fed = 0;           // drops while feeding [1]
  std::uint64_t removed = 0;       // particles removed while feeding and settling [1]
  PileSurvey prepared;             // the prepared pile, after its settle
};

// A pile preparation that cannot finish: not converged by scene.pile.feed_max_time, or the
// watchdog stopped its run. The message names the fields and the values. The job fails.
class PilePreparationFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PreparedPile {
  SimulationState state;
  std::optional<PilePreparationRecord> record;  // set for "fed"
};

// The initial pile for the config: the settled lattice heap (buildLatticePile), and with
// scene.pile.preparation "fed" the preparation above. Deterministic in the config. A set
// `cancel` stops it within a step (Cancelled); an unconverged or blown-up preparation throws
// PilePreparationFailed.
PreparedPile preparePile(const JobConfig& config, const CancelToken* cancel = nullptr);

// The config of the preparation's feeding run: the job's scene and run with the feeding of
// scene.pile.feed_interval (no pauses, removal on), no sleeping or freezing (the pile depends
// on neither, as the lattice settle does not), nothing observed, scene.pile.feed_max_time
// long, seeded with preparationFeedSeed(pileSeed(config)).
JobConfig preparationFeedingConfig(const JobConfig& config);

// The run.seed of the preparation's feeding: a splitmix64 mix of the pile seed, so that its
// drops are not the job's own drops (those come from run.seed's feed stream).
std::uint64_t preparationFeedSeed(std::uint64_t pile_seed);

// The message of a record that cannot be a "fed" preparation of this config ("" when it can):
// every value finite, windows in order at multiples of scene.pile.drift_window, counts within
// the particles there can be, convergence at the last window. For records read from disk.
std::string recordProblem(const JobConfig& config, const PilePreparationRecord& record,
                          std::size_t particles);

}  // namespace sandpile
