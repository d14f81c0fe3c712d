// Physics of the engine against closed forms, brute force and conservation laws, on small
// scenes. Scenes are written as job-spec JSON, i.e. valid API payloads.
#include <gtest/gtest.h>

#include <cmath>

#include "jobspec.h"
#include "sandpile/calibration.h"
#include "sandpile/contact_forces.h"
#include "sandpile/config.h"
#include "sandpile/initial_pile.h"
#include "sandpile/rng.h"
#include "sandpile/simulation.h"
#include "engine_checks.h"

using namespace sandpile;

namespace {

JobConfig spec(const std::string& json) {
  SpecResult r = parseJobSpec(json);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

// A bare scene: no table, no pile, no feeding, no observables.
const char* kBare = R"("table": false, "initial_pile": false,
  "effects": {"feeding": false, "removal": false})";
const char* kNoObservables = R"("observables": {"x_top": false, "k_lr": false, "n_lr": false,
  "count": false, "kinetic_energy": false})";

double totalEnergy(const Simulation& sim) {
  const Particles& p = sim.particles();
  const ContactParams& c = sim.config().scene.contact;
  double e = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i)
    e += p.kineticEnergy(i) + (sim.config().scene.effects.gravity ? p.mass[i] * p.y[i] : 0.0);
  const auto& pairs = sim.neighbours().pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const double dx = p.x[pairs[k].j] - p.x[pairs[k].i], dy = p.y[pairs[k].j] - p.y[pairs[k].i];
    const double X = p.radius[pairs[k].i] + p.radius[pairs[k].j] - std::sqrt(dx * dx + dy * dy);
    if (X > 0) e += 0.5 * c.k_n * X * X;
    if (sim.neighbours().historyWidth() > 0) {
      const double u = sim.neighbours().history()[k];
      e += 0.5 * c.k_t * u * u;
    }
  }
  return e;
}

}  // namespace

// Restitution of the paper's normal law, converged in dt (physics notes §1: 0.298 on the
// table, 0.208 for a free pair; LAMMPS 0.2078), within ±0.01, and the closed form.
TEST(Contact, RestitutionConvergedMatchesPaperAndClosedForm) {
  const JobConfig c = spec("{}");
  const ContactCalibration cal = calibrateContacts(c);
  EXPECT_NEAR(cal.restitution_table, 0.298, 0.01);
  EXPECT_NEAR(cal.restitution_pair, 0.208, 0.01);
  EXPECT_NEAR(cal.restitution_table, cal.restitution_table_closed_form, 2e-3);
  EXPECT_NEAR(cal.restitution_pair, cal.restitution_pair_closed_form, 2e-3);
  EXPECT_NEAR(cal.contact_time, 0.024, 0.002);
  // At the paper's dt the onset within a step moves e by up to tens of per cent.
  EXPECT_LT(cal.restitution_table_at_dt.min, cal.restitution_table_at_dt.max);
  EXPECT_NEAR(cal.restitution_table_at_dt.mean, cal.restitution_table, 0.1);
  // The paper's dt is stable for the stiffest normal contact; the undamped tangential spring,
  // as the engine integrates it, decays under AB2 (RollingDiskTangentialOscillation... checks
  // the rate against the engine).
  EXPECT_GT(cal.dt_stable, 1e-3);
  EXPECT_NEAR(cal.tangential_rate, -1.50, 0.01);
}

// A disk sliding on a flat frictional wall ends rolling at 2/3 of its speed (I = m r^2/2),
// with the paper's 2D law and with a tangential dashpot (Table 1's eta_t, here the 3D value).
class SlidingDisk : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(Contact, SlidingDisk, ::testing::Values(0.0, 72.0));
TEST_P(SlidingDisk, EndsRollingAtTwoThirds) {
  JobConfig c = spec(std::string("{\"scene\": {") + kBare +
                     R"(, "walls": [{"px": 0, "py": 0, "nx": 0, "ny": 1}]},
                         "run": {"duration": 4}, )" + kNoObservables + "}");
  c.scene.contact.eta_t = GetParam();
  SimulationState s;
  const std::size_t i = s.particles.addDisk(0, 0.5 - 1e-4, 0.5, false);  // resting overlap m g/k_n
  s.particles.vx[i] = 1.0;
  Simulation sim(c, std::move(s));
  sim.run(sim.totalSteps());
  const Particles& p = sim.particles();
  EXPECT_NEAR(p.vx[0], 2.0 / 3.0, 2e-3);
  EXPECT_NEAR(p.omega[0] * p.radius[0], -2.0 / 3.0, 2e-3);  // rolling: v + ω r = 0
}

