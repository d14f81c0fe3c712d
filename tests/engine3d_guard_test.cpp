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

TEST(Guard3D, ConeAtRestUnderVerletAndAB2) {
  const SimulationState cone = buildInitialPile(coneAtRestConfig());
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
