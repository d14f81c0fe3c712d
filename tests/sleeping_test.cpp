// The sleeping effect (scene.effects.sleeping, docs/model.md "Sleeping") on small scenes:
// what sleeps stays put and holds its load, what is disturbed wakes and moves as it would
// awake, waking adds no energy, the quiet-time jump changes only rounding, and the promises
// of every scene hold (same bits from the same spec, and after a checkpoint and resume).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "engine_checks.h"
#include "jobspec.h"
#include "sandpile/contact_forces.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/neighbour_list.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

const std::vector<double>& column(const Simulation& sim, const char* name) {
  const SeriesColumn* c = sim.series().find(name);
  if (!c) throw std::runtime_error(std::string("no column ") + name);
  return c->values;
}

JobConfig spec(const std::string& json) {
  SpecResult r = parseJobSpec(json);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

// A floor (a wall at y = 0), no table, no pile, no feeding; sleeping with `sleeping` as its
// thresholds (empty: off).
JobConfig floorScene(double duration, const std::string& sleeping, const std::string& extra = "") {
  std::string s = R"({"scene": {"table": false, "initial_pile": false,
      "walls": [{"px": 0, "py": 0, "nx": 0, "ny": 1}],
      "effects": {"feeding": false, "removal": false, "sleeping": )" +
                  std::string(sleeping.empty() ? "false" : "true") + "}";
  if (!sleeping.empty()) s += ", \"sleeping\": " + sleeping;
  return spec(s + "}, \"run\": {\"duration\": " + std::to_string(duration) + "}" + extra + "}");
}

// A column of `n` disks of radius 0.5 standing on the floor at x = x0, barely overlapping.
void addColumn(Particles& p, double x0, int n) {
  for (int k = 0; k < n; ++k) p.addDisk(x0, 0.5 + k * (1.0 - 1e-4) - 1e-4, 0.5, false);
}

std::map<std::uint64_t, std::array<double, 2>> positions(const Simulation& sim) {
  std::map<std::uint64_t, std::array<double, 2>> at;
  const Particles& p = sim.particles();
  for (std::size_t i = p.fixed - sim.sleepingCount(); i < p.size(); ++i) at[p.id[i]] = {p.x[i], p.y[i]};
  return at;
}

double topOf(const Simulation& sim) {
  const Particles& p = sim.particles();
  double top = -1e300;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.y[i]);
  return top;
}

}  // namespace

// A column of five disks on the floor comes to rest, falls asleep and then does not sink: the
// top stays where the always-awake column's top is (the static contacts are not evaluated,
// the load is held by the fixed sleepers), and nothing moves while asleep.
TEST(Sleeping, ASleepingColumnUnderItsWeightDoesNotSink) {
  const std::string thresholds = R"({"speed": 0.01, "rest_time": 0.5, "wake_force": 1})";
  JobConfig on = floorScene(20, thresholds), off = floorScene(20, "");
  SimulationState column;
  addColumn(column.particles, 0, 5);
  Simulation awake(off, column), asleep(on, column);
  asleep.run(static_cast<std::uint64_t>(5 / on.run.dt));
  ASSERT_EQ(asleep.sleepingCount(), 5u) << "a resting column falls asleep";
  const auto before = positions(asleep);
  asleep.run(asleep.totalSteps() - asleep.stepCount());
  awake.run(awake.totalSteps());
  EXPECT_EQ(positions(asleep), before) << "sleepers do not move";
  EXPECT_EQ(asleep.sleepingCount(), 5u);
  // The awake column settles to the static overlaps; the sleeping one stopped while its
  // contacts still oscillated below the rest speed, by at most speed / omega_n per contact
  // (omega_n = sqrt(2 k_n / m) = 141): within 1e-4 of the awake top.
  EXPECT_NEAR(topOf(asleep), topOf(awake), 1e-4);
  const SleepStats& z = asleep.sleepStats();
  EXPECT_GT(z.skipped_steps, asleep.stepCount() / 2) << "with everything asleep, the run jumps";
  EXPECT_EQ(z.wakes_force + z.wakes_approach + z.wakes_neighbour, 0u);
  EXPECT_EQ(asleep.failure(), "");
}