// Free flight: AB2's first step is forward Euler, after which it integrates the parabola
// exactly (its increments are midpoint velocities), so the height stays g h^2/2 too high.
TEST(Motion, FreeFallIsExact) {
  for (const char* integrator : {"ab2", "velocity_verlet"}) {
    JobConfig c = spec(std::string("{\"scene\": {") + kBare + "}, \"run\": {\"duration\": 2, \"integrator\": \"" +
                       integrator + "\"}, " + kNoObservables + "}");
    SimulationState s;
    const std::size_t i = s.particles.addDisk(1.0, 50.0, 0.45, false);
    s.particles.vx[i] = 0.3;
    s.particles.vy[i] = 2.0;
    Simulation sim(c, std::move(s));
    sim.run(sim.totalSteps());
    const double t = sim.time(), h = c.run.dt;
    const double offset = std::string(integrator) == "ab2" ? 0.5 * h * h : 0.0;
    EXPECT_NEAR(sim.particles().y[0], 50.0 + 2.0 * t - 0.5 * t * t + offset, 1e-11) << integrator;
    EXPECT_NEAR(sim.particles().x[0], 1.0 + 0.3 * t, 1e-12) << integrator;
    EXPECT_NEAR(sim.particles().vy[0], 2.0 - t, 1e-12) << integrator;
  }
}

// Linear and angular momentum are conserved in an oblique, frictional two-disk collision.
TEST(Motion, MomentumConservedInFreePairCollision) {
  JobConfig c = spec(std::string(R"({"scene": {"table": false, "initial_pile": false,
      "effects": {"gravity": false, "feeding": false, "removal": false}},
      "run": {"duration": 1}, )") + kNoObservables + "}");
  SimulationState s;
  Particles& p = s.particles;
  p.addDisk(0, 0, 0.5, false);
  p.addDisk(0.3, 1.2, 0.42, false);
  p.vy[0] = 0.7;
  p.vx[1] = -0.2;
  p.vy[1] = -0.9;
  p.omega[1] = 3.0;
  auto momentum = [](const Particles& q) {
    double px = 0, py = 0, l = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      px += q.mass[i] * q.vx[i];
      py += q.mass[i] * q.vy[i];
      l += q.mass[i] * (q.x[i] * q.vy[i] - q.y[i] * q.vx[i]) + q.omega[i] / q.inv_inertia[i];
    }
    return std::array<double, 3>{px, py, l};
  };
  const auto before = momentum(p);
  Simulation sim(c, std::move(s));
  sim.run(sim.totalSteps());
  const auto after = momentum(sim.particles());
  // The disks did collide and exchange momentum.
  EXPECT_GT(std::abs(sim.particles().vy[0] - 0.7), 0.1);
  EXPECT_NEAR(after[0], before[0], 1e-12);
  EXPECT_NEAR(after[1], before[1], 1e-12);
  // The paper's torque arm is r_i, not the distance to the contact point, so
  // dL/dt = X F_t over a contact: angular momentum is kept to O(X/d) ~ 1e-2, not exactly.
  EXPECT_NEAR(after[2], before[2], 1e-2 * std::abs(before[2]));
  EXPECT_GT(std::abs(sim.particles().omega[0]), 1e-3);  // friction did act
}

