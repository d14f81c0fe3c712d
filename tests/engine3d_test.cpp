// The 3D engine (paper §6, physics notes §2 and §4): spheres on a plate, against closed forms
// and conservation laws on small scenes. Scenes are job-spec JSON, i.e. valid API payloads.
#include <gtest/gtest.h>

#include <cmath>
#include <array>
#include <fstream>
#include <map>
#include <set>
#include <numbers>
#include <sstream>

#include "jobspec.h"
#include "sandpile/analysis.h"
#include "sandpile/calibration.h"
#include "sandpile/config.h"
#include "sandpile/contact_forces.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"
#include "engine_checks.h"

using namespace sandpile;

namespace {

JobConfig spec(const std::string& json) {
  SpecResult r = parseJobSpec(json);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].value +
                                                      "; allowed " + r.errors[0].allowed);
  return r.config;
}

// A bare 3D scene: the plate (diameter 20) without rim spheres or pile, no feeding, removal
// or observables; `more` adds scene fields.
JobConfig bare3D(const std::string& more = "", const std::string& run = R"("duration": 4)",
                 const std::string& effects = "") {
  return spec(R"({"scene": {"dimension": 3, "table_width": 20, "initial_pile": false,
      "effects": {"feeding": false, "removal": false)" + effects + "}" + more + R"(},
    "run": {)" + run + R"(},
    "observables": {"x_top": false, "theta": false, "count": false, "kinetic_energy": false}})");
}

SimulationState empty3D() {
  SimulationState s;
  s.particles.dimension = 3;
  return s;
}

double kinetic(const Particles& p) {
  double e = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i) e += p.kineticEnergy<3>(i);
  return e;
}

}  // namespace

// The spec's dimension switches every absent field to the paper's 3D value.
TEST(Sphere3D, DimensionSelectsThePapersDefaults) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3}})");
  EXPECT_EQ(c.scene.dimension, 3);
  EXPECT_EQ(c.scene.contact.k_n, 1e4);
  EXPECT_EQ(c.scene.contact.eta_n, 140.0);
  EXPECT_EQ(c.scene.contact.k_t, 2500.0);
  EXPECT_EQ(c.scene.contact.eta_t, 72.0);
  EXPECT_EQ(c.scene.contact.mu, 0.2);
  EXPECT_EQ(c.scene.table_width, 30.0);
  EXPECT_EQ(c.scene.feed.height, 30.0);
  EXPECT_TRUE(c.observables.theta);
  EXPECT_FALSE(c.observables.k_lr);
  // An explicit field still wins; 2D-only choices are refused with their path.
  EXPECT_EQ(spec(R"({"scene": {"dimension": 3, "contact": {"mu": 0.5}}})").scene.contact.mu, 0.5);
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"dimension": 3}, "observables": {"k_lr": true}})").ok());
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"dimension": 4}})").ok());
  EXPECT_FALSE(parseJobSpec(R"({"observables": {"theta": true}})").ok());
}

// Restitution of the 3D normal law, converged in dt (physics notes §1: 0.210 for a sphere
// d = 1 on the fixed plate, 0.137 for two free spheres, LAMMPS 0.1370 at dt = 1e-5).
TEST(Sphere3D, RestitutionConvergedMatchesPaperAndClosedForm) {
  const ContactCalibration cal = calibrateContacts(spec(R"({"scene": {"dimension": 3}})"));
  EXPECT_NEAR(cal.restitution_table, 0.210, 0.01);
  EXPECT_NEAR(cal.restitution_pair, 0.137, 0.01);
  EXPECT_NEAR(cal.restitution_table, cal.restitution_table_closed_form, 2e-3);
  EXPECT_NEAR(cal.restitution_pair, cal.restitution_pair_closed_form, 2e-3);
  std::printf("3D restitution (dt = %g): plate %.4f (closed form %.4f), pair %.4f (closed form %.4f)\n",
              cal.dt_converged, cal.restitution_table, cal.restitution_table_closed_form,
              cal.restitution_pair, cal.restitution_pair_closed_form);
}