// A tower of six disks asleep on the floor, its base hit from the side by a disk thrown at it
// (in flight it is the only one awake: the run jumps), which wakes it before it touches: the
// tower wakes (the base by the approach, the others as their support leaves) and falls as the
// always-awake tower does, every disk within 0.02 d of its place in the awake run over the
// first 1.5 time units after the hit (the fall is chaotic later).
TEST(Sleeping, ASleepingTowerWhoseBaseIsKnockedAwayFallsAsTheAwakeOne) {
  const std::string thresholds = R"({"speed": 0.01, "rest_time": 0.5, "wake_force": 1})";
  JobConfig on = floorScene(4.5, thresholds), off = floorScene(4.5, "");
  SimulationState tower;
  addColumn(tower.particles, 0, 6);
  // Thrown from (-12, 0.5) to reach (-1, 0.5), touching the base, at t = 3.
  const std::size_t thrown = tower.particles.addDisk(-12, 0.5, 0.5, false);
  tower.particles.vx[thrown] = 11.0 / 3.0;
  tower.particles.vy[thrown] = 1.5;
  Simulation awake(off, tower), asleep(on, tower);
  asleep.run(static_cast<std::uint64_t>(2.9 / on.run.dt));
  awake.run(static_cast<std::uint64_t>(2.9 / on.run.dt));
  ASSERT_EQ(asleep.sleepingCount(), 6u) << "asleep before the hit";
  EXPECT_GT(asleep.sleepStats().skipped_steps, 1000u) << "the flight was jumped over";
  asleep.run(asleep.totalSteps() - asleep.stepCount());
  awake.run(awake.totalSteps() - awake.stepCount());
  EXPECT_EQ(asleep.sleepingCount(), 0u);
  EXPECT_GT(asleep.sleepStats().wakes_approach, 0u);
  const auto pa = positions(awake), pb = positions(asleep);
  ASSERT_EQ(pa.size(), pb.size());
  double worst = 0;
  for (const auto& [id, xy] : pa)
    worst = std::max(worst, std::hypot(xy[0] - pb.at(id)[0], xy[1] - pb.at(id)[1]));
  EXPECT_LT(worst, 0.02) << "largest distance between the awake and the woken tower's disks";
  EXPECT_LT(topOf(asleep), 5.0) << "the tower fell";
}

// A pyramid of three disks on the floor holds by friction: the pushed-apart base disks need
// the tangential springs of their contacts with the top one. Asleep, those contacts are set
// aside; a disk flying past just above the top (0.02 d gap, within the margin: it never
// touches) wakes the top by approach and the base disks with it. The contacts come back with
// their springs, so the woken pyramid stays where it slept: within 2e-5 d over the next two
// time units (it was stopped while moving below the rest speed, by less than that), where a
// pyramid that lost its springs would shift by F_t / k_t ~ 1e-4 d.
TEST(Sleeping, WokenContactsKeepTheirSpringsSoAWokenPyramidStaysPut) {
  JobConfig c = floorScene(4, R"({"speed": 0.01, "rest_time": 0.5, "wake_force": 1})");
  SimulationState s;
  Particles& p = s.particles;
  p.addDisk(-0.6, 0.5 - 1e-4, 0.5, false);
  p.addDisk(0.6, 0.5 - 1e-4, 0.5, false);
  p.addDisk(0, 1.3 - 2e-4, 0.5, false);
  // Apex at t = 1.8 right above the top disk's top: centre at 1.8 + 0.4 + 0.02.
  const std::size_t flyer = p.addDisk(-9, 2.22 - 0.5 * 1.8 * 1.8, 0.4, false);
  p.vx[flyer] = 5;
  p.vy[flyer] = 1.8;
  Simulation sim(c, std::move(s));
  sim.run(static_cast<std::uint64_t>(1.6 / c.run.dt));
  ASSERT_EQ(sim.sleepingCount(), 3u) << "the pyramid sleeps before the flyer passes";
  std::map<std::uint64_t, std::array<double, 2>> slept;
  for (const auto& [id, xy] : positions(sim))
    if (id < 3) slept[id] = xy;
  sim.run(sim.totalSteps() - sim.stepCount());
  EXPECT_GE(sim.sleepStats().wakes_approach, 1u);
  EXPECT_GE(sim.sleepStats().wakes_neighbour, 2u);
  const Particles& q = sim.particles();
  double worst = 0;
  for (std::size_t i = 0; i < q.size(); ++i)
    if (q.id[i] < 3)
      worst = std::max(worst, std::hypot(q.x[i] - slept[q.id[i]][0], q.y[i] - slept[q.id[i]][1]));
  EXPECT_LT(worst, 2e-5) << "largest displacement of a woken pyramid disk since it slept";
}

