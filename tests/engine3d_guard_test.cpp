// The 3D dt guard's measurement (docs/model.md "dt guard in 3D"; build/bin/engine3d_guard_test,
// 3 s): a small cone of the paper's spheres left at rest for 60 time units under velocity
// Verlet and AB2 at several dt, the kinetic energy per sphere over time units 41-60 (mean, max)
// and its rotational share at the end (reference_cases.h coneAtRest; sandpile-accuracy's 3D
// table measures the same). It prints the table of the docs and checks its two regimes: a
// steady residue (spheres spinning about z on the plate, which nothing resists) and AB2's
// fluctuating chatter near the pair's limit.
#include <gtest/gtest.h>

#include <cstdio>

#include "sandpile/initial_pile.h"
#include "sandpile/reference_cases.h"

using namespace sandpile;

namespace {
// One integrator at one dt, for the cone-at-rest tables.
struct Case {
  const char* name;
  IntegratorKind kind;
  double dt;
};
}  // namespace

TEST(Guard3D, ConeAtRestUnderVerletAndAB2) {
  const SimulationState cone = buildInitialPile(coneAtRestConfig());
  const Case cases[] = {{"velocity Verlet", IntegratorKind::VelocityVerlet, 1e-3},
                        {"velocity Verlet", IntegratorKind::VelocityVerlet, 5e-4},
                        {"velocity Verlet", IntegratorKind::VelocityVerlet, 2.5e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 5e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 7e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 9e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 9.9e-4}};
  RestingEnergy r[std::size(cases)];
  std::printf("| integrator, dt | mean | max | rotational at t = 60 |\n|---|---|---|---|\n");
  for (std::size_t k = 0; k < std::size(cases); ++k) {
    r[k] = coneAtRest(cone, cases[k].kind, cases[k].dt);
    EXPECT_EQ(r[k].failure, "");
    std::printf("| %s %.3g | %.2g | %.2g | %.0f %% |\n", cases[k].name, cases[k].dt, r[k].mean,
                r[k].max, 100 * r[k].rotational_share);
  }
  EXPECT_LT(r[0].mean, 1e-6);                // velocity Verlet at the default dt: at rest
  EXPECT_LT(r[3].max, 1.2 * r[3].mean);      // AB2 at half the limit: steady,
  EXPECT_GT(r[3].rotational_share, 0.8);     // a spin, not chatter
  EXPECT_GT(r[5].max, 2 * r[5].mean);        // AB2 at 9e-4: fluctuating
  EXPECT_GT(r[5].mean, 10 * r[3].mean);      // and far above the steady residue
}

// Issue 29 item 5: Fig. a3D the paper's way wants Adams-Bashforth with the paper's unbounded
// shear (projected_spring_dashpot_unbounded). The same cone at rest under it, velocity Verlet,
// AB2 and AB3 at several dt (docs/model.md "dt guard in 3D" has the table). Under this law the
// residue is the law's own, about 1e-5 per sphere and mostly spin, under velocity Verlet too (a
// shear wound up during the collapse keeps pushing at the cap until it unwinds): every
// Adams-Bashforth dt below the guard's limits (the pair's linear ones, AB2 0.99856e-3, AB3
// 5.49e-4) stays within a factor 3 of velocity Verlet's mean at 1e-3, so the cone shows no
// chatter of its own there; what the guard refuses is above those limits, as for the capped law.
TEST(Guard3D, UnboundedShearConeAtRestUnderAdamsBashforth) {
  const SimulationState cone = buildInitialPile(coneAtRestConfig());
  const Case cases[] = {{"velocity Verlet", IntegratorKind::VelocityVerlet, 1e-3},
                        {"velocity Verlet", IntegratorKind::VelocityVerlet, 5e-4},
                        {"velocity Verlet", IntegratorKind::VelocityVerlet, 2.5e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 2.5e-4}, {"AB2", IntegratorKind::AdamsBashforth2, 4e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 5e-4},   {"AB2", IntegratorKind::AdamsBashforth2, 7e-4},
                        {"AB2", IntegratorKind::AdamsBashforth2, 9e-4},   {"AB3", IntegratorKind::AdamsBashforth3, 2.5e-4},
                        {"AB3", IntegratorKind::AdamsBashforth3, 4e-4}};
  RestingEnergy r[std::size(cases)];
  std::printf("unbounded shear:\n| integrator, dt | mean | max | rotational at t = 60 |\n|---|---|---|---|\n");
  for (std::size_t k = 0; k < std::size(cases); ++k) {
    JobConfig c = coneAtRestConfig();
    c.scene.contact.tangential = TangentialLaw::ProjectedSpringDashpotUnbounded;
    c.run.integrator = cases[k].kind;
    c.run.dt = cases[k].dt;
    r[k] = coneAtRest(cone, c);
    EXPECT_EQ(r[k].failure, "");
    std::printf("| %s %.3g | %.2g | %.2g | %.0f %% |\n", cases[k].name, cases[k].dt, r[k].mean, r[k].max,
                100 * r[k].rotational_share);
  }
  for (std::size_t k = 0; k < std::size(cases); ++k) {
    SCOPED_TRACE(cases[k].dt);
    EXPECT_LT(r[k].max, 1e-3);
    if (cases[k].kind != IntegratorKind::VelocityVerlet) EXPECT_LT(r[k].mean, 3 * r[0].mean);
  }
}