// A sphere sliding on the plate ends rolling at 5/7 of its speed (I = 2 m r^2/5), with the
// paper's tangential dashpot and without one.
class SlidingSphere : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(Sphere3D, SlidingSphere, ::testing::Values(0.0, 72.0));
TEST_P(SlidingSphere, EndsRollingAtFiveSevenths) {
  JobConfig c = bare3D();
  c.scene.contact.eta_t = GetParam();
  SimulationState s = empty3D();
  const std::size_t i = s.particles.addSphere(0, 0, 0.5 - 1e-4, 0.5, false);  // resting overlap
  s.particles.vx[i] = 1.0;
  Simulation sim(c, std::move(s));
  // Without a tangential dashpot the spring keeps a small stick oscillation under velocity
  // Verlet (neutral on undamped modes): compare the means over the last time unit.
  const std::uint64_t last = static_cast<std::uint64_t>(1.0 / c.run.dt);
  sim.run(sim.totalSteps() - last);
  double v = 0, spin = 0;
  for (std::uint64_t k = 0; k < last; ++k) {
    sim.step();
    v += sim.particles().vx[0] / last;
    spin += sim.particles().omega_y[0] * sim.particles().radius[0] / last;
  }
  const Particles& p = sim.particles();
  EXPECT_NEAR(v, 5.0 / 7.0, 2e-3);
  EXPECT_NEAR(spin, 5.0 / 7.0, 2e-3);  // rolling: v_x - r ω_y = 0
  EXPECT_NEAR(p.vy[0], 0.0, 1e-12);
  EXPECT_NEAR(p.omega_x[0], 0.0, 1e-12);
  std::printf("sliding sphere, eta_t = %g: mean v = %.5f, r omega_y = %.5f (5/7 = %.5f)\n",
              GetParam(), v, spin, 5.0 / 7.0);
}

// An oblique grazing impact (μ = 0.5, 76° from the normal) does not gain energy: on the plate,
// and on a fixed sphere hit off-centre (a LAMMPS wall model once gained 34 % there).
TEST(Sphere3D, GrazingImpactGainsNoEnergy) {
  JobConfig c = bare3D(R"(, "contact": {"mu": 0.5})", R"("duration": 1)", R"(, "gravity": false)");
  const double a = 76.0 * std::numbers::pi / 180.0;
  for (const bool plate : {true, false}) {
    JobConfig cc = c;
    cc.scene.table = plate;
    SimulationState s = empty3D();
    if (!plate) s.particles.addSphere(0, 0, -0.5, 0.5, true);  // a fixed sphere below
    const double z0 = plate ? 0.5 + 0.05 : 0.5 + 0.05;
    const std::size_t i = s.particles.addSphere(-0.05 * std::tan(a), 0, z0, 0.5, false);
    s.particles.vx[i] = std::sin(a);
    s.particles.vz[i] = -std::cos(a);
    const double before = kinetic(s.particles);
    Simulation sim(cc, std::move(s));
    double most = 0;
    for (std::uint64_t k = 0; k < sim.totalSteps(); ++k) {
      sim.step();
      most = std::max(most, kinetic(sim.particles()));
    }
    const double after = kinetic(sim.particles());
    EXPECT_LT(after, before) << (plate ? "plate" : "sphere");
    EXPECT_LE(most, before * (1 + 1e-9)) << (plate ? "plate" : "sphere");
    EXPECT_GT(sim.particles().vz[sim.particles().fixed], 0.0) << "it bounced";
    std::printf("grazing impact on the %s: E_after / E_before = %.4f\n", plate ? "plate" : "sphere",
                after / before);
  }
}

