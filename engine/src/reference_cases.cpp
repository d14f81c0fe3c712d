#include "sandpile/reference_cases.h"

#include <algorithm>
#include <cmath>

namespace sandpile {

JobConfig diskOnFloorConfig(IntegratorKind integrator, TangentialLaw friction, double duration,
                            double dt) {
  JobConfig c;
  c.scene.table = false;
  c.scene.initial_pile = false;
  c.scene.effects.feeding = false;
  c.scene.effects.removal = false;
  c.scene.contact.tangential = friction;
  c.scene.walls = {Wall{}};  // the floor y = 0, normal +y
  c.run.integrator = integrator;
  c.run.dt = dt;
  c.run.duration = duration;
  c.run.sample_interval = std::min(0.1, duration);
  c.observables = Observables{false, false, false, false, false};
  return c;
}

SimulationState diskOnFloor(const JobConfig& config, double vx, double omega) {
  SimulationState s;
  const double r = 0.5, m = 1.0;  // diameter d = 1: the unit mass
  const std::size_t i = s.particles.addDisk(0, r - m / config.scene.contact.k_n, r, false);
  s.particles.vx[i] = vx;
  s.particles.omega[i] = omega;
  return s;
}

DiskTrace traceDisk(Simulation& sim, double window) {
  DiskTrace out;
  const Particles& p = sim.particles();
  const auto windowSteps = static_cast<std::uint64_t>(std::llround(window / sim.config().run.dt));
  while (!sim.finished()) {
    double slip = 0;
    for (std::uint64_t k = 0; k < windowSteps && !sim.finished(); ++k) {
      sim.step();
      slip = std::max(slip, std::abs(p.vx[0] + p.radius[0] * p.omega[0]));
    }
    out.t.push_back(sim.time());
    out.slip.push_back(slip);
    out.vx.push_back(p.vx[0]);
  }
  return out;
}

JobConfig coneAtRestConfig() {
  JobConfig c = paperDefaults(3);
  c.scene.table_width = 10;
  c.scene.effects.feeding = false;
  c.scene.pile.settle_time = 0;
  c.run.duration = 60;
  c.observables = Observables{false, false, false, false, false, false};
  return c;
}

RestingEnergy coneAtRest(const SimulationState& cone, IntegratorKind integrator, double dt,
                         double duration, double from) {
  JobConfig c = coneAtRestConfig();
  c.run.integrator = integrator;
  c.run.dt = dt;  // above the guard's limits for some: built without validate()
  c.run.duration = duration;
  return coneAtRest(cone, c, from);
}

RestingEnergy coneAtRest(const SimulationState& cone, const JobConfig& c, double from) {
  const double dt = c.run.dt, duration = c.run.duration;
  Simulation sim(c, cone);
  sim.setTiming(false);
  const auto perUnit = static_cast<std::uint64_t>(std::llround(1.0 / dt));
  RestingEnergy r;
  int samples = 0;
  double translational = 0, total = 0;
  for (int t = 1; t <= static_cast<int>(std::lround(duration)) && sim.failure().empty(); ++t) {
    sim.run(perUnit);
    if (t <= from) continue;
    const Particles& p = sim.particles();
    translational = total = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      total += p.kineticEnergy<3>(i);
      translational +=
          0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    }
    const double e = total / static_cast<double>(p.mobileCount());
    r.mean += e;
    r.max = std::max(r.max, e);
    ++samples;
  }
  r.mean = samples ? r.mean / samples : NAN;
  r.rotational_share = total > 0 ? 1.0 - translational / total : 0.0;
  r.failure = sim.failure();
  return r;
}

}  // namespace sandpile