// How far a wake spreads (scene.sleeping.wake_hops): a sleeping column of six disks, a disk
// flying just over its top (0.02 d gap, within the margin, never touching) wakes the top one by
// approach; at that step the wake reaches wake_hops disks further down the touching column
// (1: the one below; 3: three below; 0: the whole touching group, all five).
TEST(Sleeping, AWakeSpreadsWakeHopsContactsDeep) {
  for (const auto& [hops, woken] : {std::pair{1, 2u}, std::pair{3, 4u}, std::pair{0, 6u}}) {
    JobConfig c = floorScene(3, R"({"speed": 0.01, "rest_time": 0.5, "wake_force": 1, "wake_hops": )" +
                                    std::to_string(hops) + "}");
    SimulationState s;
    Particles& p = s.particles;
    addColumn(p, 0, 6);
    const double top = p.y[5] + 0.5;
    const std::size_t flyer = p.addDisk(-9, top + 0.42 - 0.5 * 1.8 * 1.8, 0.4, false);
    p.vx[flyer] = 5;
    p.vy[flyer] = 1.8;
    Simulation sim(c, std::move(s));
    sim.run(static_cast<std::uint64_t>(1.6 / c.run.dt));
    ASSERT_EQ(sim.sleepingCount(), 6u) << "the column sleeps before the flyer passes";
    while (sim.sleepStats().wakes_approach == 0 && !sim.finished()) sim.step();
    ASSERT_EQ(sim.sleepStats().wakes_approach, 1u) << hops;
    EXPECT_EQ(6u - sim.sleepingCount(), woken) << "wake_hops " << hops;
    EXPECT_EQ(sim.sleepStats().wakes_neighbour, woken - 1) << "wake_hops " << hops;
  }
  // Part of the run's fingerprint only where it is not the old one-hop rule (stored jobs and
  // checkpoints of that rule keep theirs).
  JobConfig one = paperDefaults(2), three = one;
  one.scene.effects.sleeping = three.scene.effects.sleeping = true;
  JobConfig before = one;
  three.scene.sleeping.wake_hops = 3;
  EXPECT_NE(runFingerprint(one), runFingerprint(three));
  before.scene.sleeping.wake_hops = 1;
  EXPECT_EQ(runFingerprint(one), runFingerprint(before));
  // The field is checked: a negative or huge depth names it.
  const SpecResult bad = parseJobSpec(R"({"scene": {"sleeping": {"wake_hops": -1}}})");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.errors[0].path, "scene.sleeping.wake_hops");
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"sleeping": {"wake_hops": 1001}}})").ok());
}

// The rest measure in 3D (scene.sleeping.rest_measure). A sphere on the plate spinning about the
// plate's normal moves no contact point, and nothing in the paper's laws slows that spin: by
// the speed rule (|omega| r below speed) it never rests, by the slip rule it falls asleep, the
// spin's energy I omega^2 / 2 removed. In a pile the same spin makes the contacts slip: a sphere
// in the groove of two fixed ones (contact normals at 60 degrees from the plate) spinning about
// z slips at each by |omega| r sin 30 = |omega| / 4; by the slip rule it rests only once
// friction has brought that below the rest speed.
TEST(Sleeping, ASphereSpinningAboutThePlateNormalRestsBySlipNotBySpeed) {
  const auto scene = [](const char* measure) {
    return spec(std::string(R"({"scene": {"dimension": 3, "table_width": 20, "initial_pile": false,
        "effects": {"feeding": false, "removal": false, "sleeping": true},
        "sleeping": {"speed": 0.01, "rest_time": 0.5, "rest_measure": ")") + measure + R"("}},
      "run": {"duration": 4},
      "observables": {"x_top": false, "theta": false, "count": false, "kinetic_energy": false}})");
  };
  for (const char* measure : {"speed", "slip"}) {
    SimulationState s;
    s.particles.dimension = 3;
    const std::size_t i = s.particles.addSphere(0, 0, 0.5 - 1e-4, 0.5, false);
    s.particles.omega[i] = 1.0;  // about z: |omega| r = 0.5, fifty times the rest speed
    const double spinEnergy = 0.5 / s.particles.inv_inertia[i];
    Simulation sim(scene(measure), std::move(s));
    sim.run(sim.totalSteps());
    if (std::string(measure) == "speed") {
      EXPECT_EQ(sim.sleepingCount(), 0u);
      EXPECT_NEAR(sim.particles().omega[0], 1.0, 1e-9) << "nothing slows a spin about the normal";
    } else {
      EXPECT_EQ(sim.sleepingCount(), 1u);
      EXPECT_NEAR(sim.sleepStats().energy_removed, spinEnergy, 1e-3 * spinEnergy);
    }
  }
  SimulationState s;
  s.particles.dimension = 3;
  s.particles.addSphere(-0.5, 0, 0.5, 0.5, true);
  s.particles.addSphere(0.5, 0, 0.5, 0.5, true);
  const std::size_t top = s.particles.addSphere(0, 0, 0.5 + std::sqrt((1 - 1e-4) * (1 - 1e-4) - 0.25), 0.5, false);
  s.particles.omega[top] = 1.0;
  Simulation sim(scene("slip"), std::move(s));
  double slip = 0.25;
  while (!sim.finished() && sim.sleepingCount() == 0) {
    slip = std::abs(sim.particles().omega[top]) * 0.25;
    sim.step();
  }
  ASSERT_EQ(sim.sleepingCount(), 1u) << "the spin ends and the sphere rests by the end";
  EXPECT_GT(sim.time(), 0.6) << "not at once: its contacts slipped at 0.25";
  EXPECT_LT(slip, 1.5 * 0.01) << "the contacts' slip when it fell asleep";
  // The field is checked.
  const SpecResult bad = parseJobSpec(R"({"scene": {"sleeping": {"rest_measure": "spin"}}})");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.errors[0].path, "scene.sleeping.rest_measure");
}