// The tangential history stays in the current tangent plane while a contact rolls: a sphere
// rolling over a fixed sphere turns the normal by tens of degrees; Ψ·n stays at round-off.
TEST(Sphere3D, HistoryStaysInTheTangentPlaneWhileRolling) {
  JobConfig c = bare3D(R"(, "table": false)", R"("duration": 3)");
  SimulationState s = empty3D();
  s.particles.addSphere(0, 0, 0, 0.5, true);
  const std::size_t i = s.particles.addSphere(0.05, 0.02, 1.0 - 1e-4, 0.5, false);
  s.particles.vx[i] = 0.05;
  Simulation sim(c, std::move(s));
  double worst = 0, turned = 0, largest = 0;
  ASSERT_EQ(c.run.integrator, IntegratorKind::VelocityVerlet);
  for (std::uint64_t k = 0; k < sim.totalSteps(); ++k) {
    // Velocity Verlet drifts before the forces: the normal they used is the one after the step.
    sim.step();
    const Particles& p = sim.particles();
    const double dx = p.x[1] - p.x[0], dy = p.y[1] - p.y[0], dz = p.z[1] - p.z[0];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    const auto& pairs = sim.neighbours().pairs();
    if (pairs.empty() || d >= 1.0) continue;
    const double* psi = sim.neighbours().history().data();
    const double mag = std::sqrt(psi[0] * psi[0] + psi[1] * psi[1] + psi[2] * psi[2]);
    largest = std::max(largest, mag);
    if (mag > 0) worst = std::max(worst, std::abs(psi[0] * dx + psi[1] * dy + psi[2] * dz) / (d * mag));
    turned = std::max(turned, std::acos(dz / d));
  }
  EXPECT_GT(turned, 0.3) << "the contact rolled";
  EXPECT_GT(largest, 0.0) << "the contact held a history";
  EXPECT_LT(worst, 1e-12);
}

// The smallest 3D spheres (diameter 0.8) in a dense cluster at dt = 1e-3 stay stable (issue
// 7), under the 3D default integrator (velocity Verlet; AB2 is the hazard pinned below). A
// cone of touching spheres of diameter 0.8 on the plate (lattice spacing 0.8, inside the rim)
// with small random velocities collapses and comes to rest: no watchdog stop, overlaps stay
// within 5 % of the diameter (impacts at up to sqrt(2 g h)), and the mechanical energy
// (kinetic plus gravity's; the springs hold little) never rises above its start.
TEST(Sphere3D, DenseClusterOfSmallestSpheresStaysStable) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 10,
      "radius_min": 0.4, "radius_max": 0.4, "effects": {"feeding": false},
      "pile": {"lattice_spacing": 0.8, "settle_time": 0}},
    "run": {"duration": 30}, "observables": {"x_top": false, "theta": false}})");
  const SimulationState cone = buildInitialPile(c);
  auto mechanical = [](const Particles& p) {
    double e = kinetic(p);
    for (std::size_t i = p.fixed; i < p.size(); ++i) e += p.mass[i] * p.z[i];
    return e;
  };
  const double start = mechanical(cone.particles);
  Simulation sim(c, cone);
  double most = start, worstOverlap = 0;
  for (std::uint64_t k = 0; k < sim.totalSteps(); k += 100) {
    sim.run(100);
    const Particles& p = sim.particles();
    most = std::max(most, mechanical(p));
    for (const Pair& q : sim.neighbours().pairs()) {
      const double d = std::hypot(p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i], p.z[q.j] - p.z[q.i]);
      worstOverlap = std::max(worstOverlap, p.radius[q.i] + p.radius[q.j] - d);
    }
  }
  const Particles& p = sim.particles();
  EXPECT_EQ(sim.failure(), "");
  EXPECT_GT(p.mobileCount(), 100u);
  EXPECT_LE(most, start * (1 + 1e-9));
  EXPECT_LT(worstOverlap, 0.05 * 0.8);
  EXPECT_LT(kinetic(p) / p.mobileCount(), 1e-4);
  std::printf("dense cluster of %zu spheres d = 0.8: mechanical energy start %.4g, largest %.4g, "
              "largest overlap %.3g, final kinetic energy per particle %.3g\n",
              p.mobileCount(), start, most, worstOverlap, kinetic(p) / p.mobileCount());
}

