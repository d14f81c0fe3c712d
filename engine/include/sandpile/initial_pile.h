// The initial pile (paper §2: "a initial sandpile which is large to cover the table").
// Built quickly, not by single drops: a hex lattice of polydisperse disks filling a heap over
// the table is given small random velocities and settles under the scene's own laws; disks
// that spill over the table's ends are removed. The settled state is cached on disk, keyed
// by pileFingerprint(), so jobs with the same (w, seed, parameters) do not rebuild it.
#pragma once

#include <string>

#include "sandpile/cancel.h"
#include "sandpile/config.h"
#include "sandpile/simulation.h"

namespace sandpile {

// The table alone: floor(w) fixed disks of diameter 1, centres on y = 0, touching, centred
// at x = 0.
Particles makeTable(const SceneConfig& scene);

// Deterministic in the config: the same config gives the same bytes. A set `cancel` stops the
// lattice fill (checked every row or layer) and the settle (checked every step) by throwing
// Cancelled.
SimulationState buildInitialPile(const JobConfig& config, const CancelToken* cancel = nullptr);

class PileCache {
 public:
  // dir empty: no caching, every call builds.
  explicit PileCache(std::string dir) : dir_(std::move(dir)) {}
  // The settled pile for this config; `built` tells whether it had to be built. A build stops
  // with Cancelled when `cancel` is set (nothing is cached then).
  SimulationState get(const JobConfig& config, bool* built = nullptr,
                      const CancelToken* cancel = nullptr) const;
  std::string pathFor(const JobConfig& config) const;

 private:
  std::string dir_;
};

}  // namespace sandpile