// Frictionless (every energy is in the state: kinetic, potential, the normal springs), a kicked
// heap flows out: particles fall asleep as they come to rest and are woken by those still
// flowing. Falling asleep removes kinetic energy below speed^2 m / 2; waking adds none: the
// total never rises by more than the sampling rise of the always-awake run (1e-5 m g d per
// 0.01, engine_physics_test EnergyNeverRisesWithoutFeeding).
TEST(Sleeping, WakingAddsNoEnergy) {
  JobConfig c = spec(R"({"scene": {"table_width": 12, "pile": {"settle_time": 0},
      "contact": {"tangential": "none"},
      "effects": {"feeding": false, "sleeping": true},
      "sleeping": {"speed": 0.02, "rest_time": 0.2, "wake_force": 0.05}},
      "run": {"duration": 20}, "observables": {"x_top": false, "k_lr": false, "n_lr": false,
      "count": false, "kinetic_energy": false}})");
  Simulation sim(c, buildInitialPile(c));
  const double kn = c.scene.contact.k_n;
  auto energy = [&] {  // brute force over all pairs: sleeping pairs are not listed
    const Particles& p = sim.particles();
    double e = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (i >= p.fixed) e += p.kineticEnergy(i);
      if (i >= sim.pileBegin()) e += p.mass[i] * p.y[i];
      for (std::size_t j = std::max(i + 1, sim.pileBegin()); j < p.size(); ++j) {
        const double X = p.radius[i] + p.radius[j] - std::hypot(p.x[j] - p.x[i], p.y[j] - p.y[i]);
        if (X > 0) e += 0.5 * kn * X * X;
      }
    }
    return e;
  };
  sim.run(1);  // AB2's forward-Euler first step
  double e = energy(), rise = 0;
  const double e0 = e;
  while (!sim.finished()) {
    sim.run(10);
    const double now = energy();
    rise = std::max(rise, now - e);
    e = now;
  }
  const SleepStats& z = sim.sleepStats();
  EXPECT_GT(z.sleeps, 20u);
  EXPECT_GT(z.wakes_approach + z.wakes_force + z.wakes_neighbour, 5u) << "some woke";
  EXPECT_LT(e, e0 - 1.0) << "it dissipated";
  EXPECT_LT(rise, 1e-5);
}

// One drop from H = 5 onto a settled w = 12 pile, asleep in one run and awake in the other:
// the pile wakes before the grain lands (approach), and the kinetic energy of the slopes
// k_l + k_r matches the awake run's for the first contacts: its first 0.4 time units after
// the landing within 2 % of the peak.
TEST(Sleeping, ADropWakesASleepingPileAndItsFirstContactsMatchTheAwakeRun) {
  auto scene = [](bool sleeping) {
    return spec(std::string(R"({"scene": {"table_width": 12, "pile": {"settle_time": 60},
        "feed": {"interval": 10, "height": 5, "position": "uniform"}, "effects": {"sleeping": )") +
                (sleeping ? "true" : "false") + R"(},
        "sleeping": {"speed": 0.01, "rest_time": 1, "wake_force": 1}},
        "run": {"duration": 14, "sample_interval": 0.01, "seed": 4}})");
  };
  const JobConfig on = scene(true), off = scene(false);
  const SimulationState pile = buildInitialPile(off);
  Simulation a(off, pile), b(on, pile);
  a.run(a.totalSteps());
  b.run(b.totalSteps());
  ASSERT_EQ(a.failure(), "");
  ASSERT_EQ(b.failure(), "");
  EXPECT_GT(b.sleepStats().sleeps, 0u);
  EXPECT_GT(b.sleepStats().wakes_approach, 0u) << "the grain wakes the pile before it lands";
  const auto& ta = column(a, "t");
  const auto& ka = column(a, "k_l");
  const auto& kra = column(a, "k_r");
  const auto& kb = column(b, "k_l");
  const auto& krb = column(b, "k_r");
  ASSERT_EQ(ta, column(b, "t"));
  // The landing: the first sample after the drop (t = 10) where the fall has ended, i.e. the
  // kinetic energy first drops (the grain in flight counts in k_l or k_r).
  std::size_t land = 0;
  for (std::size_t k = 1; k < ta.size(); ++k)
    if (ta[k] > 10.2 && ka[k] + kra[k] < ka[k - 1] + kra[k - 1]) {
      land = k;
      break;
    }
  ASSERT_GT(land, 0u);
  double peak = 0, worst = 0;
  for (std::size_t k = land - 20; k < land + 40 && k < ta.size(); ++k) {
    peak = std::max(peak, ka[k] + kra[k]);
    worst = std::max(worst, std::abs((ka[k] + kra[k]) - (kb[k] + krb[k])));
  }
  EXPECT_LT(worst, 0.02 * peak) << "peak " << peak;
}