// What the dt guard says about the 3D modes (docs/model.md "dt guard in 3D"): under the
// paper's AB2 the smallest pair's tangential spring-dashpot has its limit at 0.99856e-3, just
// below the paper's dt = 1e-3, and the guard refuses that dt, naming the mode; the 3D default,
// velocity Verlet at 1e-3, is accepted.
TEST(Sphere3D, GuardRefusesAB2AtThePapersDtAcceptsTheDefault) {
  JobConfig c = spec(R"({"scene": {"dimension": 3}})");
  EXPECT_EQ(c.run.integrator, IntegratorKind::VelocityVerlet);
  EXPECT_EQ(c.run.dt, 1e-3);
  EXPECT_TRUE(validate(c).empty());
  for (const StabilityLimit& l : stabilityLimits(c))
    std::printf("velocity Verlet: %s: k/m %.4g, c/m %.4g, dt limit %.6g\n", l.mode.c_str(),
                l.k_over_m, l.c_over_m, l.dt_limit);
  c.run.integrator = IntegratorKind::AdamsBashforth2;
  double tangential = 1e300;
  for (const StabilityLimit& l : stabilityLimits(c)) {
    std::printf("AB2: %s: k/m %.4g, c/m %.4g, dt limit %.6g\n", l.mode.c_str(), l.k_over_m,
                l.c_over_m, l.dt_limit);
    if (l.mode.find("tangential") != std::string::npos) tangential = std::min(tangential, l.dt_limit);
  }
  EXPECT_NEAR(tangential, 0.99856e-3, 1e-8);
  const std::vector<FieldError> errors = validate(c);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "run.dt");
  EXPECT_NE(errors[0].allowed.find("tangential spring-dashpot with rotation, two spheres"),
            std::string::npos) << errors[0].allowed;
  // The spec's "paper" preset is AB2 at 1e-3: refused in 3D with that message.
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"dimension": 3}, "run": {"accuracy": "paper"}})").ok());
  c.run.dt = 5e-4;
  EXPECT_TRUE(validate(c).empty());
  // Accepted, but above half the pair's limit the results warn that spheres with several
  // contacts chatter under AB2 (docs/model.md "dt guard in 3D"); at 4.5e-4, or under velocity
  // Verlet at 1e-3, they do not.
  auto manyContactWarnings = [](const JobConfig& k) {
    int n = 0;
    for (const std::string& w : stabilityWarnings(k)) n += w.find("several contacts") != std::string::npos;
    return n;
  };
  c.run.dt = 7e-4;
  EXPECT_TRUE(validate(c).empty());
  EXPECT_GE(manyContactWarnings(c), 1);
  c.run.dt = 4.5e-4;
  EXPECT_EQ(manyContactWarnings(c), 0);
  c.run.integrator = IntegratorKind::AdamsBashforth3;  // limit 5.49e-4: the same rule
  c.run.dt = 4e-4;
  EXPECT_GE(manyContactWarnings(c), 1);
  c.run.dt = 2.5e-4;
  EXPECT_EQ(manyContactWarnings(c), 0);
  c.run.integrator = IntegratorKind::VelocityVerlet;
  c.run.dt = 1e-3;
  EXPECT_EQ(manyContactWarnings(c), 0);
}

// Why the guard refuses it (a hazard pinned, physics notes §3): a small cone of the paper's
// spheres (d in [0.8, 1]) under AB2 at dt = 1e-3 never comes to rest -
// every sphere has several contacts, so its tangential (and normal) damping rate is several
// times the pair's and beyond AB2's limit dt λ < 1; the Coulomb cap bounds the chatter but it
// keeps the pile boiling. Under velocity Verlet, or AB2 at dt = 5e-4, it settles.
TEST(Sphere3D, AB2AtThePapersDtKeepsAPileBoiling) {
  JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 10,
      "effects": {"feeding": false}, "pile": {"settle_time": 0}},
    "run": {"duration": 60}, "observables": {"x_top": false, "theta": false}})");
  const SimulationState cone = buildInitialPile(c);
  auto restingEnergy = [&](IntegratorKind kind, double dt) {
    JobConfig k = c;
    k.run.integrator = kind;
    k.run.dt = dt;  // AB2 at 1e-3 is above the guard's limit: built without validate()
    Simulation sim(k, cone);
    sim.run(sim.totalSteps());
    EXPECT_EQ(sim.failure(), "");
    return kinetic(sim.particles()) / sim.particles().mobileCount();
  };
  const double ab2 = restingEnergy(IntegratorKind::AdamsBashforth2, 1e-3);
  const double ab2half = restingEnergy(IntegratorKind::AdamsBashforth2, 5e-4);
  const double vv = restingEnergy(IntegratorKind::VelocityVerlet, 1e-3);
  std::printf("kinetic energy per sphere after 60 time units: AB2 dt 1e-3 %.3g, AB2 dt 5e-4 "
              "%.3g, velocity Verlet dt 1e-3 %.3g\n", ab2, ab2half, vv);
  EXPECT_GT(ab2, 1e-5);
  EXPECT_GT(ab2, 100 * vv);
  EXPECT_LT(vv, 1e-6);
  EXPECT_LT(ab2half, ab2 / 10);
}

