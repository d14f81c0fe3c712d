// The 3D dt guard's measurement (docs/model.md "dt guard in 3D"; build/bin/engine3d_guard_test,
// 3 s): a small cone of the paper's spheres left at
// rest for 60 time units under velocity Verlet and AB2 at several dt, the kinetic energy per
// sphere over time units 41-60 (mean, max) and its rotational share at the end. It prints the
// table of the docs and checks its two regimes: a steady residue (spheres spinning about z on
// the plate, which nothing resists) and AB2's fluctuating chatter near the pair's limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "jobspec.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

struct Resting {
  double mean = 0, max = 0, rotational_share = 0;
};

Resting atRest(const JobConfig& base, const SimulationState& cone, IntegratorKind kind,
               double dt) {
  JobConfig c = base;
  c.run.integrator = kind;
  c.run.dt = dt;  // above the guard's limits for some: built without validate()
  Simulation sim(c, cone);
  const auto perUnit = static_cast<std::uint64_t>(1.0 / dt + 0.5);
  Resting r;
  int samples = 0;
  for (int t = 1; t <= 60; ++t) {
    sim.run(perUnit);
    EXPECT_EQ(sim.failure(), "");
    if (t <= 40) continue;
    const Particles& p = sim.particles();
    double e = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) e += p.kineticEnergy<3>(i);
    e /= static_cast<double>(p.mobileCount());
    r.mean += e;
    r.max = std::max(r.max, e);
    ++samples;
  }
  r.mean /= samples;
  const Particles& p = sim.particles();
  double total = 0, translational = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    total += p.kineticEnergy<3>(i);
    translational += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  }
  r.rotational_share = total > 0 ? 1.0 - translational / total : 0.0;
  return r;
}

}  // namespace

TEST(Guard3D, ConeAtRestUnderVerletAndAB2) {
  const SpecResult spec = parseJobSpec(R"({"scene": {"dimension": 3, "table_width": 10,
      "effects": {"feeding": false}, "pile": {"settle_time": 0}},
    "run": {"duration": 60}, "observables": {"x_top": false, "theta": false}})");
  ASSERT_TRUE(spec.ok());
  const SimulationState cone = buildInitialPile(spec.config);
  struct Case {
    const char* name;
    IntegratorKind kind;
    double dt;
  };
  const Case cases[] = {{"velocity Verlet", IntegratorKind::VelocityVerlet, 1e-3},
                        {"velocity Verlet", IntegratorKind::VelocityVerlet, 5e-4},
                        {"velocity Verlet", IntegratorKind::VelocityVerlet, 2.5e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 5e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 7e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 9e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 9.9e-4}};
  Resting r[std::size(cases)];
  std::printf("| integrator, dt | mean | max | rotational at t = 60 |\n|---|---|---|---|\n");
  for (std::size_t k = 0; k < std::size(cases); ++k) {
    r[k] = atRest(spec.config, cone, cases[k].kind, cases[k].dt);
    std::printf("| %s %.3g | %.2g | %.2g | %.0f %% |\n", cases[k].name, cases[k].dt, r[k].mean,
                r[k].max, 100 * r[k].rotational_share);
  }
  EXPECT_LT(r[0].mean, 1e-6);                // velocity Verlet at the default dt: at rest
  EXPECT_LT(r[3].max, 1.2 * r[3].mean);      // AB2 at half the limit: steady,
  EXPECT_GT(r[3].rotational_share, 0.8);     // a spin, not chatter
  EXPECT_GT(r[5].max, 2 * r[5].mean);        // AB2 at 9e-4: fluctuating
  EXPECT_GT(r[5].mean, 10 * r[3].mean);      // and far above the steady residue
}
