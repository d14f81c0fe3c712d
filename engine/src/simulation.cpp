#include "sandpile/simulation.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sandpile/fingerprint.h"

namespace sandpile {
namespace {

constexpr std::uint32_t kCheckpointMagic = 0x4b435053;  // "SPCK"
constexpr std::uint32_t kCheckpointVersion = 3;  // 2: AB3's second history; 3: the dimension
constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

std::uint64_t stepsFor(double time, double dt) {
  return static_cast<std::uint64_t>(std::llround(time / dt));
}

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
  const bool rotation = scene.effects.rotation && scene.effects.friction != FrictionLaw::None;
  integrator_ = makeIntegrator(run.integrator, run.dt, rotation, scene.dimension);
  body_width_ = scene.dimension == 3 ? 3 : 1;
  if (prime) {
    // A fresh neighbour list sized for this model's history; histories carried over when
    // the initial state brings a list of the same width.
    if (state_.neighbours.historyWidth() != forces_->historyWidth())
      state_.neighbours = NeighbourList(run.skin, forces_->historyWidth());
    else if (state_.neighbours.skin() != run.skin)
      state_.neighbours.setSkin(run.skin);
    const std::size_t bodies = scene.dimension == 3 ? (scene.table ? 1 : 0) : scene.walls.size();
    state_.wall_history.assign(bodies,
                               std::vector<double>(state_.particles.size() * body_width_, 0.0));
  }
  transient_steps_ = stepsFor(run.transient, run.dt);
  total_steps_ = transient_steps_ + stepsFor(run.duration, run.dt);
  sample_every_ = std::max<std::uint64_t>(1, stepsFor(run.sample_interval, run.dt));
  removal_every_ = std::max<std::uint64_t>(1, stepsFor(0.1, run.dt));
  if (scene.effects.feeding) next_feed_ = std::max<std::uint64_t>(1, stepsFor(scene.feed.interval, run.dt));
  if (scene.effects.removal) next_removal_ = removal_every_;
  next_check_ = removal_every_;
  freezing_ = scene.effects.freezing && scene.dimension == 3;
  if (freezing_) {
    rest_checks_needed_ = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::ceil(scene.freezing.rest_time / 0.1 - 1e-9)));
    // Only the initial pile qualifies (paper §6): fed particles have ids from here on.
    freeze_ids_ = state_.particles.next_id;
    // A resumed run reads its counts from the checkpoint (fromCheckpoint), whose next_id
    // is not to be trusted for an allocation before they are checked.
    rest_checks_.assign(prime ? freeze_ids_ : 0, 0);
  }
  setUpSeries();
  if (!series_.columns().empty()) next_sample_ = transient_steps_ + sample_every_;
  feed_rng_ = makeRng(run.seed, RngStream::Feed);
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

void Simulation::setUpSeries() {
  const Observables& o = config_.observables;
  if (!(o.x_top || o.k_lr || o.n_lr || o.count || o.kinetic_energy || o.theta)) return;
  series_.addColumn("t", "sqrt(d/g)");
  if (config_.scene.dimension == 3) {
    if (o.x_top) {
      series_.addColumn("rho_top", "d");
      series_.addColumn("phi_top", "rad");
      series_.addColumn("z_top", "d");
    }
    if (o.theta) series_.addColumn("theta", "rad");
    if (o.count) series_.addColumn("count", "1");
    if (o.kinetic_energy) series_.addColumn("kinetic_energy", "m g d");
    return;
  }
  if (o.x_top) {
    series_.addColumn("x_top", "d");
    series_.addColumn("y_top", "d");
  }
  if (o.k_lr) {
    series_.addColumn("k_l", "m g d");
    series_.addColumn("k_r", "m g d");
  }
  if (o.n_lr) {
    series_.addColumn("N_l", "1");
    series_.addColumn("N_r", "1");
  }
  if (o.count) series_.addColumn("count", "1");
  if (o.kinetic_energy) series_.addColumn("kinetic_energy", "m g d");
}

void Simulation::computeForces() {
  if (state_.neighbours.needsRebuild(state_.particles)) state_.neighbours.rebuild(state_.particles);
  forces_->compute(state_.particles, state_.neighbours, config_.scene.walls, state_.wall_history);
}

// One time step: the stages in order, each timed.
void Simulation::step() {
  if (!failure_.empty()) return;
  Particles& p = state_.particles;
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
  if (step_ == next_removal_ || step_ == next_feed_) {
    StageTimer t(times_.feed_remove, timing_);
    if (step_ == next_removal_) {
      removeFallen();
      next_removal_ += removal_every_;
    }
    if (step_ == next_feed_) feed();
  }
  if (step_ == next_sample_) {
    StageTimer t(times_.observe, timing_);
    observe();
    next_sample_ += sample_every_;
  }
  if (step_ == next_check_) {
    StageTimer t(times_.observe, timing_);
    checkHealth();
    if (freezing_ && failure_.empty()) freeze();
    next_check_ += removal_every_;
  }
}