// The quiet-time jump (sleeping.skip) against stepping through the same quiet time with the
// same sleepers: the series has the same times, and until the first grain lands (t = 8 + its
// fall of sqrt(2 H) = 6.3) the same counts, tops and pile counts, and kinetic energies within
// rounding (the jump moves a grain in flight in closed form, AB2 along the same parabola but
// for its first step's offset g dt^2 / 2). After the landing the two differ as any two runs
// whose states differ by rounding do, which the accuracy study measures (docs/performance.md).
TEST(Sleeping, TheJumpChangesNothingButRounding) {
  auto scene = [](bool skip) {
    return spec(std::string(R"({"scene": {"table_width": 10, "pile": {"settle_time": 40},
        "feed": {"interval": 8}, "effects": {"sleeping": true},
        "sleeping": {"speed": 0.01, "rest_time": 0.5, "wake_force": 1, "skip": )") +
                (skip ? "true" : "false") + R"(}},
        "run": {"duration": 40, "seed": 2}})");
  };
  const JobConfig jump = scene(true), walk = scene(false);
  const SimulationState pile = buildInitialPile(jump);
  Simulation a(jump, pile), b(walk, pile);
  a.run(a.totalSteps());
  b.run(b.totalSteps());
  ASSERT_GT(a.sleepStats().skipped_steps, a.stepCount() / 4) << "quiet time was jumped over";
  EXPECT_EQ(b.sleepStats().skipped_steps, 0u);
  ASSERT_EQ(column(a, "t"), column(b, "t"));
  const auto& t = column(a, "t");
  std::size_t flight = 0;  // the rows before the first landing
  while (flight < t.size() && t[flight] < 14.2) ++flight;
  ASSERT_GT(flight, 100u);
  for (const char* name : {"count", "N_l", "N_r", "x_top", "y_top", "k_l", "k_r", "kinetic_energy"}) {
    const auto& u = column(a, name);
    const auto& v = column(b, name);
    for (std::size_t k = 0; k < flight; ++k)
      ASSERT_NEAR(u[k], v[k], 1e-9 * (1 + std::abs(v[k]))) << name << " at t = " << t[k];
  }
  EXPECT_EQ(a.failure(), "");
  EXPECT_EQ(b.failure(), "");
}

// The same spec and seed give the same bits, also after a checkpoint and resume taken while
// particles sleep, inside a jump (cut there by run()) and while a grain is in flight.
TEST(Sleeping, CheckpointResumeIsBitIdentical) {
  const JobConfig c = spec(R"({"scene": {"table_width": 10, "pile": {"settle_time": 40},
      "feed": {"interval": 6, "position": "uniform"}, "effects": {"sleeping": true},
      "sleeping": {"speed": 0.01, "rest_time": 0.5, "wake_force": 1}},
      "run": {"duration": 30, "seed": 5}})");
  const SimulationState pile = buildInitialPile(c);
  {
    Simulation sim(c, pile);
    sim.run(sim.totalSteps());
    ASSERT_GT(sim.sleepStats().skips, 10u);
    ASSERT_GT(sim.sleepStats().wakes_approach, 0u);
  }
  test::expectResumeBitIdentical(c, pile, {1, 2500, 5555, 6050, 12001, 17777, 29999});
}

