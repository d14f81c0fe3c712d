// The effects of a scene as objects (LAMMPS-style fixes): each declares the hook it runs at,
// its cadence (the next step it runs at, advanced by itself), and what it adds to the
// checkpoint. makeEffects builds the scene's list once, only with the effects that are on, in
// the run order; Simulation::step() runs the fixed physics stages and then, hook by hook, the
// effects whose step has come. An effect that sets the failure ends the step's effects.
//
// Each hook hands its effects a view (PopulationView, ObservationView, CheckView): what the
// effects of that hook may read and change, and nothing else of the simulation; the particle
// sets change only through the state's operations (particle_sets.h).
//
// Adding an effect (docs/architecture.md "Add an effect"): a class deriving from the effect
// base of its hook (PopulationEffect, ObservationEffect, CheckEffect), one line in makeEffects, its config fields with a cadence of its own, its part of the
// fingerprint (a static fingerprint() called from putEffectsFingerprint) when it changes
// results, and a test; no other effect changes.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sandpile/byte_stream.h"
#include "sandpile/integrator.h"
#include "sandpile/simulation.h"

namespace sandpile {

// The hooks after the physics stages, in their run order.
enum class Hook : std::size_t {
  Population,   // removal, feeding: change the particle set (timed as feed_remove)
  Observation,  // sampling (timed as observe)
  Check,        // watchdog, freezing, sleeping (timed as observe)
};
inline constexpr std::size_t kHookCount = 3;

// ---- What each hook is handed: a narrow view of the state, built by Simulation for the
// step. Every hook reads the job, the step and the state with its sets; what it may change
// is its view's own.

class StateView {
 public:
  StateView(const JobConfig& config, const SimulationState& state, std::uint64_t step,
            const EffectRecords& records)
      : config_(config), state_(state), records_(records), step_(step) {}
  const JobConfig& config() const { return config_; }
  std::uint64_t step() const { return step_; }
  double time() const { return static_cast<double>(step_) * config_.run.dt; }
  const SimulationState& state() const { return state_; }
  const Particles& particles() const { return state_.particles; }
  IndexRange set(ParticleSet s) const { return state_.set(s); }
  const EffectRecords& records() const { return records_; }
  std::vector<std::uint8_t> contactFlags() const { return sandpile::contactFlags(state_, config_.scene); }

 private:
  const JobConfig& config_;
  const SimulationState& state_;
  const EffectRecords& records_;
  std::uint64_t step_;
};

// Population (removal, feeding): adds and removes awake particles, and keeps their counts.
class PopulationView : public StateView {
 public:
  PopulationView(const JobConfig& config, SimulationState& state, std::uint64_t step,
                 EffectRecords& records, const Integrator& integrator)
      : StateView(config, state, step, records), state_(state), records_(records), integrator_(integrator) {}
  // A new awake particle at rest (z only in 3D), overlapping nothing: its first-step force
  // is its weight alone, and its integrator history is primed from it.
  std::size_t spawn(double x, double y, double z, double r);
  // Removes the awake particles with keep[i] == 0 (SimulationState::removeAwake).
  void removeAwake(const std::vector<std::uint8_t>& keep) { state_.removeAwake(keep); }
  double landingHeight(double x, double r) const {
    return sandpile::landingHeight(state_, config().scene, x, r);
  }
  using StateView::records;
  EffectRecords& records() { return records_; }

 private:
  SimulationState& state_;
  EffectRecords& records_;
  const Integrator& integrator_;
};

// Observation (sampling): appends to the series.
class ObservationView : public StateView {
 public:
  ObservationView(const JobConfig& config, const SimulationState& state, std::uint64_t step,
                  const EffectRecords& records, Series& series)
      : StateView(config, state, step, records), series_(series) {}
  Series& series() { return series_; }

