// The effects of a scene as objects (LAMMPS-style fixes): each declares the hook it runs at,
// its cadence (the next step it runs at, advanced by itself), and what it adds to the
// checkpoint. makeEffects builds the scene's list once, only with the effects that are on, in
// the run order; Simulation::step() runs the fixed physics stages and then, hook by hook, the
// effects whose step has come. An effect that sets the failure ends the step's effects.
//
// Adding an effect (docs/architecture.md "Add an effect"): a class below deriving from Effect,
// one line in makeEffects, its config fields with a cadence of its own, its part of the
// fingerprint (a static fingerprint() called from putEffectsFingerprint) when it changes
// results, and a test; no other effect changes.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sandpile/byte_stream.h"
#include "sandpile/simulation.h"

namespace sandpile {

// The hooks after the physics stages, in their run order.
enum class Hook : std::size_t {
  Population,   // removal, feeding: change the particle set (timed as feed_remove)
  Observation,  // sampling (timed as observe)
  Check,        // watchdog, freezing (timed as observe)
};
inline constexpr std::size_t kHookCount = 3;

class Effect {
 public:
  Effect(Hook hook, std::uint64_t first_step) : next_(first_step), hook_(hook) {}
  virtual ~Effect() = default;
  Hook hook() const { return hook_; }
  // The step after which it runs next; run() advances it.
  std::uint64_t next() const { return next_; }
  virtual void run(Simulation& sim) = 0;
  // The quiet-time jump (the sleeping effect's, sleeping.cpp): the step the simulation may
  // jump to from its current step, at most `limit` (0: none; a jump under way answers its
  // own end), and the jump itself, to that step or, cut short by Simulation::run(), to an
  // earlier one (the particles moved there; the simulation then sets its step and runs the
  // hooks whose step has come).
  virtual std::uint64_t quietUntil(Simulation&, std::uint64_t /*limit*/) { return 0; }
  virtual void jumpTo(Simulation&, std::uint64_t /*step*/) {}
  // Its part of the checkpoint: the next step, then its own state.
  void save(const Simulation& sim, ByteWriter& w) const {
    w.put(next_);
    saveState(sim, w);
  }
  void load(Simulation& sim, ByteReader& r) {
    next_ = r.get<std::uint64_t>();
    loadState(sim, r);
  }

 protected:
  virtual void saveState(const Simulation&, ByteWriter&) const {}
  virtual void loadState(Simulation&, ByteReader&) {}

  // What an effect may reach of the simulation (Simulation befriends this class only).
  static const JobConfig& config(const Simulation& s) { return s.config_; }
  static SimulationState& state(Simulation& s) { return s.state_; }
  static Series& series(Simulation& s) { return s.series_; }
  static std::string& failure(Simulation& s) { return s.failure_; }
  static std::uint64_t& fed(Simulation& s) { return s.fed_; }
  static bool& feedingOn(Simulation& s) { return s.feeding_on_; }
  static std::uint64_t& removed(Simulation& s) { return s.removed_; }
  static std::size_t& frozen(Simulation& s) { return s.frozen_; }
  static std::size_t bodyWidth(const Simulation& s) { return s.body_width_; }
  static std::size_t spawn(Simulation& s, double x, double y, double z, double r) {
    return s.spawn(x, y, z, r);
  }
  static std::size_t& sleeping(Simulation& s) { return s.sleeping_; }
  static const Integrator& integrator(const Simulation& s) { return *s.integrator_; }
  static SleepStats& sleepStats(Simulation& s) { return s.sleep_stats_; }
  // Reorders the particles so that new index k holds old particle order[k], the first
  // new_fixed of them immovable (Particles::permute), with the neighbour list (renumber:
  // pairs of two fixed particles leave it, kept aside with sleeping) and the wall histories in
  // step; returns old index -> new index. Freezing and sleeping use it.
  static std::vector<std::uint32_t> regroup(Simulation& s, const std::vector<std::uint32_t>& order,
                                            std::size_t new_fixed);

  std::uint64_t next_;

 private:
  Hook hook_;
};

// The effects' parts of the run fingerprint (runFingerprint, sandpile/fingerprint.h): each
// effect class declares its own (feeding, sampling, freezing, watchdog). Removal's fields are
// in the pile's fingerprint, since the pile builder's settle runs removal too.
void putEffectsFingerprint(ByteWriter& w, const JobConfig& c);

// Freezing (freezing.cpp): the effect for initial-pile particles with ids below `ids`, checked
// every `every` steps, and its part of the run fingerprint.
std::unique_ptr<Effect> makeFreezing(const JobConfig& c, std::uint64_t every, std::uint64_t ids);
void putFreezingFingerprint(ByteWriter& w, const JobConfig& c);

// Feeding (feeding.cpp): one drop every scene.feed.interval, with the mode-memory pauses
// (scene.feed.pauses) when on, and its part of the run fingerprint.
std::unique_ptr<Effect> makeFeeding(const JobConfig& c);
void putFeedingFingerprint(ByteWriter& w, const JobConfig& c);

// k_l, k_r (paper §4.1) of the mobile particles, as observables.k_lr_counts has them; with
// "pile", inPile holds the contact flags (else it is not read). Sampling records them, the feed
// pauses end on them: the same sums, so the same bits at the same step.
struct SideEnergies {
  double left = 0, right = 0;  // [m g d]
};
SideEnergies sideEnergies(const Particles& p, const JobConfig& cfg, const std::vector<std::uint8_t>& inPile);

// Sleeping (sleeping.cpp): the effect of scene.effects.sleeping, run at every step, and its
// part of the run fingerprint. It is also the simulation's quiet-time skipper (QuietTime).
std::unique_ptr<Effect> makeSleeping(const JobConfig& c);
void putSleepingFingerprint(ByteWriter& w, const JobConfig& c);

// The steps of `time` at step dt (rounded).
std::uint64_t stepsFor(double time, double dt);

// The scene's effects that are on, in run order, from the config (and, for freezing, the
// initial state's ids). resuming: the effects' state comes next from a checkpoint (load()),
// so nothing is sized from the state's counts, which are not yet checked (a damaged next_id
// must not size an allocation: tests/fuzz_test.cpp).
std::vector<std::unique_ptr<Effect>> makeEffects(const JobConfig& config,
                                                 const SimulationState& initial,
                                                 std::uint64_t transient_steps, bool sampling,
                                                 bool resuming);

}  // namespace sandpile