// 3D, on the plate with its rim, with freezing: the cone sleeps, drops wake it, the watchdog
// stays quiet and a resume gives the same bits.
TEST(Sleeping, ThreeDimensionalPileWithThePlateAndFreezing) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 8,
      "pile": {"settle_time": 10}, "feed": {"interval": 2, "height": 6},
      "effects": {"freezing": true, "sleeping": true},
      "freezing": {"speed": 0.05, "rest_time": 2},
      "sleeping": {"speed": 0.02, "rest_time": 0.5, "wake_force": 1}},
    "run": {"duration": 12, "sample_interval": 0.1}})");
  const SimulationState pile = buildInitialPile(c);
  {
    Simulation sim(c, pile);
    sim.run(sim.totalSteps());
    EXPECT_EQ(sim.failure(), "");
    EXPECT_GT(sim.sleepStats().sleeps, 10u);
    EXPECT_GT(sim.sleepStats().wakes_approach + sim.sleepStats().wakes_force, 0u);
    EXPECT_GT(sim.frozenCount(), 0u);
    EXPECT_GT(sim.fedCount(), 4u);
    const Particles& p = sim.particles();
    // No pair of two fixed particles is listed; sleepers and frozen ones have no velocity.
    for (const Pair& q : sim.neighbours().pairs()) EXPECT_FALSE(q.i < p.fixed && q.j < p.fixed);
    for (std::size_t i = sim.pileBegin(); i < p.fixed; ++i) EXPECT_EQ(p.vz[i], 0.0);
  }
  test::expectResumeBitIdentical(c, pile, {3000, 7001});
}

// The 3D rest rules (rest_measure "slip", force_steps 2: the force test on the mean of two
// steps, with the last step's forces in the effect's checkpoint section) in a fed cone and in
// the 2D checkpoint scene: sleeps, wakes and jumps happen, the watchdog stays quiet, a resume
// gives the same bits, and the field is checked. (What the two-step mean is for, a resting 3D
// contact whose force alternates step by step, shows at (30, 30, 80): docs/sleeping.md.)
TEST(Sleeping, TheTwoStepForceTestAndTheSlipRuleResumeBitIdentically) {
  const JobConfig three = spec(R"({"scene": {"dimension": 3, "table_width": 8,
      "pile": {"settle_time": 10}, "feed": {"interval": 2, "height": 6},
      "effects": {"sleeping": true},
      "sleeping": {"speed": 0.02, "rest_time": 0.5, "wake_force": 1, "rest_measure": "slip", "force_steps": 2}},
    "run": {"duration": 12, "sample_interval": 0.1}})");
  const JobConfig two = spec(R"({"scene": {"table_width": 10, "pile": {"settle_time": 40},
      "feed": {"interval": 6, "position": "uniform"}, "effects": {"sleeping": true},
      "sleeping": {"speed": 0.01, "rest_time": 0.5, "wake_force": 1, "force_steps": 2}},
      "run": {"duration": 30, "seed": 5}})");
  for (const JobConfig* c : {&three, &two}) {
    const SimulationState pile = buildInitialPile(*c);
    Simulation sim(*c, pile);
    sim.run(sim.totalSteps());
    EXPECT_EQ(sim.failure(), "");
    EXPECT_GT(sim.sleepStats().sleeps, 10u);
    EXPECT_GT(sim.sleepStats().wakes_approach + sim.sleepStats().wakes_force, 0u);
    test::expectResumeBitIdentical(*c, pile, {1, 3000, 7001, 9999});
    // The last-step forces travel in the checkpoint: a resumed run holds the uninterrupted
    // run's, bit for bit (NaN included), one step after the resume.
    Simulation whole(*c, pile), first(*c, pile);
    whole.run(7002);
    first.run(7001);
    Simulation resumed = Simulation::fromCheckpoint(*c, first.checkpoint(), first.series());
    resumed.run(1);
    const auto bits = [](const std::vector<double>& v) {
      return std::vector<std::uint8_t>(reinterpret_cast<const std::uint8_t*>(v.data()),
                                       reinterpret_cast<const std::uint8_t*>(v.data() + v.size()));
    };
    ASSERT_FALSE(whole.particles().fx_last.empty());
    EXPECT_EQ(bits(resumed.particles().fx_last), bits(whole.particles().fx_last));
    EXPECT_EQ(bits(resumed.particles().fz_last), bits(whole.particles().fz_last));
    EXPECT_EQ(bits(resumed.particles().fx_ref), bits(whole.particles().fx_ref));
  }
  JobConfig one = two;
  one.scene.sleeping.force_steps = 1;
  EXPECT_NE(runFingerprint(one), runFingerprint(two));
  const SpecResult bad = parseJobSpec(R"({"scene": {"sleeping": {"force_steps": 3}}})");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.errors[0].path, "scene.sleeping.force_steps");
}