// Without feeding the total energy (kinetic + gravitational + elastic) never rises, for a
// frictionless damped heap and for the paper's full law, sampled every 0.01.
TEST(Motion, EnergyNeverRisesWithoutFeeding) {
  for (const char* friction : {"none", "clipped_spring"}) {
    JobConfig c = spec(std::string(R"({"scene": {"table_width": 12, "effects": {"feeding": false,
        "friction": ")") + friction + R"("}, "pile": {"settle_time": 0}}, "run": {"duration": 20}, )" +
                       kNoObservables + "}");
    Simulation sim(c, buildInitialPile(c));
    // AB2 starts with one forward Euler step, which adds m g^2 dt^2 / 2 per falling particle
    // once; from then on the energy must not rise.
    sim.run(1);
    double e = totalEnergy(sim), rise = 0;
    const double e0 = e;
    for (int k = 0; k < 2000; ++k) {
      sim.run(10);
      const double now = totalEnergy(sim);
      rise = std::max(rise, now - e);
      e = now;
    }
    EXPECT_LT(e, e0 - 1.0) << friction;  // it dissipated
    // The elastic energy is sampled, not integrated, so a contact opening or closing inside
    // a step shows as a small discretisation rise (measured: at most 3.5e-6 m g d per 0.01
    // for AB2 with friction, none without); a runaway like the literal Θ-freeze reading
    // (physics notes §2) rises by orders of magnitude more.
    EXPECT_LT(rise, 1e-5) << friction;
  }
}

// A loose, kicked heap with the paper's parameters comes to rest, under AB2 and under each
// other integrator.
class LooseHeap : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Motion, LooseHeap,
                         ::testing::Values("ab2", "velocity_verlet", "symplectic_euler", "ab3"));
TEST_P(LooseHeap, ComesToRest) {
  JobConfig c = spec(std::string(R"({"scene": {"table_width": 20, "effects": {"feeding": false},
      "pile": {"settle_time": 0}}, "run": {"duration": 100, "integrator": ")") + GetParam() +
                     R"("}, "observables": {"x_top": false, "k_lr": false, "n_lr": false}})");
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  const auto* ke = sim.series().find("kinetic_energy");
  const auto* n = sim.series().find("count");
  ASSERT_TRUE(ke && n);
  EXPECT_GT(ke->values.front() / n->values.front(), 1e-5);  // it really moved
  EXPECT_LT(ke->values.back() / n->values.back(), 1e-10);
}

// The cell list + Verlet list finds exactly the brute-force pairs on random scenes, and
// every touching pair stays listed until the skin criterion asks for a rebuild.
TEST(Neighbours, MatchesBruteForceOnRandomScenes) {
  Rng rng(42);
  for (int scene = 0; scene < 20; ++scene) {
    Particles p;
    const int fixed = scene % 3 == 0 ? 10 : 0;
    for (int k = 0; k < fixed; ++k) p.addDisk(k - 4.5, 0, 0.5, true);
    const int n = 50 + 40 * scene;
    const double box = std::sqrt(n) * (0.8 + 0.1 * (scene % 4));
    for (int k = 0; k < n; ++k) p.addDisk(rng.uniform(-box, box), rng.uniform(0, 2 * box), rng.uniform(0.4, 0.5), false);
    // Every fourth scene mostly fixed (as a sleeping or frozen pile is): the list searches
    // from the mobile particles then, and must find the same pairs in the same order.
    if (scene % 4 == 1) p.fixed = p.size() - p.size() / 5;
    const double skin = rng.uniform(0.05, 0.5);
    NeighbourList list(skin, 1);
    list.rebuild(p);
    EXPECT_EQ(list.pairs(), NeighbourList::bruteForce(p, skin)) << scene;
    // Move every particle by less than skin/2: no rebuild due, all touching pairs listed.
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      const double a = rng.uniform(0, 6.283185307179586), s = rng.uniform(0, 0.49 * skin);
      p.x[i] += s * std::cos(a);
      p.y[i] += s * std::sin(a);
    }
    EXPECT_FALSE(list.needsRebuild(p));
    const auto touching = NeighbourList::bruteForce(p, 0.0);
    for (const Pair& q : touching)
      EXPECT_TRUE(std::binary_search(list.pairs().begin(), list.pairs().end(), q,
                                     [](const Pair& a, const Pair& b) { return a.i < b.i || (a.i == b.i && a.j < b.j); }))
          << scene;
  }
}

