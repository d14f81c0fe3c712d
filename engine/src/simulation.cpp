#include "sandpile/simulation.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "effects.h"
#include "sandpile/contact_law_table.h"
#include "sandpile/fingerprint.h"
#include "sandpile/observable_table.h"

namespace sandpile {
namespace {

constexpr std::uint32_t kCheckpointMagic = 0x4b435053;  // "SPCK"
// 2: AB3's second history; 3: the dimension; 4: the effects' sections (effects.h), each
// effect that is on writing its next step and its own state, in the list's order; 5: the
// series' row count instead of its values (the checkpoint holds state, not history).
constexpr std::uint32_t kCheckpointVersion = 5;

// Adds the wall-clock time of a scope to one stage's total.
class StageTimer {
 public:
  StageTimer(double& total, bool on) : total_(on ? &total : nullptr) {
    if (total_) start_ = std::chrono::steady_clock::now();
  }
  ~StageTimer() {
    if (total_)
      *total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double* total_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

Simulation::Simulation(const JobConfig& config, SimulationState initial)
    : Simulation(config, std::move(initial), true) {}
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;
Simulation::~Simulation() = default;

Simulation::Simulation(const JobConfig& config, SimulationState initial, bool prime)
    : config_(config), state_(std::move(initial)) {
  const RunConfig& run = config_.run;
  const SceneConfig& scene = config_.scene;
  if (state_.particles.size() == 0) state_.particles.dimension = scene.dimension;
  if (state_.particles.dimension != scene.dimension)
    throw std::invalid_argument("initial state has dimension " +
                                std::to_string(state_.particles.dimension) + ", the scene " +
                                std::to_string(scene.dimension));
  forces_ = makeContactForces(scene, run.dt);
  const bool rotation = scene.effects.rotation && lawInfo(scene.contact.tangential).spring;
  integrator_ = makeIntegrator(run.integrator, run.dt, rotation, scene.dimension);
  state_.particles.setHistory(integrator_->history());  // only what the integrator reads
  // Every fixed particle of the initial state is the table's; a checkpoint's effects restore
  // the frozen and sleeping counts (their sections).
  state_.sets = ParticleSets::tableOf(state_.particles.fixed);
  if (prime) {
    // A fresh neighbour list sized for this model's history; histories carried over when
    // the initial state brings a list of the same width.
    if (state_.neighbours.historyWidth() != forces_->historyWidth())
      state_.neighbours = NeighbourList(run.skin, forces_->historyWidth());
    else if (state_.neighbours.skin() != run.skin)
      state_.neighbours.setSkin(run.skin);
    const std::size_t bodies = scene.dimension == 3 ? (scene.table ? 1 : 0) : scene.walls.size();
    state_.wall_history.assign(bodies,
                               std::vector<double>(state_.particles.size() * state_.wallWidth(), 0.0));
  }
  transient_steps_ = stepsFor(run.transient, run.dt);
  total_steps_ = transient_steps_ + stepsFor(run.duration, run.dt);
  setUpSeries();
  // The scene's effects, once: those that are off are not in the lists.
  effects_ = makeEffects(config_, state_, transient_steps_, !series_.columns().empty(), !prime);
  for (const auto& e : effects_) {
    switch (e->hook()) {
      case Hook::Population: population_.push_back(static_cast<PopulationEffect*>(e.get())); break;
      case Hook::Observation: observation_.push_back(static_cast<ObservationEffect*>(e.get())); break;
      case Hook::Check: check_.push_back(static_cast<CheckEffect*>(e.get())); break;
    }
  }
  if (scene.effects.sleeping) {
    const bool lastForce = scene.sleeping.force_steps == 2;
    if (!state_.particles.sleep_state || state_.particles.sleep_last != lastForce)
      state_.particles.setSleepState(lastForce);
    state_.neighbours.keepAside(true);
    if (scene.sleeping.skip) quiet_time_ = check_.back();  // makeEffects puts it last
  }
  if (prime) {
    // Seed the integrator history from the forces of the initial state, without letting this
    // extra evaluation advance the contact histories.
    if (state_.neighbours.needsRebuild(state_.particles)) state_.neighbours.rebuild(state_.particles);
    const std::vector<double> saved = state_.neighbours.history();
    const WallHistory savedWalls = state_.wall_history;
    computeForces();
    state_.neighbours.history() = saved;
    state_.wall_history = savedWalls;
    integrator_->prime(state_.particles, 0, state_.particles.size());
  }
}

// The observable table's columns (sandpile/observable_table.h), in the order Sampling pushes them.
void Simulation::setUpSeries() {
  for (const ObservableColumn& c : seriesColumns(config_)) series_.addColumn(c.name, c.unit);
}

void Simulation::computeForces() {
  if (state_.neighbours.needsRebuild(state_.particles)) state_.neighbours.rebuild(state_.particles);
  forces_->compute(state_.particles, state_.neighbours, config_.scene.walls, state_.wall_history);
}

// One time step: the stages in order, each timed; or, with nothing awake but free flight
// (effects.sleeping), one jump over the quiet time (docs/model.md "Sleeping").
void Simulation::step() {
  if (!failure_.empty()) return;
  Particles& p = state_.particles;
  if (quiet_time_) {
    if (const std::uint64_t planned = quietTarget()) {
      const std::uint64_t to = std::min(planned, stop_at_);  // run() may end inside a jump
      {
        StageTimer t(times_.integrate, timing_);
        CheckView view(config_, state_, step_, records_, *integrator_, failure_);
        quiet_time_->jumpTo(view, to);
      }
      particle_steps_ += p.size() * (to - step_);
      step_ = to;
      runHooks();
      return;
    }
  }
  {
    StageTimer t(times_.integrate, timing_);
    integrator_->beforeForces(p);
  }
  {
    StageTimer t(times_.neighbours, timing_);
    if (state_.neighbours.needsRebuild(p)) state_.neighbours.rebuild(p);
  }
  {
    StageTimer t(times_.contacts, timing_);
    forces_->compute(p, state_.neighbours, config_.scene.walls, state_.wall_history);
  }
  {
    StageTimer t(times_.integrate, timing_);
    integrator_->afterForces(p);
  }
  ++step_;
  particle_steps_ += p.size();
  runHooks();
}

// The next step any effect but the skipper runs at and the end bound the jump. run()'s end
// does not: a jump it cuts short goes on where it stopped, to the same step, so the bits do
// not depend on how a run is cut into parts.
std::uint64_t Simulation::quietTarget() {
  std::uint64_t limit = total_steps_;
  for (const auto& e : effects_)
    if (e.get() != quiet_time_) limit = std::min(limit, e->next());
  CheckView view(config_, state_, step_, records_, *integrator_, failure_);
  return quiet_time_->quietUntil(view, limit);
}

namespace {
// One hook's list with its view; false when an effect failed the run (the step's effects end).
template <class List, class View>
bool runList(const List& list, View& view, std::uint64_t step, const std::string& failure,
             double& stage, bool timing) {
  for (auto* e : list) {
    if (e->next() != step) continue;
    if (!failure.empty()) return false;
    StageTimer t(stage, timing);
    e->run(view);
  }
  return true;
}
}  // namespace

// The hooks' lists, in hook order, each with its view.
void Simulation::runHooks() {
  PopulationView population(config_, state_, step_, records_, *integrator_);
  if (!runList(population_, population, step_, failure_, times_.feed_remove, timing_)) return;
  ObservationView observation(config_, state_, step_, records_, series_);
  if (!runList(observation_, observation, step_, failure_, times_.observe, timing_)) return;
  CheckView check(config_, state_, step_, records_, *integrator_, failure_);
  runList(check_, check, step_, failure_, times_.observe, timing_);
}

std::vector<std::uint8_t> contactFlags(const SimulationState& state, const SceneConfig& scene) {
  const Particles& p = state.particles;
  std::vector<std::uint8_t> flag(p.size(), 0);
  const bool sphere = p.dimension == 3;
  for (const Pair& q : state.neighbours.pairs()) {
    const double dx = p.x[q.j] - p.x[q.i], dy = p.y[q.j] - p.y[q.i];
    const double dz = sphere ? p.z[q.j] - p.z[q.i] : 0.0;
    const double reach = p.radius[q.i] + p.radius[q.j];
    if (dx * dx + dy * dy + dz * dz < reach * reach) flag[q.i] = flag[q.j] = 1;
  }
  // A sleeper rests on something: it fell asleep in contact and nothing has moved it since.
  const IndexRange sleeping = state.set(ParticleSet::Sleeping);
  std::fill(flag.begin() + static_cast<std::ptrdiff_t>(sleeping.begin),
            flag.begin() + static_cast<std::ptrdiff_t>(sleeping.end), std::uint8_t{1});
  if (sphere && scene.table) {  // the plate
    const double plate = 0.5 * scene.table_width;
    for (std::size_t i = state.set(ParticleSet::Table).end; i < p.size(); ++i)  // frozen particles count
      if (p.z[i] < p.radius[i] && p.x[i] * p.x[i] + p.y[i] * p.y[i] <= plate * plate) flag[i] = 1;
  }
  for (const Wall& w : scene.walls)
    for (std::size_t i = p.fixed; i < p.size(); ++i)
      if ((p.x[i] - w.px) * w.nx + (p.y[i] - w.py) * w.ny < p.radius[i]) flag[i] = 1;
  return flag;
}

double landingHeight(const SimulationState& state, const SceneConfig& scene, double x, double r) {
  const Particles& p = state.particles;
  const std::vector<std::uint8_t> inPile = contactFlags(state, scene);
  double h = std::numeric_limits<double>::lowest();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (i >= p.fixed && !inPile[i]) continue;  // falling particles are not the surface
    const double reach = p.radius[i] + r, dx = x - p.x[i];
    if (std::abs(dx) < reach) h = std::max(h, p.y[i] + std::sqrt(reach * reach - dx * dx));
  }
  for (const Wall& w : scene.walls)
    if (w.ny > 0) h = std::max(h, w.py + (r - (x - w.px) * w.nx) / w.ny);
  return h == std::numeric_limits<double>::lowest() ? r : h;
}

std::vector<std::uint8_t> Simulation::checkpoint() const {
  ByteWriter w;
  w.put(kCheckpointMagic);
  w.put(kCheckpointVersion);
  w.put(runFingerprint(config_));
  w.put(step_);
  state_.particles.serialize(w);
  state_.neighbours.serialize(w);
  w.put<std::uint64_t>(state_.wall_history.size());
  for (const auto& h : state_.wall_history) w.putVector(h);
  w.put<std::uint64_t>(series_.rows());
  // The effects' sections; the fingerprint fixes which effects the scene has.
  w.put<std::uint64_t>(effects_.size());
  const StateView view(config_, state_, step_, records_);
  for (const auto& e : effects_) e->save(view, w);
  return std::move(w.bytes());
}

Simulation Simulation::fromCheckpoint(const JobConfig& config, const std::vector<std::uint8_t>& bytes,
                                      Series recorded) {
  ByteReader r(bytes);
  if (r.get<std::uint32_t>() != kCheckpointMagic) throw std::runtime_error("not a sandpile checkpoint");
  if (r.get<std::uint32_t>() != kCheckpointVersion)
    throw std::runtime_error("checkpoint format version not supported");
  if (r.get<std::uint64_t>() != runFingerprint(config))
    throw std::runtime_error("checkpoint was written for a different job configuration");
  const auto step = r.get<std::uint64_t>();
  SimulationState state;
  state.particles.deserialize(r);
  state.neighbours.deserialize(r);
  // The structure the constructor and the step rely on, checked before either runs: a
  // damaged checkpoint is refused here rather than trusted (tests/fuzz_test.cpp).
  const Particles& p = state.particles;
  if (p.dimension != config.scene.dimension) throw std::runtime_error("checkpoint: dimension differs from the job's");
  const std::size_t bodies = config.scene.dimension == 3 ? (config.scene.table ? 1 : 0) : config.scene.walls.size();
  if (r.get<std::uint64_t>() != bodies) throw std::runtime_error("checkpoint: wall histories differ from the scene's bodies");
  state.wall_history.resize(bodies);
  for (auto& h : state.wall_history) {
    r.getVector(h);
    if (h.size() != p.size() * (config.scene.dimension == 3 ? 3 : 1))
      throw std::runtime_error("checkpoint: a wall history differs from the particle count");
  }
  Simulation sim(config, std::move(state), false);
  if (sim.state_.neighbours.historyWidth() != sim.forces_->historyWidth())
    throw std::runtime_error("checkpoint: its contact history width differs from the model's");
  const auto rows = r.get<std::uint64_t>();
  const auto& expected = sim.series_.columns();
  bool same = recorded.columns().size() == expected.size();
  for (std::size_t c = 0; same && c < expected.size(); ++c)
    same = recorded.columns()[c].name == expected[c].name &&
           recorded.columns()[c].unit == expected[c].unit &&
           recorded.columns()[c].values.size() == rows;
  if (expected.empty()) same = same && rows == 0;
  if (!same)
    throw std::runtime_error("checkpoint at " + std::to_string(rows) +
                             " samples: the recorded series does not match (" +
                             std::to_string(recorded.columns().size()) + " columns, " +
                             std::to_string(recorded.rows()) + " rows)");
  sim.series_ = std::move(recorded);
  if (r.get<std::uint64_t>() != sim.effects_.size())
    throw std::runtime_error("checkpoint has another list of effects");
  RestoreView view(config, sim.state_, sim.total_steps_, sim.records_);
  for (const auto& e : sim.effects_) e->load(view, r);
  if (!r.atEnd()) throw std::runtime_error("checkpoint has trailing bytes");
  sim.step_ = step;
  return sim;
}

std::uint64_t Simulation::stateHash() const {
  const Particles& p = state_.particles;
  std::uint64_t h = 0xcbf29ce484222325ULL;
  auto mix = [&h](const auto& v) {
    h = fnv1a(reinterpret_cast<const std::uint8_t*>(v.data()), v.size() * sizeof(v[0]), h);
  };
  for (const auto* a : {&p.x, &p.y, &p.vx, &p.vy, &p.omega, &p.radius}) mix(*a);
  if (p.dimension == 3)
    for (const auto* a : {&p.z, &p.vz, &p.omega_x, &p.omega_y}) mix(*a);
  for (const auto& c : series_.columns()) mix(c.values);
  return h;
}

}  // namespace sandpile
