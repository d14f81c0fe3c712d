// The fuzz targets (tests/fuzz_test.cpp, scripts/fuzz.sh): one function per parser that takes
// untrusted bytes, runs everything the service runs on them, and reports whether the input was
// accepted. A target may refuse an input (a FieldError, or for the checkpoint loader a
// std::runtime_error); it must never crash, hang or throw anything else. The checkpoint target
// is the one place that names the loader: point it at the runner's loader entry point when
// there is one.
#pragma once

#include <cstdint>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "jobspec.h"
#include "sandpile/cost_model.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"
#include "sweep.h"

namespace sandpile::fuzz {

// POST /jobs: the spec parser, then what the server does with a valid spec (the caps from the
// cost model, the canonical form stored and read back).
inline bool jobSpecTarget(const std::string& text) {
  const SpecResult spec = parseJobSpec(text);
  if (!spec.ok()) return false;
  (void)checkCaps(spec.config, ResourceCaps{});
  const SpecResult again = parseJobSpec(canonicalJson(spec.config));
  if (!again.ok() || canonicalJson(again.config) != canonicalJson(spec.config))
    throw std::logic_error("canonical form does not read back: " + canonicalJson(spec.config));
  return true;
}

// POST /sweeps: the request parser, the plan and the per-child caps and cost of the server.
inline bool sweepTarget(const std::string& text) {
  nlohmann::json document;
  FieldError error;
  bool malformed = false;
  if (!parseSweepRequest(text, document, error, malformed)) return false;
  const SweepPlanResult plan = planSweep(document);
  if (!plan.ok()) return false;
  for (const SweepChild& c : plan.plan.children)
    if (c.replica == 0) (void)checkCaps(c.config, ResourceCaps{});
  (void)estimateSweepCost(plan.plan, 2e7, "fuzz", 2);
  return true;
}

// The checkpoint parser under the checksum envelope (loadCheckpoint, sandpile/checkpoint.h,
// refuses damaged bytes before they reach it; tests/checkpoint_test.cpp covers the envelope):
// the state bytes of a job of `config` with `recorded` the series sampled by then. A
// std::runtime_error is its refusal.
inline bool checkpointTarget(const JobConfig& config, const std::vector<std::uint8_t>& bytes,
                             const Series& recorded) {
  try {
    const Simulation sim = Simulation::fromCheckpoint(config, bytes, recorded);
    return sim.stepCount() <= sim.totalSteps();
  } catch (const std::runtime_error&) {
    return false;
  }
}

// The pile cache's loader (PileCache::read, sandpile/initial_pile.h): `file` written as the
// cache file of `config` in `dir`, then read as the runner reads it. Refusal is nullopt with a
// reason; accepted means a pile came back.
inline bool pileCacheTarget(const JobConfig& config, const std::string& dir, const std::vector<std::uint8_t>& file) {
  const PileCache cache(dir);
  {
    std::ofstream out(cache.pathFor(config), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(file.size()));
    if (!out) throw std::runtime_error("cannot write " + cache.pathFor(config));
  }
  std::string why;
  const std::optional<PileLoad> pile = cache.read(config, &why);
  if (!pile && why.empty()) throw std::logic_error("a refused pile file without a reason");
  return pile.has_value();
}

}  // namespace sandpile::fuzz
