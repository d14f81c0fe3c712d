// A job's checkpoint as it is stored: the simulation's state bytes (Simulation::checkpoint(),
// no series) inside an envelope with a magic number, a format version, the payload's length
// and its FNV-1a 64 checksum, so that damaged bytes are recognised before they are parsed.
//
// loadCheckpoint is the one entry point for stored checkpoint bytes (the job pipeline and the
// fuzz harness use it): it never throws for the bytes' contents; whatever is wrong with them
// (truncated, flipped, another job's, inconsistent) comes back as an error message, and the
// caller restarts the job from its start.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sandpile/config.h"
#include "sandpile/series.h"
#include "sandpile/simulation.h"

namespace sandpile {

// The envelope around sim.checkpoint().
std::vector<std::uint8_t> sealCheckpoint(const Simulation& sim);

struct CheckpointLoad {
  std::optional<Simulation> simulation;  // set when the bytes were good
  std::string error;                     // why not, when they were not ("" when good)
  bool ok() const { return simulation.has_value(); }
};

// The simulation of `config` resumed from sealed bytes, with `recorded` the series sampled up
// to the checkpoint (its columns and row count must match the checkpoint's).
CheckpointLoad loadCheckpoint(const JobConfig& config, const std::vector<std::uint8_t>& bytes,
                              Series recorded = {});

}  // namespace sandpile