// The watchdog: what a blow-up looks like before it poisons the series.
void Simulation::checkHealth() {
  const Particles& p = state_.particles;
  const RunConfig& run = config_.run;
  char buf[256];
  auto fail = [&](std::uint64_t id, const char* quantity, double value, const char* limit) {
    std::snprintf(buf, sizeof buf, "watchdog at t = %.17g: particle %llu: %s = %.17g (%s)", time(),
                  static_cast<unsigned long long>(id), quantity, value, limit);
    failure_ = buf;
  };
  const bool sphere = p.dimension == 3;
  double kinetic = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    const double values[] = {p.x[i], p.y[i], p.vx[i], p.vy[i], p.omega[i]};
    const char* names[] = {"x", "y", "vx", "vy", "omega"};
    for (int q = 0; q < 5; ++q)
      if (!std::isfinite(values[q])) return fail(p.id[i], names[q], values[q], "not finite");
    if (sphere) {
      const double more[] = {p.z[i], p.vz[i], p.omega_x[i], p.omega_y[i]};
      const char* moreNames[] = {"z", "vz", "omega_x", "omega_y"};
      for (int q = 0; q < 4; ++q)
        if (!std::isfinite(more[q])) return fail(p.id[i], moreNames[q], more[q], "not finite");
    }
    kinetic += sphere ? p.kineticEnergy<3>(i) : p.kineticEnergy(i);
  }
  const double perParticle = p.mobileCount() ? kinetic / p.mobileCount() : 0.0;
  if (perParticle > run.max_kinetic_energy) {
    std::snprintf(buf, sizeof buf,
                  "watchdog at t = %.17g: kinetic energy per particle = %.6g (run.max_kinetic_energy = %.6g)",
                  time(), perParticle, run.max_kinetic_energy);
    failure_ = buf;
    return;
  }
  for (const Pair& q : state_.neighbours.pairs()) {
    const double d = sphere ? std::hypot(p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i], p.z[q.j] - p.z[q.i])
                            : std::hypot(p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i]);
    const double overlap = p.radius[q.i] + p.radius[q.j] - d;
    const double smaller = 2 * std::min(p.radius[q.i], p.radius[q.j]);
    if (overlap > run.max_overlap * smaller) {
      std::snprintf(buf, sizeof buf,
                    "watchdog at t = %.17g: particles %llu and %llu: overlap = %.6g of the smaller "
                    "diameter (run.max_overlap = %.6g)",
                    time(), static_cast<unsigned long long>(p.id[q.i]),
                    static_cast<unsigned long long>(p.id[q.j]), overlap / smaller, run.max_overlap);
      failure_ = buf;
      return;
    }
  }
}

// Freezing (paper §6): a particle of the initial pile at rest (|v| and |omega| r below
// freezing.speed) at every check for freezing.rest_time joins the fixed prefix. The arrays are
// permuted so that the fixed prefix is [table | frozen | newly frozen], the mobile particles
// keep their order; the frozen particle's velocities are zeroed and its inverse mass and
// inertia set to 0 like the table's. What is fixed is never integrated, has no plate contact
// and no pairs with other fixed particles, so it costs only its pairs with mobile ones.
void Simulation::freeze() {
  Particles& p = state_.particles;
  const double limit2 = config_.scene.freezing.speed * config_.scene.freezing.speed;
  std::vector<std::uint32_t> chosen;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    const std::uint64_t id = p.id[i];
    if (id >= freeze_ids_) continue;
    const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
    const double w2 = (p.omega_x[i] * p.omega_x[i] + p.omega_y[i] * p.omega_y[i] +
                       p.omega[i] * p.omega[i]) * p.radius[i] * p.radius[i];
    if (v2 < limit2 && w2 < limit2) {
      if (++rest_checks_[id] >= rest_checks_needed_) chosen.push_back(static_cast<std::uint32_t>(i));
    } else {
      rest_checks_[id] = 0;
    }
  }
  if (chosen.empty()) return;
  const std::size_t n = p.size(), oldFixed = p.fixed, newFixed = oldFixed + chosen.size();
  std::vector<std::uint32_t> order;
  order.reserve(n);
  for (std::size_t i = 0; i < oldFixed; ++i) order.push_back(static_cast<std::uint32_t>(i));
  order.insert(order.end(), chosen.begin(), chosen.end());
  std::vector<std::uint8_t> isChosen(n, 0);
  for (auto i : chosen) isChosen[i] = 1;
  for (std::size_t i = oldFixed; i < n; ++i)
    if (!isChosen[i]) order.push_back(static_cast<std::uint32_t>(i));
  const std::vector<std::uint32_t> map = p.permute(order, newFixed);
  for (std::size_t i = oldFixed; i < newFixed; ++i) {
    p.vx[i] = p.vy[i] = p.vz[i] = 0.0;
    p.omega[i] = p.omega_x[i] = p.omega_y[i] = 0.0;
    p.inv_mass[i] = p.inv_inertia[i] = 0.0;
  }
  state_.neighbours.renumber(map, newFixed);
  const std::size_t w = body_width_;
  for (auto& h : state_.wall_history) {
    std::vector<double> permuted(h.size());
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t c = 0; c < w; ++c) permuted[k * w + c] = h[order[k] * w + c];
    h.swap(permuted);
  }
  frozen_ += chosen.size();
}

