// Hashes of configurations: what identifies a settled initial pile (for the snapshot cache)
// and what a checkpoint must match to be resumed.
#pragma once

#include <cstdint>

#include "sandpile/config.h"

namespace sandpile {

// Everything the initial pile depends on: the scene without feeding, dt, integrator, skin,
// the pile seed (pileSeed()), and for scene.pile.preparation "fed" the preparation's fields
// and the drops it makes (the lattice key is what it was before issue 16).
std::uint64_t pileFingerprint(const JobConfig& config);
// Everything a run depends on, bar its duration (a run may be resumed to go on longer).
std::uint64_t runFingerprint(const JobConfig& config);

}  // namespace sandpile