// Contact histories survive a rebuild of the list.
TEST(Neighbours, RebuildCarriesHistory) {
  Particles p;
  p.addDisk(0, 0, 0.5, false);
  p.addDisk(0.95, 0, 0.5, false);
  p.addDisk(5, 0, 0.5, false);
  NeighbourList list(0.2, 1);
  list.rebuild(p);
  ASSERT_EQ(list.pairs().size(), 1u);
  list.history()[0] = 0.125;
  p.x[2] = 1.9;  // a new neighbour appears
  list.invalidate();
  list.rebuild(p);
  ASSERT_EQ(list.pairs().size(), 2u);
  EXPECT_EQ(list.history()[0], 0.125);
  EXPECT_EQ(list.history()[1], 0.0);
}

// Particles that fall off the table are removed and counted; feeding adds one every T and
// never spawns overlapping another particle.
TEST(Scene, FeedingAndRemoval) {
  JobConfig c = spec(R"({"scene": {"table_width": 8, "initial_pile": false,
      "feed": {"interval": 0.5, "height": 3, "position": "uniform"}},
      "run": {"duration": 60}})");
  Simulation sim(c, buildInitialPile(c));
  double minGapAtSpawn = 1e9;
  std::size_t lastSize = sim.particleCount();
  while (!sim.finished()) {
    sim.step();
    const Particles& p = sim.particles();
    if (p.size() > lastSize) {  // a new particle is the last one
      const std::size_t n = p.size() - 1;
      for (std::size_t i = 0; i < n; ++i) {
        const double d = std::hypot(p.x[i] - p.x[n], p.y[i] - p.y[n]) - p.radius[i] - p.radius[n];
        minGapAtSpawn = std::min(minGapAtSpawn, d);
      }
    }
    lastSize = p.size();
  }
  EXPECT_EQ(sim.fedCount(), 120u);
  EXPECT_GT(sim.removedCount(), 0u);
  EXPECT_EQ(sim.particles().mobileCount() + sim.removedCount(), sim.fedCount());
  EXPECT_GE(minGapAtSpawn, 0.0);
  for (std::size_t i = sim.particles().fixed; i < sim.particles().size(); ++i)
    EXPECT_GE(sim.particles().y[i], -c.scene.removal_depth);
}

// The contact stage gives the same bits in four AVX lanes (where the CPU has them) as in two
// SSE2 lanes: results do not depend on the CPU. Compared on a settled pile and on a heap
// collapsing (many contacts opening, closing and slipping).
TEST(Contact, LaneWidthsGiveIdenticalBits) {
  for (double settle : {150.0, 0.0}) {
    JobConfig c = spec(R"({"scene": {"table_width": 30, "effects": {"feeding": false}}})");
    c.scene.pile.settle_time = settle;
    SimulationState s = buildInitialPile(c);
    Simulation sim(c, s);
    sim.run(300);  // some motion, some contact history
    test::expectLaneWidthsAgree(c, sim.state());
  }
}

// The watchdog stops a run that blows up (here: dt far above the stable limit) with a
// diagnostic naming the time, the particle(s), the quantity and the value, before anything
// non-finite reaches the series; a healthy run never trips it.
TEST(Watchdog, StopsABlowUpAndNamesIt) {
  // dt = 0.05 is refused by the spec's dt guard; set here behind its back.
  JobConfig bad = spec(R"({"scene": {"table_width": 12, "effects": {"feeding": false},
      "pile": {"settle_time": 0}}, "run": {"duration": 200}})");
  bad.run.dt = 0.05;
  Simulation sim(bad, buildInitialPile(bad));
  while (!sim.finished()) sim.step();
  ASSERT_FALSE(sim.failure().empty());
  EXPECT_LT(sim.time(), 200.0);
  EXPECT_NE(sim.failure().find("watchdog at t = "), std::string::npos) << sim.failure();
  EXPECT_NE(sim.failure().find("particle"), std::string::npos) << sim.failure();
  for (const auto& c : sim.series().columns()) {
    if (c.name == "x_top" || c.name == "y_top") continue;  // NaN while nothing touches
    for (double v : c.values) EXPECT_TRUE(std::isfinite(v)) << c.name;
  }

  JobConfig good = bad;
  good.run.dt = 1e-3;
  good.run.duration = 20;
  Simulation fine(good, buildInitialPile(good));
  fine.run(fine.totalSteps());
  EXPECT_TRUE(fine.failure().empty()) << fine.failure();
}