std::vector<std::uint8_t> Simulation::contactFlags() const {
  const Particles& p = state_.particles;
  std::vector<std::uint8_t> flag(p.size(), 0);
  const bool sphere = p.dimension == 3;
  for (const Pair& q : state_.neighbours.pairs()) {
    const double dx = p.x[q.j] - p.x[q.i], dy = p.y[q.j] - p.y[q.i];
    const double dz = sphere ? p.z[q.j] - p.z[q.i] : 0.0;
    const double reach = p.radius[q.i] + p.radius[q.j];
    if (dx * dx + dy * dy + dz * dz < reach * reach) flag[q.i] = flag[q.j] = 1;
  }
  if (sphere && config_.scene.table) {  // the plate
    const double plate = 0.5 * config_.scene.table_width;
    for (std::size_t i = p.fixed - frozen_; i < p.size(); ++i)  // frozen particles count
      if (p.z[i] < p.radius[i] && p.x[i] * p.x[i] + p.y[i] * p.y[i] <= plate * plate) flag[i] = 1;
  }
  for (const Wall& w : config_.scene.walls)
    for (std::size_t i = p.fixed; i < p.size(); ++i)
      if ((p.x[i] - w.px) * w.nx + (p.y[i] - w.py) * w.ny < p.radius[i]) flag[i] = 1;
  return flag;
}

double Simulation::landingHeight(double x, double r) const {
  const Particles& p = state_.particles;
  const std::vector<std::uint8_t> inPile = contactFlags();
  double h = std::numeric_limits<double>::lowest();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (i >= p.fixed && !inPile[i]) continue;  // falling particles are not the surface
    const double reach = p.radius[i] + r, dx = x - p.x[i];
    if (std::abs(dx) < reach) h = std::max(h, p.y[i] + std::sqrt(reach * reach - dx * dx));
  }
  for (const Wall& w : config_.scene.walls)
    if (w.ny > 0) h = std::max(h, w.py + (r - (x - w.px) * w.nx) / w.ny);
  return h == std::numeric_limits<double>::lowest() ? r : h;
}

// Feeding (paper §2): one disk every T, its lowest point H above where it first touches the
// pile at x_f. Draw order per drop: radius, then x_f (and side for case B).
void Simulation::feed() {
  const SceneConfig& s = config_.scene;
  const double half = 0.5 * s.table_width;
  const double r = feed_rng_.uniform(s.radius_min, s.radius_max);
  if (s.dimension == 3) {
    // 3D (paper §6): above the origin, the sphere's lowest point H' above the plate, lifted
    // above any sphere it would overlap (the previous drop still in flight).
    const Particles& p = state_.particles;
    double z = s.feed.height + r;
    for (bool moved = true; moved;) {
      moved = false;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double rho2 = p.x[i] * p.x[i] + p.y[i] * p.y[i], dz = z - p.z[i];
        const double reach = p.radius[i] + r;
        if (rho2 + dz * dz < reach * reach) {
          z = p.z[i] + std::sqrt(reach * reach - rho2) + 1e-9;
          moved = true;
        }
      }
    }
    spawn(0.0, 0.0, z, r);
    ++fed_;
    next_feed_ = stepsFor(static_cast<double>(fed_ + 1) * s.feed.interval, config_.run.dt);
    return;
  }
  double xf = 0.0;
  switch (s.feed.position) {
    case FeedPosition::Centre: break;
    case FeedPosition::Uniform: xf = feed_rng_.uniform(-half, half); break;
    case FeedPosition::Excluded: {
      const double side = feed_rng_.uniform() < 0.5 ? -1.0 : 1.0;
      xf = side * feed_rng_.uniform(s.feed.exclusion, half);
      break;
    }
  }
  double y = landingHeight(xf, r) + s.feed.height;
  // Never spawn overlapping another particle (e.g. the previous drop still in flight):
  // lift the new disk just above any disk it would overlap, until it overlaps none.
  const Particles& p = state_.particles;
  for (bool moved = true; moved;) {
    moved = false;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double dx = xf - p.x[i], dy = y - p.y[i], reach = p.radius[i] + r;
      if (dx * dx + dy * dy < reach * reach) {
        y = p.y[i] + std::sqrt(reach * reach - dx * dx) + 1e-9;
        moved = true;
      }
    }
  }
  spawn(xf, y, 0.0, r);
  ++fed_;
  next_feed_ = stepsFor(static_cast<double>(fed_ + 1) * s.feed.interval, config_.run.dt);
}

