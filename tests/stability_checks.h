// The long stability cases (issue 7), as checks shared by the default suite's short versions
// (stability_test.cpp) and the validation suite's full ones (stability_validation_test.cpp).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "sandpile/initial_pile.h"
#include "sandpile/reference_cases.h"
#include "sandpile/rng.h"
#include "sandpile/simulation.h"

namespace sandpile::test {

// The rolling disk's initial slip: small enough that the tangential spring sticks
// (k_t u = 0.13 < mu m g = 0.5), so the slip becomes an undamped (eta_t = 0) oscillation.
constexpr double kRollingSlip = 0.005;

// A disk d = 1 rolling at 1 with slip 0.005 for `duration`, the slip's amplitude taken per
// time unit. Per integrator (docs/stability.md): AB2 and AB3 damp the oscillation (their
// forward-Euler spring history, calibration.h) to round-off and it never comes back; velocity
// Verlet and symplectic Euler keep it, its amplitude within 2 % of the first window's and
// never growing; the disk keeps rolling at 1 - slip/3 under all four.
inline void expectRollingDiskBounded(IntegratorKind kind, double duration) {
  SCOPED_TRACE(toString(kind));
  const JobConfig c = diskOnFloorConfig(kind, TangentialLaw::ClippedSpring, duration);
  Simulation sim(c, diskOnFloor(c, 1.0, -2.0 * (1.0 - kRollingSlip)));
  const DiskTrace trace = traceDisk(sim, 1.0);
  ASSERT_TRUE(sim.failure().empty()) << sim.failure();
  ASSERT_GE(trace.slip.size(), 20u);
  const double first = trace.slip.front();
  EXPECT_NEAR(first, kRollingSlip, 1e-4);
  double later = 0, lowest = 1e300;  // over all windows after the first
  for (std::size_t k = 1; k < trace.slip.size(); ++k) {
    ASSERT_TRUE(std::isfinite(trace.slip[k]));
    later = std::max(later, trace.slip[k]);
    lowest = std::min(lowest, trace.slip[k]);
    // The slip is shared as v_t = v + r omega with d(v_t) = 3 dv (I = m r^2 / 2): v settles
    // at 1 - slip/3 (AB2, AB3) or oscillates about it by slip/3 (Verlet, symplectic Euler).
    EXPECT_NEAR(trace.vx[k], 1.0 - kRollingSlip / 3, 1.05 * kRollingSlip / 3) << "t = " << trace.t[k];
  }
  const bool damps = kind == IntegratorKind::AdamsBashforth2 || kind == IntegratorKind::AdamsBashforth3;
  if (damps) {
    EXPECT_LE(later, first);
    // Decayed by 1e-9 within the first 20 time units (AB2 at -1.5 per time unit) and below
    // that for the rest of the run: the state's round-off, with no late growth.
    double tail = 0;
    for (std::size_t k = 20; k < trace.slip.size(); ++k) tail = std::max(tail, trace.slip[k]);
    EXPECT_LT(tail, 1e-9 * first) << "the oscillation came back";
  } else {
    EXPECT_LE(later, 1.02 * first) << "the oscillation grew";
    EXPECT_GE(lowest, 0.98 * first) << "the oscillation decayed";
  }
}

// A settled w = 20 pile, every disk kicked with a random velocity of up to 0.5, then run for
// `steps` steps without feeding: the overlap stays below 5 % of a diameter, the state finite,
// and the kinetic energy per disk falls to round-off and stays there (physics notes §3: no
// late growth of the undamped tangential spring under AB2).
struct PileStability {
  double max_overlap = 0;      // largest overlap seen, fraction of the smaller diameter
  double ke_start = 0;         // kinetic energy per mobile disk after the kick [m g d]
  double ke_late_max = 0;      // largest over the second half of the run [m g d]
  double ke_end = 0;           // at the end [m g d]
  std::size_t disks = 0;
};
inline PileStability kickedPile(std::uint64_t steps) {
  JobConfig c;
  c.scene.table_width = 20;
  c.scene.effects.feeding = false;
  c.run.duration = static_cast<double>(steps) * c.run.dt;
  c.observables = Observables{false, false, false, true, true};
  c.run.sample_interval = 1.0;
  SimulationState s = buildInitialPile(c);
  Rng rng(11);
  for (std::size_t i = s.particles.fixed; i < s.particles.size(); ++i) {
    s.particles.vx[i] = rng.uniform(-0.5, 0.5);
    s.particles.vy[i] = rng.uniform(-0.5, 0.5);
  }
  Simulation sim(c, std::move(s));
  PileStability out;
  out.disks = sim.particles().mobileCount();
  for (std::size_t i = sim.particles().fixed; i < sim.particles().size(); ++i)
    out.ke_start += sim.particles().kineticEnergy(i) / static_cast<double>(out.disks);
  const std::uint64_t every = 100;  // overlap sampled every 0.1 time units
  while (!sim.finished()) {
    sim.run(std::min<std::uint64_t>(every, sim.totalSteps() - sim.stepCount()));
    const Particles& p = sim.particles();
    for (const Pair& q : sim.neighbours().pairs()) {
      const double d = std::hypot(p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i]);
      const double overlap = (p.radius[q.i] + p.radius[q.j] - d) / (2 * std::min(p.radius[q.i], p.radius[q.j]));
      out.max_overlap = std::max(out.max_overlap, overlap);
    }
  }
  EXPECT_TRUE(sim.failure().empty()) << sim.failure();
  for (const auto* a : {&sim.particles().x, &sim.particles().y, &sim.particles().vx,
                        &sim.particles().vy, &sim.particles().omega})
    for (double v : *a) EXPECT_TRUE(std::isfinite(v));
  const auto& ke = sim.series().find("kinetic_energy")->values;
  const auto& n = sim.series().find("count")->values;
  for (std::size_t k = ke.size() / 2; k < ke.size(); ++k) out.ke_late_max = std::max(out.ke_late_max, ke[k] / n[k]);
  out.ke_end = ke.back() / n.back();
  return out;
}

inline void expectPileStable(std::uint64_t steps) {
  const PileStability s = kickedPile(steps);
  std::printf("kicked w = 20 pile, %llu steps: %zu disks, max overlap %.3g, KE/disk start %.3g, "
              "late max %.3g, end %.3g\n",
              static_cast<unsigned long long>(steps), s.disks, s.max_overlap, s.ke_start,
              s.ke_late_max, s.ke_end);
  EXPECT_GT(s.ke_start, 1e-2);  // it really was kicked
  EXPECT_LT(s.max_overlap, 0.05);
  EXPECT_LT(s.ke_late_max, 1e-10);
  EXPECT_LE(s.ke_end, s.ke_late_max);
}

}  // namespace sandpile::test