// The neighbour list keeps aside the pairs a renumbering makes fixed-fixed, with their
// histories, renumbers them with the others, and lists them again, sorted, with their
// histories, when one of their ends is no longer fixed; the pairs it kept are untouched.
TEST(Sleeping, TheListKeepsFixedPairsAsideAndListsThemAgain) {
  Particles p;
  for (int k = 0; k < 6; ++k) p.addDisk(k * 0.95, 0, 0.5, false);
  NeighbourList list(0.2, 1);
  list.keepAside(true);
  list.rebuild(p);
  ASSERT_EQ(list.pairs().size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) list.history()[k] = static_cast<double>(k + 1);
  const std::vector<Pair> before = list.pairs();
  const std::vector<double> history = list.history();
  auto mapOf = [](const std::vector<std::uint32_t>& order) {
    std::vector<std::uint32_t> map(order.size());
    for (std::uint32_t k = 0; k < order.size(); ++k) map[order[k]] = k;
    return map;
  };
  // Particles 2, 3 and 4 fixed (moved to the front in that order): pairs (2,3) and (3,4) go
  // aside as (0,1) and (1,2).
  const std::vector<std::uint32_t> first = {2, 3, 4, 0, 1, 5};
  list.renumber(mapOf(first), 0, 3, /*flip_on_swap=*/false);
  EXPECT_EQ(list.pairs().size(), 3u);
  ASSERT_EQ(list.aside().size(), 2u);
  std::set<std::pair<std::uint32_t, std::uint32_t>> aside;
  for (const Pair& q : list.aside()) aside.insert({q.i, q.j});
  EXPECT_EQ(aside, (std::set<std::pair<std::uint32_t, std::uint32_t>>{{0, 1}, {1, 2}}));
  // 3 (now index 1) is no longer fixed: [2, 4 | 3, 0, 1, 5]; both its pairs come back.
  const std::vector<std::uint32_t> second = {0, 2, 1, 3, 4, 5};
  list.renumber(mapOf(second), 3, 2, false);
  EXPECT_TRUE(list.aside().empty());
  ASSERT_EQ(list.pairs().size(), 5u);
  EXPECT_TRUE(std::is_sorted(list.pairs().begin(), list.pairs().end(), [](const Pair& a, const Pair& b) {
    return a.i < b.i || (a.i == b.i && a.j < b.j);
  }));
  // The original particle at each index now: first then second applied.
  std::vector<std::uint32_t> original(6);
  for (std::uint32_t k = 0; k < 6; ++k) original[k] = first[second[k]];
  std::map<std::pair<std::uint32_t, std::uint32_t>, double> byOriginal;
  for (std::size_t k = 0; k < 5; ++k) {  // 2D: a pair's history does not depend on its order
    const std::uint32_t a = original[list.pairs()[k].i], b = original[list.pairs()[k].j];
    byOriginal[{std::min(a, b), std::max(a, b)}] = list.history()[k];
  }
  for (std::size_t k = 0; k < 5; ++k)
    EXPECT_DOUBLE_EQ(byOriginal.at({before[k].i, before[k].j}), history[k]) << k;
  // Without keepAside the pairs are dropped, as freezing alone has it.
  NeighbourList plain(0.2, 1);
  plain.rebuild(p);
  plain.renumber(mapOf(first), 0, 3, false);
  EXPECT_TRUE(plain.aside().empty());
  EXPECT_EQ(plain.pairs().size(), 3u);
}

TEST(Sleeping, SpecValidationNamesTheField) {
  const SpecResult bad = parseJobSpec(R"({"scene": {"effects": {"sleeping": true},
      "sleeping": {"speed": 0, "rest_time": -1, "wake_force": 0, "margin": 2, "check_interval": 1e-5}}})");
  EXPECT_FALSE(bad.ok());
  std::set<std::string> paths;
  for (const auto& e : bad.errors) paths.insert(e.path);
  for (const char* p : {"scene.sleeping.speed", "scene.sleeping.rest_time", "scene.sleeping.wake_force",
                        "scene.sleeping.margin", "scene.sleeping.check_interval"})
    EXPECT_TRUE(paths.count(p)) << p;
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"sleeping": {"skip": 3}}})").ok());
  // Off by default; the paper's scene is always awake.
  EXPECT_FALSE(parseJobSpec("{}").config.scene.effects.sleeping);
}