std::size_t Simulation::spawn(double x, double y, double z, double r) {
  Particles& p = state_.particles;
  const bool sphere = p.dimension == 3;
  const std::size_t i = sphere ? p.addSphere(x, y, z, r, false) : p.addDisk(x, y, r, false);
  for (auto& h : state_.wall_history) h.resize(h.size() + body_width_, 0.0);
  // It overlaps nothing, so its first-step force is its weight alone.
  const double weight = config_.scene.effects.gravity ? -p.mass[i] : 0.0;
  p.fx[i] = 0.0;
  p.fy[i] = sphere ? 0.0 : weight;
  if (sphere) p.fz[i] = weight;
  p.torque[i] = 0.0;
  integrator_->prime(p, i, i + 1);
  state_.neighbours.invalidate();
  return i;
}

void Simulation::removeFallen() {
  Particles& p = state_.particles;
  const double floorY = -config_.scene.removal_depth;
  const std::vector<double>& height = p.dimension == 3 ? p.z : p.y;  // 3D: off the plate
  std::size_t gone = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i) gone += height[i] < floorY;
  if (gone == 0) return;
  std::vector<std::uint8_t> keep(p.size(), 1);
  for (std::size_t i = p.fixed; i < p.size(); ++i) keep[i] = height[i] >= floorY;
  const auto map = p.compact(keep);
  state_.neighbours.remap(map);
  const std::size_t w = body_width_;
  for (auto& h : state_.wall_history) {
    std::size_t o = 0;
    for (std::size_t i = 0; i < keep.size(); ++i)
      if (keep[i])
        for (std::size_t c = 0; c < w; ++c) h[o++] = h[i * w + c];
    h.resize(o);
  }
  removed_ += gone;
}

// Observables (paper §3-§5), each only when requested.
void Simulation::observe() {
  if (config_.scene.dimension == 3) return observe3D();
  const Particles& p = state_.particles;
  const Observables& o = config_.observables;
  auto& cols = series_.columns();
  std::size_t c = 0;
  cols[c++].values.push_back(time());
  std::vector<std::uint8_t> inPile;
  if (o.x_top || o.n_lr) inPile = contactFlags();
  if (o.x_top) {
    // Centre of the highest particle in contact with another or the table.
    double best = std::numeric_limits<double>::lowest(), xt = std::nan("");
    for (std::size_t i = p.fixed; i < p.size(); ++i)
      if (inPile[i] && p.y[i] > best) {
        best = p.y[i];
        xt = p.x[i];
      }
    cols[c++].values.push_back(xt);
    cols[c++].values.push_back(inPile.empty() || std::isnan(xt) ? std::nan("") : best);
  }
  if (o.k_lr) {
    double kl = 0, kr = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      if (p.x[i] < -1.0) kl += p.kineticEnergy(i);
      else if (p.x[i] > 1.0) kr += p.kineticEnergy(i);
    }
    cols[c++].values.push_back(kl);
    cols[c++].values.push_back(kr);
  }
  if (o.n_lr) {
    const double half = 0.5 * config_.scene.table_width;
    double nl = 0, nr = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      if (!inPile[i]) continue;
      if (p.x[i] > -half && p.x[i] < -1.5) ++nl;
      else if (p.x[i] > 1.5 && p.x[i] < half) ++nr;
    }
    cols[c++].values.push_back(nl);
    cols[c++].values.push_back(nr);
  }
  if (o.count) cols[c++].values.push_back(static_cast<double>(p.mobileCount()));
  if (o.kinetic_energy) {
    double k = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) k += p.kineticEnergy(i);
    cols[c++].values.push_back(k);
  }
}