// A small 3D pile, fed: resumed from a checkpoint at any step it gives the same bits.
TEST(Sphere3D, CheckpointResumeIsBitIdentical) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 8,
      "pile": {"settle_time": 5}, "feed": {"interval": 0.5, "height": 6}},
    "run": {"duration": 3, "sample_interval": 0.1}})");
  const SimulationState pile = buildInitialPile(c);
  EXPECT_GT(pile.particles.mobileCount(), 10u);
  Simulation whole(c, pile);
  whole.run(whole.totalSteps());
  EXPECT_EQ(whole.failure(), "");
  EXPECT_GT(whole.fedCount(), 4u);
  test::expectResumeBitIdentical(c, pile, {1, 500, 1234, 2999});
}

// The scene: rim spheres of diameter 0.8 on the plate's edge; the pile covers the plate;
// particles that leave the plate are removed; the top's azimuth and θ are angles.
TEST(Sphere3D, SceneRimRemovalAndObservables) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 8,
      "pile": {"settle_time": 10}, "feed": {"interval": 0.2, "height": 6}},
    "run": {"duration": 20, "sample_interval": 0.1}})");
  const SimulationState pile = buildInitialPile(c);
  const Particles& t = pile.particles;
  ASSERT_GT(t.fixed, 20u);
  for (std::size_t i = 0; i < t.fixed; ++i) {
    EXPECT_NEAR(t.radius[i], 0.4, 1e-15);
    EXPECT_NEAR(std::hypot(t.x[i], t.y[i]), 3.6, 1e-9);
  }
  Simulation sim(c, pile);
  sim.run(sim.totalSteps());
  EXPECT_EQ(sim.failure(), "");
  EXPECT_GT(sim.removedCount(), 0u) << "fed at T = 0.2, the small plate overflows";
  for (std::size_t i = sim.particles().fixed; i < sim.particles().size(); ++i)
    EXPECT_GE(sim.particles().z[i], -c.scene.removal_depth - 1.0);
  const Series& series = sim.series();
  const auto& cols = series.columns();
  ASSERT_EQ(cols[2].name, "phi_top");
  ASSERT_EQ(cols[4].name, "theta");
  for (std::size_t k = 0; k < cols[2].values.size(); ++k) {
    EXPECT_LE(std::abs(cols[2].values[k]), std::numbers::pi);
    EXPECT_LE(std::abs(cols[4].values[k]), std::numbers::pi);
    EXPECT_LE(cols[1].values[k], 4.0);  // the top is above the plate
  }
}

// The 3D example is a valid spec with the paper's 3D parameters.
TEST(Sphere3D, PaperExampleParses) {
  std::ifstream in(std::string(SANDPILE_SOURCE_DIR) + "/api/examples/paper-3d-w30-T2.json");
  std::stringstream text;
  text << in.rdbuf();
  const SpecResult r = parseJobSpec(text.str());
  ASSERT_TRUE(r.ok()) << r.errors[0].path << ": " << r.errors[0].allowed;
  EXPECT_EQ(r.config.scene.dimension, 3);
  EXPECT_EQ(r.config.scene.contact.eta_t, 72.0);
  EXPECT_EQ(r.config.scene.feed.interval, 2.0);
  EXPECT_TRUE(r.config.observables.theta);
}

