// The sandpile simulation, 2D or 3D: a scene resolved once into its contact model, integrator
// and the list of effects it needs, advanced by step(): the fixed physics stages (integrate,
// neighbours, contacts, integrate), then the effects' hook lists (effects.h: feeding, removal,
// sampling, watchdog, freezing; an effect that is off is not in the list). The hot stages are
// instantiated for the scene's dimension. See docs/architecture.md and docs/model.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sandpile/config.h"
#include "sandpile/contact_forces.h"
#include "sandpile/integrator.h"
#include "sandpile/neighbour_list.h"
#include "sandpile/particle_sets.h"
#include "sandpile/particles.h"
#include "sandpile/series.h"

namespace sandpile {

// Everything that evolves: enough to continue a simulation bit-identically.
// Its particle sets (particle_sets.h) change only through move, removeAwake and addAwake,
// which keep the particle arrays, the neighbour list and the wall histories in step.
struct SimulationState {
  Particles particles;
  NeighbourList neighbours;
  WallHistory wall_history;  // 2D: one per scene wall, 1 per particle; 3D: the plate, 3 per particle
  ParticleSets sets;         // a simulation starts with every fixed particle the table's

  IndexRange set(ParticleSet s) const { return sets.range(s, particles.size()); }
  // Values of wall_history per particle (the plate's shear has 3 components in 3D).
  std::size_t wallWidth() const { return particles.dimension == 3 ? 3 : 1; }

  struct Moved {
    std::vector<std::uint32_t> map;  // old index -> new index, every particle
    IndexRange range;                // where the moved particles are now
  };
  // Moves `members` (ascending indices, all of set `from`) into set `to`. They keep their
  // order and join `to` at its end next to `from` (its end when `to` comes first in the
  // layout, its beginning otherwise); every other particle keeps its set and its order. The
  // neighbour list is renumbered (pairs of two fixed particles leave it, or come back from
  // aside: NeighbourList::renumber) and the wall histories follow their particles.
  Moved move(const std::vector<std::uint32_t>& members, ParticleSet from, ParticleSet to);
  // Removes the awake particles with keep[i] == 0 (keep has one entry per particle, 1 for
  // every immovable one); returns old index -> new index (UINT32_MAX for the removed).
  std::vector<std::uint32_t> removeAwake(const std::vector<std::uint8_t>& keep);
  // A new awake particle at rest at the end (z only in 3D), its wall histories zero; the
  // neighbour list is rebuilt at the next step. Its forces and integrator history are the
  // caller's (PopulationView::spawn).
  std::size_t addAwake(double x, double y, double z, double r);
};

// Contact flags (1 where a particle overlaps another particle or a wall, and every sleeper),
// from the neighbour list.
std::vector<std::uint8_t> contactFlags(const SimulationState& state, const SceneConfig& scene);
// Height at which a falling disk of radius r at x first touches the pile or the table (2D).
double landingHeight(const SimulationState& state, const SceneConfig& scene, double x, double r);
// Per particle, the largest squared tangential velocity of one of its contact points relative
// to what it touches there (particles in contact, 2D walls, the 3D plate); 0 out of contact
// [g d]. The sleeping effect's rest measure "slip" (engine/src/contact_slip.cpp).
std::vector<double> contactSlip2(const SimulationState& state, const SceneConfig& scene);

// Wall-clock seconds spent in each stage of step().
struct StageTimes {
  double neighbours = 0, contacts = 0, integrate = 0, observe = 0, feed_remove = 0;
  double total() const { return neighbours + contacts + integrate + observe + feed_remove; }
};

// What the sleeping effect did (scene.effects.sleeping; all 0 without it).
// Counted in steps, so that the totals do not depend on how a run was cut into parts.
struct SleepStats {
  std::uint64_t asleep_particle_steps = 0;  // sum over particles of the steps they slept
  std::uint64_t particle_steps = 0;         // sum over pile particles of the steps simulated
  std::uint64_t skipped_steps = 0;  // steps jumped over with nothing awake but free flight
  std::uint64_t skips = 0;          // jumps
  std::uint64_t sleeps = 0;         // particles put to sleep
  std::uint64_t wakes_approach = 0; // woken by a moving particle within the margin
  std::uint64_t wakes_force = 0;    // woken by a change of the force of its awake contacts
  std::uint64_t wakes_neighbour = 0;// woken with a touching particle that woke
  double energy_removed = 0;        // kinetic energy zeroed when falling asleep [m g d]
};

// What the effects record for the simulation's readers (fedCount() and the others).
struct EffectRecords {
  std::uint64_t fed = 0, removed = 0;  // kept by Feeding and Removal
  bool feeding_on = true;              // kept by Feeding (scene.feed.pauses)
  SleepStats sleep;                    // kept by Sleeping
};

class Effect;
class PopulationEffect;
class ObservationEffect;
class CheckEffect;

class Simulation {
 public:
  // A job starting from `initial` (a settled pile or an empty table) at time 0.
  Simulation(const JobConfig& config, SimulationState initial);
  // Resumes from checkpoint() bytes written by a simulation of the same config, with
  // `recorded` the series it had sampled by then (the checkpoint holds state, not history:
  // its columns and row count must match, else std::runtime_error). Callers that store
  // checkpoints go through loadCheckpoint() (checkpoint.h), which checks them first.
  static Simulation fromCheckpoint(const JobConfig& config, const std::vector<std::uint8_t>& bytes,
                                   Series recorded);
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;
  ~Simulation();