// 3D observables (paper §6): the top in cylindrical coordinates, its azimuth φ ∈ [-π, π];
// θ, the azimuth of the mean horizontal momentum of the mobile particles above the plate.
void Simulation::observe3D() {
  const Particles& p = state_.particles;
  const Observables& o = config_.observables;
  auto& cols = series_.columns();
  std::size_t c = 0;
  cols[c++].values.push_back(time());
  if (o.x_top) {
    const std::vector<std::uint8_t> inPile = contactFlags();
    double best = std::numeric_limits<double>::lowest();
    std::size_t top = p.size();
    // Frozen particles are part of the pile's surface; the rim spheres are not.
    for (std::size_t i = p.fixed - frozen_; i < p.size(); ++i)
      if (inPile[i] && p.z[i] > best) {
        best = p.z[i];
        top = i;
      }
    const bool found = top < p.size();
    cols[c++].values.push_back(found ? std::hypot(p.x[top], p.y[top]) : std::nan(""));
    cols[c++].values.push_back(found ? std::atan2(p.y[top], p.x[top]) : std::nan(""));
    cols[c++].values.push_back(found ? best : std::nan(""));
  }
  if (o.theta) {
    const double plate = 0.5 * config_.scene.table_width;
    double px = 0, py = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i)
      if (p.x[i] * p.x[i] + p.y[i] * p.y[i] <= plate * plate) {
        px += p.mass[i] * p.vx[i];
        py += p.mass[i] * p.vy[i];
      }
    cols[c++].values.push_back(std::atan2(py, px));
  }
  if (o.count) cols[c++].values.push_back(static_cast<double>(p.mobileCount() + frozen_));
  if (o.kinetic_energy) {
    double k = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) k += p.kineticEnergy<3>(i);
    cols[c++].values.push_back(k);
  }
}

std::vector<std::uint8_t> Simulation::checkpoint() const {
  ByteWriter w;
  w.put(kCheckpointMagic);
  w.put(kCheckpointVersion);
  w.put(runFingerprint(config_));
  w.put(step_);
  w.put(next_feed_);
  w.put(next_removal_);
  w.put(next_sample_);
  w.put(fed_);
  w.put(removed_);
  w.put(feed_rng_.state());
  state_.particles.serialize(w);
  state_.neighbours.serialize(w);
  w.put<std::uint64_t>(state_.wall_history.size());
  for (const auto& h : state_.wall_history) w.putVector(h);
  series_.serialize(w);
  if (freezing_) {  // only a freezing scene (its fingerprint says so) has these
    w.put(freeze_ids_);
    w.put<std::uint64_t>(frozen_);
    w.putVector(rest_checks_);
  }
  return std::move(w.bytes());
}

Simulation Simulation::fromCheckpoint(const JobConfig& config,
                                      const std::vector<std::uint8_t>& bytes) {
  ByteReader r(bytes);
  if (r.get<std::uint32_t>() != kCheckpointMagic) throw std::runtime_error("not a sandpile checkpoint");
  if (r.get<std::uint32_t>() != kCheckpointVersion)
    throw std::runtime_error("checkpoint format version not supported");
  if (r.get<std::uint64_t>() != runFingerprint(config))
    throw std::runtime_error("checkpoint was written for a different job configuration");
  const auto step = r.get<std::uint64_t>();
  const auto nextFeed = r.get<std::uint64_t>(), nextRemoval = r.get<std::uint64_t>(),
             nextSample = r.get<std::uint64_t>();
  const auto fed = r.get<std::uint64_t>(), removed = r.get<std::uint64_t>();
  const auto rng = r.get<std::array<std::uint64_t, 4>>();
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
  sim.series_.deserialize(r);
  if (sim.freezing_) {
    sim.freeze_ids_ = r.get<std::uint64_t>();
    sim.frozen_ = r.get<std::uint64_t>();
    r.getVector(sim.rest_checks_);
    if (sim.rest_checks_.size() != sim.freeze_ids_ || sim.frozen_ > sim.state_.particles.fixed)
      throw std::runtime_error("checkpoint: freezing counts differ from the particles");
  }
  if (!r.atEnd()) throw std::runtime_error("checkpoint has trailing bytes");
  sim.step_ = step;
  sim.next_feed_ = nextFeed;
  sim.next_removal_ = nextRemoval;
  sim.next_sample_ = nextSample;
  sim.fed_ = fed;
  sim.removed_ = removed;
  sim.feed_rng_.setState(rng);
  // The watchdog's clock is derived, not stored: the next multiple of its interval.
  sim.next_check_ = (step / sim.removal_every_ + 1) * sim.removal_every_;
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
