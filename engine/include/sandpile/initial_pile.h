// The initial pile (paper §2: "a initial sandpile which is large to cover the table").
// Built quickly, not by single drops: a hex lattice of polydisperse disks filling a heap over
// the table is given small random velocities and settles under the scene's own laws; disks
// that spill over the table's ends are removed. With scene.pile.preparation "fed" that heap
// is then fed until stationary (sandpile/pile_preparation.h). The prepared state is cached on
// disk, keyed by pileFingerprint(), so jobs with the same (w, pile seed, parameters) do not
// rebuild it.
#pragma once

#include <optional>
#include <string>

#include "sandpile/cancel.h"
#include "sandpile/config.h"
#include "sandpile/pile_preparation.h"
#include "sandpile/simulation.h"

namespace sandpile {

// The table alone: floor(w) fixed disks of diameter 1, centres on y = 0, touching, centred
// at x = 0.
Particles makeTable(const SceneConfig& scene);

// The settled lattice heap from the pile seed (pileSeed()), whatever scene.pile.preparation
// says. Deterministic in the config: the same config gives the same bytes. A set `cancel`
// stops the lattice fill (checked every row or layer) and the settle (checked every step) by
// throwing Cancelled.
SimulationState buildLatticePile(const JobConfig& config, const CancelToken* cancel = nullptr);

// The initial pile as scene.pile.preparation says: preparePile(config, cancel).state.
SimulationState buildInitialPile(const JobConfig& config, const CancelToken* cancel = nullptr);

// A pile from the cache or built now (PileCache::load).
struct PileLoad {
  SimulationState state;
  std::optional<PilePreparationRecord> record;  // set for "fed"
  bool built = false;     // built now, not read from the cache
  std::string rejected;   // why a cache file of this key was not used ("" when none was refused)
};

// The cache files (engine/src/pile_cache.cpp): pile-<pileFingerprint>.bin, a magic number, the
// key, the payload's length and FNV-1a checksum, then the particles, the neighbour list and,
// for "fed", the preparation's record. A file is read as hostile: a wrong magic, key, length
// or checksum, a record or a state that is not one this config can have (table, counts,
// finite values, indices in range) is refused, and the pile is rebuilt and written anew. The
// format before issue 16 (no length, no checksum, no record) is still read for "lattice".
class PileCache {
 public:
  // dir empty: no caching, every call builds.
  explicit PileCache(std::string dir) : dir_(std::move(dir)) {}
  // The prepared pile for this config, from the cache when it holds a good file, else built
  // (and written). A build stops with Cancelled when `cancel` is set (nothing is cached then)
  // and throws PilePreparationFailed as preparePile does.
  PileLoad load(const JobConfig& config, const CancelToken* cancel = nullptr) const;
  // The cached pile alone, never building: nullopt when there is no good file, with `why` set
  // when there was a file and it was refused.
  std::optional<PileLoad> read(const JobConfig& config, std::string* why = nullptr) const;
  // load(config, cancel).state; `built` tells whether it had to be built.
  SimulationState get(const JobConfig& config, bool* built = nullptr,
                      const CancelToken* cancel = nullptr) const;
  std::string pathFor(const JobConfig& config) const;

 private:
  std::string dir_;
};

}  // namespace sandpile