  // One time step; with effects.sleeping and nothing awake but particles in free flight, one
  // jump over the quiet time instead (to the next effect's step at most, or the end, or the
  // end of run()), so stepCount() may advance by more than one.
  void step();
  void run(std::uint64_t steps) {
    stop_at_ = step_ + steps;
    while (step_ < stop_at_ && failure_.empty()) step();
    stop_at_ = ~0ULL;
  }

  std::uint64_t stepCount() const { return step_; }
  double time() const { return static_cast<double>(step_) * config_.run.dt; }
  // Steps of the whole job: transient + duration.
  std::uint64_t totalSteps() const { return total_steps_; }
  // True when the job's steps are done or the watchdog stopped the run (failure()).
  bool finished() const { return step_ >= total_steps_ || !failure_.empty(); }
  // The watchdog's diagnostic ("" while healthy): time, particle, quantity and value of the
  // first non-finite state value, excessive overlap or kinetic energy (run.max_overlap,
  // run.max_kinetic_energy); once set, step() does nothing.
  const std::string& failure() const { return failure_; }

  const JobConfig& config() const { return config_; }
  const Particles& particles() const { return state_.particles; }
  const NeighbourList& neighbours() const { return state_.neighbours; }
  const SimulationState& state() const { return state_; }
  const Series& series() const { return series_; }
  const StageTimes& stageTimes() const { return times_; }
  void setTiming(bool on) { timing_ = on; }
  std::uint64_t fedCount() const { return records_.fed; }
  // False while feeding is paused (scene.feed.pauses, the mode-memory experiment).
  bool feedingOn() const { return records_.feeding_on; }
  std::uint64_t removedCount() const { return records_.removed; }
  // The particle sets [table | frozen | sleeping | awake] (particle_sets.h).
  IndexRange set(ParticleSet s) const { return state_.set(s); }
  // Particles of the initial pile frozen so far (effects.freezing): set(ParticleSet::Frozen).
  std::size_t frozenCount() const { return state_.set(ParticleSet::Frozen).size(); }
  // Particles asleep (effects.sleeping): set(ParticleSet::Sleeping).
  std::size_t sleepingCount() const { return state_.set(ParticleSet::Sleeping).size(); }
  const SleepStats& sleepStats() const { return records_.sleep; }
  // The first particle that is not the table's: the pile is [pileBegin(), size()), frozen and
  // sleeping particles included.
  std::size_t pileBegin() const { return state_.set(ParticleSet::Table).end; }
  // Immovable + mobile particles, as LAMMPS counts them.
  std::size_t particleCount() const { return state_.particles.size(); }
  // Sum over the steps taken of the particles present (immovable included).
  std::uint64_t particleSteps() const { return particle_steps_; }

  // The dynamic state, enough to continue bit-identically, without the series (only its
  // row count): its size does not grow with the run's length.
  std::vector<std::uint8_t> checkpoint() const;
  // FNV-1a over the dynamic state and the series: a golden value for determinism tests.
  std::uint64_t stateHash() const;

  // Contact flags (1 where a particle overlaps another particle or a wall), from the list.
  std::vector<std::uint8_t> contactFlags() const { return sandpile::contactFlags(state_, config_.scene); }
  // Height at which a falling disk of radius r at x first touches the pile or the table (2D).
  double landingHeight(double x, double r) const {
    return sandpile::landingHeight(state_, config_.scene, x, r);
  }

 private:
  // The effects reach the state only through the view their hook hands them (effects.h).
  Simulation(const JobConfig& config, SimulationState initial, bool prime);
  void setUpSeries();
  void computeForces();
  // The effects whose step has come, hook by hook.
  void runHooks();
  // The quiet-time jump (effects.sleeping): the step it may jump to, or 0 when it may not.
  std::uint64_t quietTarget();

  JobConfig config_;
  SimulationState state_;
  std::unique_ptr<ContactForces> forces_;
  std::unique_ptr<Integrator> integrator_;
  Series series_;
  StageTimes times_;
  bool timing_ = true;

  std::uint64_t step_ = 0;
  std::uint64_t total_steps_ = 0;
  std::uint64_t transient_steps_ = 0;
  std::string failure_;
  EffectRecords records_;
  std::uint64_t stop_at_ = ~0ULL;        // run()'s end: no jump beyond it
  std::uint64_t particle_steps_ = 0;
  // The scene's effects, built once (makeEffects), in their run order, and the hooks' lists
  // of them in that order.
  std::vector<std::unique_ptr<Effect>> effects_;
  std::vector<PopulationEffect*> population_;
  std::vector<ObservationEffect*> observation_;
  std::vector<CheckEffect*> check_;
  CheckEffect* quiet_time_ = nullptr;  // the sleeping effect when it may jump (sleeping.skip)
};

}  // namespace sandpile