// The dt guard: a dt above the integrator's stability limit on a contact mode is refused
// naming the limit, the mode and its coefficients; exactly at the limit it is accepted; within
// 20 % of it the results warn.
TEST(StabilityGuard, RefusesAboveTheLimitAcceptsAtIt) {
  JobConfig c = spec("{}");
  double limit = 1e300;
  std::string tightest;
  for (const StabilityLimit& l : stabilityLimits(c))
    if (!l.unstable_at_every_dt && l.dt_limit < limit) {
      limit = l.dt_limit;
      tightest = l.mode;
    }
  EXPECT_NEAR(limit, calibrateContacts(c).dt_stable, 1e-9);
  EXPECT_EQ(tightest, "normal spring-dashpot, two disks of radius_min");
  c.run.dt = limit;
  c.run.sample_interval = 0.1;
  EXPECT_TRUE(validate(c).empty());
  c.run.dt = std::nextafter(limit, 1.0);
  const auto errors = validate(c);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "run.dt");
  EXPECT_NE(errors[0].allowed.find("normal spring-dashpot, two disks of radius_min"), std::string::npos)
      << errors[0].allowed;
  // At the paper's dt no mode is near its limit: no warnings. The tangential spring, with its
  // history integrated by forward Euler inside the force, has a finite AB2 limit too.
  c.run.dt = 1e-3;
  EXPECT_TRUE(stabilityWarnings(c).empty());
  for (const StabilityLimit& l : stabilityLimits(c)) {
    EXPECT_FALSE(l.unstable_at_every_dt) << l.mode;
    EXPECT_LT(l.rate, 0.0) << l.mode;  // every mode decays at dt = 1e-3
  }
  // Within 20 % of the limit: a warning naming it.
  c.run.dt = 0.9 * limit;
  bool near = false;
  for (const auto& w : stabilityWarnings(c)) near |= w.find("within 20 %") != std::string::npos;
  EXPECT_TRUE(near);
  // Velocity Verlet keeps the undamped tangential spring neutral below h omega = 2.
  c.run.integrator = IntegratorKind::VelocityVerlet;
  for (const StabilityLimit& l : stabilityLimits(c)) {
    EXPECT_FALSE(l.unstable_at_every_dt) << l.mode;
    if (l.c_over_m == 0) {
      EXPECT_NEAR(l.dt_limit, 2.0 / std::sqrt(l.k_over_m), 1e-3 * l.dt_limit) << l.mode;
    }
  }
}