// Which history a pair keeps when its ends swap index order (renumber, restore): the same in
// 2D, the negated one in 3D. The forces of one touching, sliding, spinning pair with history
// h are computed with the pair in either order, h kept (2D) or negated (3D): the same forces
// and torques on the same particles, bit for bit.
TEST(Sleeping, APairsHistoryUnderASwapOfItsEndsIsKeptIn2DAndNegatedIn3D) {
  for (const int dim : {2, 3}) {
    const JobConfig c = paperDefaults(dim);
    auto forcesWith = [&](bool swapped) {
      Particles p;
      p.dimension = dim;
      auto add = [&](double x, double y, double vx, double w) {
        const std::size_t i = dim == 3 ? p.addSphere(x, y, 0.1 * x, 0.5, false) : p.addDisk(x, y, 0.5, false);
        p.vx[i] = vx;
        p.omega[i] = w;
        if (dim == 3) p.omega_x[i] = 0.3 * w;
      };
      if (!swapped) add(0, 0, 0.2, 1.0), add(0.9, 0.2, -0.1, -2.0);
      else add(0.9, 0.2, -0.1, -2.0), add(0, 0, 0.2, 1.0);
      NeighbourList list(0.2, dim == 3 ? 3 : 1);
      list.rebuild(p);
      EXPECT_EQ(list.pairs().size(), 1u);
      const double sign = swapped && NeighbourList::historyFlipsOnSwap(dim) ? -1.0 : 1.0;
      for (int k = 0; k < list.historyWidth(); ++k) list.history()[k] = sign * (0.002 + 0.001 * k);
      WallHistory walls(dim == 3 ? 1 : 0, std::vector<double>(2 * (dim == 3 ? 3 : 1), 0.0));
      SceneConfig scene = c.scene;
      scene.table = false;  // no plate: the pair alone
      makeContactForces(scene, c.run.dt)->compute(p, list, {}, walls);
      // Forces and torques of the particle first added (A), then of B.
      const std::size_t a = swapped ? 1 : 0, b = 1 - a;
      std::vector<double> out = {p.fx[a], p.fy[a], p.torque[a], p.fx[b], p.fy[b], p.torque[b]};
      if (dim == 3) out.insert(out.end(), {p.fz[a], p.torque_x[a], p.fz[b], p.torque_x[b]});
      return out;
    };
    EXPECT_EQ(forcesWith(false), forcesWith(true)) << dim << "D";
  }
}

// A regrouping (a sleep or a wake) keeps the neighbour list valid instead of rebuilding it
// (NeighbourList::renumber): at every step of a drop onto a sleeping pile, every pair within
// reach of contact (r_i + r_j) with a mobile end is listed, the row index first() matches the
// pairs, and the pairs are in (i, j) order (whenever the next step uses the list as it is); the run regroups often (sleeps and wakes) and
// rebuilds less often than it regroups.
TEST(Sleeping, ARegroupingKeepsEveryPairInReachListed) {
  const JobConfig c = spec(R"({"scene": {"table_width": 12, "pile": {"settle_time": 60},
      "feed": {"interval": 3, "height": 5, "position": "uniform"}, "effects": {"sleeping": true},
      "sleeping": {"rest_time": 0.5}},
      "run": {"duration": 30, "sample_interval": 0.1, "seed": 4}})");
  Simulation sim(c, buildInitialPile(c));
  std::size_t checked = 0, regroupingsChecked = 0;
  std::uint64_t regroupings = 0, lastSleeps = 0, lastWakes = 0;
  while (!sim.finished()) {
    sim.step();
    const SleepStats& z = sim.sleepStats();
    const std::uint64_t wakes = z.wakes_approach + z.wakes_force + z.wakes_neighbour;
    const bool regrouped = z.sleeps != lastSleeps || wakes != lastWakes;
    regroupings += regrouped;
    lastSleeps = z.sleeps;
    lastWakes = wakes;
    if (!regrouped && sim.stepCount() % 7 != 0) continue;  // O(N^2) each
    const Particles& p = sim.particles();
    const NeighbourList& list = sim.neighbours();
    if (list.needsRebuild(p)) continue;  // a drop or motion: the next step rebuilds it first
    std::set<std::pair<std::uint32_t, std::uint32_t>> listed;
    for (const Pair& q : list.pairs()) listed.insert({q.i, q.j});
    ASSERT_TRUE(std::is_sorted(list.pairs().begin(), list.pairs().end(), [](const Pair& a, const Pair& b) {
      return a.i < b.i || (a.i == b.i && a.j < b.j);
    }));
    ASSERT_EQ(list.first().size(), p.size() + 1);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::uint32_t k = list.first()[i]; k < list.first()[i + 1]; ++k) ASSERT_EQ(list.pairs()[k].i, i);
    for (std::uint32_t i = 0; i < p.size(); ++i)
      for (std::uint32_t j = i + 1; j < p.size(); ++j) {
        if (j < p.fixed) continue;  // two fixed ends: not evaluated
        const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], reach = p.radius[i] + p.radius[j];
        if (dx * dx + dy * dy < reach * reach) {
          ASSERT_TRUE(listed.count({i, j})) << "pair " << i << ", " << j << " touches and is not listed at step "
                                            << sim.stepCount();
        }
      }
    ++checked;
    regroupingsChecked += regrouped;
  }
  std::printf("regroupings %llu (%zu checked right after, the list not rebuilt), list builds %llu, steps checked %zu\n",
              static_cast<unsigned long long>(regroupings), regroupingsChecked,
              static_cast<unsigned long long>(sim.neighbours().builds()), checked);
  EXPECT_GT(checked, 1000u);
  EXPECT_GE(regroupingsChecked, 10u) << "regroupings the list stayed valid through";
}