// A short fed 3D run gives α_φ and α_θ by the same analysis code as α in 2D.
TEST(Sphere3D, AnalysisGivesAlphaPhiAndAlphaTheta) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 8,
      "pile": {"settle_time": 5}, "feed": {"interval": 0.5, "height": 6}},
    "run": {"duration": 60, "sample_interval": 0.1},
    "analysis": {"spectrum": {"segment_length": 20}, "fit": {"f_lo": 0.05, "f_hi": 2}}})");
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  ASSERT_EQ(sim.failure(), "");
  const JobAnalysis a = analyseSeries(sim.series(), c);
  ASSERT_TRUE(a.alpha_phi.has_value());
  ASSERT_TRUE(a.alpha_theta.has_value());
  EXPECT_TRUE(std::isfinite(a.alpha_phi->value));
  EXPECT_TRUE(std::isfinite(a.alpha_theta->value));
  EXPECT_FALSE(a.alpha.has_value());
}

// The 3D contact stage gives the same bits in AVX, SSE2 and single lanes (as in 2D).
TEST(Sphere3D, LaneWidthsGiveIdenticalBits) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 10,
      "pile": {"settle_time": 0}, "effects": {"feeding": false}}})");
  Simulation sim(c, buildInitialPile(c));
  sim.run(300);  // some motion, some contact history
  test::expectLaneWidthsAgree(c, sim.state());
}

namespace {
// A small 3D cone left at rest (no feeding) or fed, with freezing; `freezing` sets the
// thresholds.
JobConfig freezingScene(bool feeding, const std::string& freezing, double duration) {
  return spec(R"({"scene": {"dimension": 3, "table_width": 8,
      "pile": {"settle_time": 10}, "feed": {"interval": 0.5, "height": 6},
      "effects": {"feeding": )" + std::string(feeding ? "true" : "false") +
              R"(, "freezing": true}, "freezing": )" + freezing + R"(},
    "run": {"duration": )" + std::to_string(duration) + R"(, "sample_interval": 0.1}})");
}
}  // namespace

// Freezing (paper §6): the initial pile at rest joins the fixed prefix after rest_time; a
// frozen particle never moves again and still holds up the pile; fed particles never freeze.
TEST(Freezing3D, RestingInitialPileFreezesAndNeverMoves) {
  const JobConfig c = freezingScene(false, R"({"speed": 0.05, "rest_time": 2})", 6);
  const SimulationState pile = buildInitialPile(c);
  const std::size_t rim = pile.particles.fixed, mobile = pile.particles.mobileCount();
  Simulation sim(c, pile);
  sim.run(static_cast<std::uint64_t>(1.9 / c.run.dt));  // before rest_time: nothing frozen
  EXPECT_EQ(sim.frozenCount(), 0u);
  sim.run(static_cast<std::uint64_t>(1.2 / c.run.dt));
  ASSERT_GT(sim.frozenCount(), 0u);
  const Particles& p = sim.particles();
  EXPECT_EQ(p.fixed, rim + sim.frozenCount());
  EXPECT_EQ(p.mobileCount() + sim.frozenCount(), mobile);
  std::map<std::uint64_t, std::array<double, 3>> where;
  for (std::size_t i = rim; i < p.fixed; ++i) {
    EXPECT_EQ(p.inv_mass[i], 0.0);
    EXPECT_EQ(p.vx[i], 0.0);
    where[p.id[i]] = {p.x[i], p.y[i], p.z[i]};
  }
  sim.run(sim.totalSteps() - sim.stepCount());
  EXPECT_EQ(sim.failure(), "");
  for (std::size_t i = rim; i < p.fixed; ++i) {
    const auto it = where.find(p.id[i]);
    if (it == where.end()) continue;  // frozen later
    EXPECT_EQ(it->second[0], p.x[i]);
    EXPECT_EQ(it->second[1], p.y[i]);
    EXPECT_EQ(it->second[2], p.z[i]);
  }
  EXPECT_GE(3 * sim.frozenCount(), mobile) << "much of a settled cone comes to rest";
  EXPECT_LE(where.size(), sim.frozenCount());
  // The neighbour list holds no pair of two fixed particles and the pairs stay sorted.
  const auto& pairs = sim.neighbours().pairs();
  for (std::size_t a = 0; a < pairs.size(); ++a) {
    EXPECT_FALSE(pairs[a].i < p.fixed && pairs[a].j < p.fixed);
    EXPECT_LT(pairs[a].i, pairs[a].j);
  }
}