// The linear analysis of the tangential spring (tangentialAmplification) against the engine:
// a disk d = 1 rolling on a floor with a small slip keeps a tangential oscillation whose
// amplitude changes at the predicted rate: under AB2 it decays (physics notes §3 measured a
// growth of e^{0.009 t} in a reference computation that integrated the spring's history with
// AB2 as well; here the history is integrated by forward Euler inside the force), under
// velocity Verlet it stays, and AB3 damps it more weakly than AB2.
TEST(Contact, RollingDiskTangentialOscillationMatchesTheAnalysis) {
  for (const char* integrator : {"ab2", "velocity_verlet", "ab3"}) {
    JobConfig c = spec(std::string("{\"scene\": {") + kBare +
                       R"(, "walls": [{"px": 0, "py": 0, "nx": 0, "ny": 1}]},
                           "run": {"duration": 3, "integrator": ")" + integrator + "\"}, " +
                       kNoObservables + "}");
    SimulationState s;
    s.particles.addDisk(0, 0.5 - 1e-4, 0.5, false);
    s.particles.vx[0] = 1.0;
    s.particles.omega[0] = -2.0 * 0.999;  // slip 5e-4: sticks, and the spring oscillates
    Simulation sim(c, std::move(s));
    auto amplitude = [&](double until) {  // max |slip| over the next 0.1 time units
      double a = 0;
      while (sim.time() < until) {
        sim.step();
        a = std::max(a, std::abs(sim.particles().vx[0] + 0.5 * sim.particles().omega[0]));
      }
      return a;
    };
    sim.run(500);
    const double a1 = amplitude(0.6);
    sim.run(1900);
    const double a2 = amplitude(2.6);
    const double measured = std::log(a2 / a1) / 2.0;
    const double predicted = calibrateContacts(c).tangential_rate;
    EXPECT_NEAR(measured, predicted, 0.1 + 0.1 * std::abs(predicted)) << integrator;
    if (std::string(integrator) == "ab2") {
      EXPECT_LT(measured, -1.0);
    }
    if (std::string(integrator) == "velocity_verlet") {
      EXPECT_NEAR(measured, 0.0, 0.1);
    }
  }
}

// Hard cases stay finite and bounded (overlap below the watchdog's 0.1 of a diameter,
// kinetic energy bounded), or are stopped with a diagnostic instead of producing NaN.
namespace {
void expectHealthy(const Simulation& sim) {
  EXPECT_TRUE(sim.failure().empty()) << sim.failure();
  for (const auto* a : {&sim.particles().x, &sim.particles().y, &sim.particles().vx,
                        &sim.particles().vy, &sim.particles().omega})
    for (double v : *a) ASSERT_TRUE(std::isfinite(v));
}
}  // namespace

TEST(HardCases, DropFromH100OntoThePile) {
  JobConfig c = spec(R"({"scene": {"table_width": 20, "feed": {"interval": 2, "height": 100}},
      "run": {"duration": 60}})");
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  EXPECT_EQ(sim.fedCount(), 30u);
  expectHealthy(sim);
}

TEST(HardCases, VeryFastFeed) {
  JobConfig c = spec(R"({"scene": {"table_width": 20, "feed": {"interval": 0.05}},
      "run": {"duration": 20}})");
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  EXPECT_EQ(sim.fedCount(), 400u);
  expectHealthy(sim);
}

TEST(HardCases, CoincidentParticlesGiveNoNaNAndAreReported) {
  JobConfig c = spec(std::string("{\"scene\": {") + kBare + "}, \"run\": {\"duration\": 1}}");
  for (double gap : {0.0, 1e-300}) {
    SimulationState s;
    s.particles.addDisk(0, 5, 0.5, false);
    s.particles.addDisk(0, 5 + gap, 0.45, false);
    Simulation sim(c, std::move(s));
    sim.run(sim.totalSteps());
    for (double v : sim.particles().vy) EXPECT_TRUE(std::isfinite(v)) << gap;
    EXPECT_NE(sim.failure().find("overlap"), std::string::npos) << gap << ": " << sim.failure();
  }
}

TEST(HardCases, ParticleFarOutsideTheGridKeepsTheListExact) {
  Particles p;
  for (int k = 0; k < 10; ++k) p.addDisk(k - 4.5, 0, 0.5, true);
  Rng rng(3);
  for (int k = 0; k < 200; ++k) p.addDisk(rng.uniform(-5, 5), rng.uniform(1, 12), 0.45, false);
  p.addDisk(3.0, 1e7, 0.4, false);  // far above: the grid grows its cells instead of its size
  p.addDisk(3.3, 1e7, 0.4, false);  // and a neighbour up there
  NeighbourList list(0.2, 1);
  list.rebuild(p);
  EXPECT_EQ(list.pairs(), NeighbourList::bruteForce(p, 0.2));
}
