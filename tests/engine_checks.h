// Checks shared by the 2D and 3D engine suites.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <vector>

#include "sandpile/contact_forces.h"
#include "sandpile/simulation.h"

namespace sandpile::test {

// The contact stage gives the same bits in four AVX lanes (where the CPU has them) as in at
// most two: 50 contact evaluations from `state`, moving on identically between them; forces,
// torques and every contact history compared (the 3D components too in 3D).
inline void expectLaneWidthsAgree(const JobConfig& c, const SimulationState& state) {
  SimulationState a = state, b = state;
  auto wide = makeContactForces(c.scene, c.run.dt, ContactLanes::Widest);
  auto narrow = makeContactForces(c.scene, c.run.dt, ContactLanes::AtMostTwo);
  const bool sphere = c.scene.dimension == 3;
  std::vector<std::vector<double> Particles::*> compared = {&Particles::fx, &Particles::fy,
                                                            &Particles::torque};
  if (sphere) compared.insert(compared.end(), {&Particles::fz, &Particles::torque_x, &Particles::torque_y});
  auto up = sphere ? &Particles::z : &Particles::y;
  auto vUp = sphere ? &Particles::vz : &Particles::vy;
  auto fUp = sphere ? &Particles::fz : &Particles::fy;
  for (int step = 0; step < 50; ++step) {
    wide->compute(a.particles, a.neighbours, c.scene.walls, a.wall_history);
    narrow->compute(b.particles, b.neighbours, c.scene.walls, b.wall_history);
    for (auto member : compared) ASSERT_EQ(a.particles.*member, b.particles.*member) << step;
    ASSERT_EQ(a.neighbours.history(), b.neighbours.history()) << step;
    ASSERT_EQ(a.wall_history, b.wall_history) << step;
    for (auto* q : {&a.particles, &b.particles})  // move on, identically
      for (std::size_t i = q->fixed; i < q->size(); ++i) {
        q->vx[i] += 1e-3 * q->fx[i] * q->inv_mass[i];
        (q->*vUp)[i] += 1e-3 * (q->*fUp)[i] * q->inv_mass[i];
        q->x[i] += 1e-3 * q->vx[i];
        (q->*up)[i] += 1e-3 * (q->*vUp)[i];
      }
  }
}

// Checkpoint at each of `at` steps, resume from the bytes and the series recorded so far (the
// checkpoint holds state, not history), and compare with the uninterrupted run bit for bit
// (state hash and series length); the resumed checkpoint re-serialises to the same bytes.
inline void expectResumeBitIdentical(const JobConfig& c, const SimulationState& initial,
                                     std::initializer_list<std::uint64_t> at) {
  Simulation whole(c, initial);
  whole.run(whole.totalSteps());
  for (std::uint64_t step : at) {
    Simulation first(c, initial);
    first.run(step);
    const std::vector<std::uint8_t> bytes = first.checkpoint();
    Simulation resumed = Simulation::fromCheckpoint(c, bytes, first.series());
    EXPECT_EQ(resumed.checkpoint(), bytes) << step;
    resumed.run(resumed.totalSteps() - resumed.stepCount());
    EXPECT_EQ(resumed.stateHash(), whole.stateHash()) << "checkpoint at step " << step;
    EXPECT_EQ(resumed.series().rows(), whole.series().rows());
  }
}

}  // namespace sandpile::test