 private:
  Series& series_;
};

// Check (watchdog, freezing, sleeping): may stop the run, change the motion of the particles
// (not their number), move them between sets, and prime their integrator history.
class CheckView : public StateView {
 public:
  CheckView(const JobConfig& config, SimulationState& state, std::uint64_t step,
            EffectRecords& records, const Integrator& integrator, std::string& failure)
      : StateView(config, state, step, records), state_(state), records_(records),
        integrator_(integrator), failure_(failure) {}
  // Ends the run with a diagnostic (Simulation::failure()): no effect runs after it.
  void fail(std::string diagnostic) { failure_ = std::move(diagnostic); }
  using StateView::particles;
  Particles& particles() { return state_.particles; }
  SimulationState::Moved move(const std::vector<std::uint32_t>& members, ParticleSet from, ParticleSet to) {
    return state_.move(members, from, to);
  }
  const Integrator& integrator() const { return integrator_; }
  SleepStats& sleepStats() { return records_.sleep; }

 private:
  SimulationState& state_;
  EffectRecords& records_;
  const Integrator& integrator_;
  std::string& failure_;
};

// A checkpoint's effect sections read back (Simulation::fromCheckpoint): what each effect
// saved of the state and the records goes back where it was.
class RestoreView : public StateView {
 public:
  RestoreView(const JobConfig& config, SimulationState& state, std::uint64_t total_steps,
              EffectRecords& records)
      : StateView(config, state, 0, records), state_(state), records_(records), total_steps_(total_steps) {}
  using StateView::particles;
  Particles& particles() { return state_.particles; }
  NeighbourList& neighbours() { return state_.neighbours; }
  using StateView::records;
  EffectRecords& records() { return records_; }
  // The checkpoint's count of a set (ParticleSets::restore); false when it cannot be.
  bool restoreSet(ParticleSet s, std::size_t n) { return state_.sets.restore(s, n); }
  std::uint64_t totalSteps() const { return total_steps_; }

 private:
  SimulationState& state_;
  EffectRecords& records_;
  std::uint64_t total_steps_;
};

class Effect {
 public:
  Effect(Hook hook, std::uint64_t first_step) : next_(first_step), hook_(hook) {}
  virtual ~Effect() = default;
  Hook hook() const { return hook_; }
  // The step after which it runs next; run() advances it.
  std::uint64_t next() const { return next_; }
  // Its part of the checkpoint: the next step, then its own state.
  void save(const StateView& v, ByteWriter& w) const {
    w.put(next_);
    saveState(v, w);
  }
  void load(RestoreView& v, ByteReader& r) {
    next_ = r.get<std::uint64_t>();
    loadState(v, r);
  }

 protected:
  virtual void saveState(const StateView&, ByteWriter&) const {}
  virtual void loadState(RestoreView&, ByteReader&) {}

  std::uint64_t next_;

 private:
  Hook hook_;
};

// The effects of each hook, run with its view.
class PopulationEffect : public Effect {
 public:
  explicit PopulationEffect(std::uint64_t first_step) : Effect(Hook::Population, first_step) {}
  virtual void run(PopulationView& v) = 0;
};
class ObservationEffect : public Effect {
 public:
  explicit ObservationEffect(std::uint64_t first_step) : Effect(Hook::Observation, first_step) {}
  virtual void run(ObservationView& v) = 0;
};
class CheckEffect : public Effect {
 public:
  explicit CheckEffect(std::uint64_t first_step) : Effect(Hook::Check, first_step) {}
  virtual void run(CheckView& v) = 0;
  // The quiet-time jump (the sleeping effect's, sleeping.cpp): the step the simulation may
  // jump to from its current step, at most `limit` (0: none; a jump under way answers its
  // own end), and the jump itself, to that step or, cut short by Simulation::run(), to an
  // earlier one (the particles moved there; the simulation then sets its step and runs the
  // hooks whose step has come).
  virtual std::uint64_t quietUntil(CheckView&, std::uint64_t /*limit*/) { return 0; }
  virtual void jumpTo(CheckView&, std::uint64_t /*step*/) {}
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