TEST(Freezing3D, FedParticlesNeverFreeze) {
  const JobConfig c = freezingScene(true, R"({"speed": 0.05, "rest_time": 1})", 8);
  const SimulationState pile = buildInitialPile(c);
  const std::uint64_t pileIds = pile.particles.next_id;
  Simulation sim(c, pile);
  sim.run(sim.totalSteps());
  EXPECT_EQ(sim.failure(), "");
  EXPECT_GT(sim.fedCount(), 10u);
  EXPECT_GT(sim.frozenCount(), 0u);
  const Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.fixed; ++i) EXPECT_LT(p.id[i], pileIds);
}

TEST(Freezing3D, CheckpointResumeIsBitIdentical) {
  const JobConfig c = freezingScene(true, R"({"speed": 0.05, "rest_time": 1})", 3);
  const SimulationState pile = buildInitialPile(c);
  {
    Simulation sim(c, pile);
    sim.run(sim.totalSteps());
    ASSERT_GT(sim.frozenCount(), 0u);
  }
  test::expectResumeBitIdentical(c, pile, {1, 500, 1234, 2999});
}

// Freezing that never fires (rest_time beyond the run) leaves the bits of the scene without it.
TEST(Freezing3D, UnfiredFreezingChangesNoBits) {
  JobConfig on = freezingScene(true, R"({"speed": 0.05, "rest_time": 100})", 3);
  JobConfig off = on;
  off.scene.effects.freezing = false;
  const SimulationState pile = buildInitialPile(off);
  Simulation a(on, pile), b(off, pile);
  a.run(a.totalSteps());
  b.run(b.totalSteps());
  EXPECT_EQ(a.frozenCount(), 0u);
  EXPECT_EQ(a.stateHash(), b.stateHash());
}

TEST(Freezing3D, SpecValidation) {
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"effects": {"freezing": true}}})").ok()) << "3D only";
  const SpecResult bad = parseJobSpec(R"({"scene": {"dimension": 3, "effects": {"freezing": true},
      "freezing": {"speed": 0, "rest_time": -1}}})");
  EXPECT_FALSE(bad.ok());
  std::set<std::string> paths;
  for (const auto& e : bad.errors) paths.insert(e.path);
  EXPECT_TRUE(paths.count("scene.freezing.speed"));
  EXPECT_TRUE(paths.count("scene.freezing.rest_time"));
  const JobConfig c = spec(R"({"scene": {"dimension": 3}})");
  EXPECT_FALSE(c.scene.effects.freezing);
  EXPECT_EQ(c.scene.freezing.speed, 0.01);
  EXPECT_EQ(c.scene.freezing.rest_time, 20.0);
}

// Golden hash of a small fed 3D pile (pile building, contact loop, plate, rim, feeding,
// removal, observables). As the 2D one (determinism_test): it changes only when the 3D physics,
// the pile builder or the observables change on purpose; then update it and say why.
TEST(Sphere3D, GoldenHash) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 10,
      "pile": {"settle_time": 5}, "feed": {"interval": 0.5, "height": 6}},
    "run": {"duration": 10, "sample_interval": 0.1, "seed": 7}})");
  Simulation sim(c, buildInitialPile(c));
  EXPECT_GT(sim.state().particles.mobileCount(), 50u);
  sim.run(sim.totalSteps());
  EXPECT_EQ(sim.failure(), "");
  EXPECT_GT(sim.fedCount(), 10u);
  EXPECT_EQ(sim.stateHash(), 0xbed38b8cf0da9ad7ULL) << std::hex << "actual 0x" << sim.stateHash();
}
