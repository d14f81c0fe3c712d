// The model's readings as keywords (issue 29 item 4): each reading of the paper the engine
// makes has its alternative as a job-spec keyword, the default unchanged. Here each
// alternative against a closed form or brute force, and each default against the old bits
// (its fingerprint; the golden hashes are tests/determinism_test.cpp's and Sphere3D's):
//   the 2D Θ rule: scene.contact.tangential "sign_aware_freeze", "unclipped_spring";
//   u_t by AB2 like the positions: scene.contact.tangential "clipped_spring_ab2";
//   k_l, k_r: observables.k_lr_energy "translational";
//   the removal: scene.removal_depth;
//   the fed pile: scene.pile.feed_at_run_interval.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "engine_checks.h"
#include "jobspec.h"
#include "spec_support.h"
#include "sweep.h"
#include "sandpile/calibration.h"
#include "sandpile/contact_law.h"
#include "sandpile/contact_law_table.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/pile_preparation.h"
#include "sandpile/reference_cases.h"
#include "sandpile/simulation.h"

using namespace sandpile;
using json = nlohmann::json;

namespace {

JobConfig parsed(const std::string& spec) { return test::parsedSpec(spec); }
using test::errorAt;

}  // namespace

// Every new keyword's default is the reading the engine made before it existed, and a spec
// that names the default has the fingerprints of one that does not (old checkpoints and cached
// piles stay valid).
TEST(ModelReadings, DefaultsAreTheOldReadings) {
  const JobConfig c;
  EXPECT_EQ(c.scene.contact.tangential, TangentialLaw::ClippedSpring);
  EXPECT_EQ(c.observables.k_lr_energy, KlrEnergy::Total);
  EXPECT_EQ(c.observables.k_lr_counts, KlrCounts::Table);
  EXPECT_EQ(c.scene.removal_depth, 1.0);
  EXPECT_FALSE(c.scene.pile.feed_at_run_interval);
  EXPECT_EQ(preparationFeedInterval(c.scene), 2.0);
  const JobConfig plain = parsed("{}");
  const JobConfig named = parsed(R"({"scene": {"contact": {"tangential": "clipped_spring"},
      "removal_depth": 1, "pile": {"feed_at_run_interval": false}},
    "observables": {"k_lr_energy": "total"}})");
  EXPECT_EQ(runFingerprint(named), runFingerprint(plain));
  EXPECT_EQ(pileFingerprint(named), pileFingerprint(plain));
  const JobConfig fedPlain = parsed(R"({"scene": {"pile": {"preparation": "fed"}}})");
  const JobConfig fedNamed = parsed(R"({"scene": {"pile": {"preparation": "fed", "feed_at_run_interval": false}}})");
  EXPECT_EQ(pileFingerprint(fedNamed), pileFingerprint(fedPlain));
  EXPECT_EQ(runFingerprint(fedNamed), runFingerprint(fedPlain));
  // The canonical spec writes the new fields at their defaults and reads back the same run.
  const json canonical = toJson(plain);
  EXPECT_EQ(canonical["observables"]["k_lr_energy"], "total");
  EXPECT_EQ(canonical["scene"]["pile"]["feed_at_run_interval"], false);
  EXPECT_EQ(runFingerprint(jobSpecFromJson(canonical).config), runFingerprint(plain));
}

// sign_aware_freeze on one contact, |F_n| = 1, μ = 0.5 (cap 0.5), k_t = 2e3, slip v = 1: the
// first step stores u_t = -v dt (F_t = -2, four times the cap, as the literal reading), then u_t
// stays frozen while the slip goes on. The slip reversed, the literal reading stays frozen at
// -2 forever; the sign-aware one unwinds at once (u_t = 0 after one step, F_t = 0), then
// integrates again and overshoots on the other side (+2), where it freezes.
TEST(ModelReadings, SignAwareFreezeOvershootsThenUnwinds) {
  const double k_t = 2e3, mu = 0.5, dt = 1e-3, fn = -1.0;
  const SignAwareFreezeSpring sign{k_t, mu, dt};
  const LiteralFreezeSpring literal{k_t, mu, dt};
  ContactGeometry g{0.0, 1.0, 1e-4, 0.0, 1.0, 0.0};
  double us = 0, ul = 0, fs = 0, fl = 0;
  for (int s = 0; s < 50; ++s) {
    fs = sign.force(g, fn, us);
    fl = literal.force(g, fn, ul);
    ASSERT_EQ(fs, -k_t * dt) << "step " << s;
    ASSERT_EQ(fl, -k_t * dt) << "step " << s;
  }
  g.vt = -1.0;
  fs = sign.force(g, fn, us);
  fl = literal.force(g, fn, ul);
  EXPECT_EQ(fs, 0.0);
  EXPECT_EQ(fl, -k_t * dt);
  for (int s = 0; s < 50; ++s) {
    fs = sign.force(g, fn, us);
    fl = literal.force(g, fn, ul);
    ASSERT_EQ(fs, k_t * dt) << "step " << s;
    ASSERT_EQ(fl, -k_t * dt) << "step " << s;
  }
  // A slow reversal unwinds by |v_t| dt per step, below the cap or not: 0.1 unwinds 2e-3 in 20.
  us = -2e-3;
  g.vt = -0.1;
  for (int s = 1; s <= 20; ++s) {
    sign.force(g, fn, us);
    ASSERT_NEAR(us, -2e-3 + s * 1e-4, 1e-15) << "step " << s;
  }
}

// unclipped_spring is a linear spring: u_t = -v_t t exactly, F_t = k_t u_t whatever F_n (here
// 400 times the Coulomb cap after 100 steps), and the force follows the slip back.
TEST(ModelReadings, UnclippedSpringHasNoCoulombLimit) {
  const double k_t = 2e3, dt = 1e-3;
  const UnclippedSpring spring{k_t, dt};
  ContactGeometry g{0.0, 1.0, 1e-4, 0.0, 1.0, 0.0};
  double u = 0, f = 0;
  for (int s = 1; s <= 100; ++s) {
    f = spring.force(g, -1.0, u);
    ASSERT_NEAR(u, -s * dt, 1e-15);
  }
  EXPECT_NEAR(f, -k_t * 100 * dt, 1e-9);  // -200 against a cap of 0.5
  g.vt = -1.0;
  for (int s = 0; s < 100; ++s) f = spring.force(g, 0.0, u);
  EXPECT_NEAR(u, 0.0, 1e-15);
  EXPECT_NEAR(f, 0.0, 1e-9);
}

// A disk d = 1 sliding at 1 on the floor without spin ends rolling at 2/3 under either new
// reading, as under the clipped one: the contact force acts at the contact point, so the
// angular momentum about it, m v r + I ω = 3/2 m r v at rolling, is what the sliding start had
// (m r v0), to O(X/d); the literal reading instead runs away (stability_test.cpp). Under AB2 the
// sticking spring's oscillation decays (its forward-Euler history, docs/model.md).
TEST(ModelReadings, SlidingDiskEndsRollingAtTwoThirds) {
  for (TangentialLaw law : {TangentialLaw::SignAwareFreeze, TangentialLaw::UnclippedSpring,
                            TangentialLaw::ClippedSpring}) {
    SCOPED_TRACE(toString(law));
    const JobConfig c = diskOnFloorConfig(IntegratorKind::AdamsBashforth2, law, 20);
    ASSERT_TRUE(validate(c).empty());
    Simulation sim(c, diskOnFloor(c, 1.0, 0.0));
    sim.run(sim.totalSteps());
    ASSERT_TRUE(sim.failure().empty()) << sim.failure();
    const Particles& p = sim.particles();
    EXPECT_NEAR(p.vx[0], 2.0 / 3.0, 2e-3);
    EXPECT_NEAR(p.vx[0] + p.radius[0] * p.omega[0], 0.0, 1e-3);  // rolling: no slip
  }
}

// The new laws are 2D laws without a dashpot, named by keyword, in the run and pile
// fingerprints with codes of their own.
TEST(ModelReadings, ThetaRuleKeywordsAreTheirOwnLaws) {
  const JobConfig clipped = parsed("{}");
  const JobConfig sign = parsed(R"({"scene": {"contact": {"tangential": "sign_aware_freeze"}}})");
  const JobConfig none = parsed(R"({"scene": {"contact": {"tangential": "unclipped_spring"}}})");
  EXPECT_EQ(sign.scene.contact.tangential, TangentialLaw::SignAwareFreeze);
  EXPECT_EQ(none.scene.contact.tangential, TangentialLaw::UnclippedSpring);
  EXPECT_NE(runFingerprint(sign), runFingerprint(clipped));
  EXPECT_NE(runFingerprint(none), runFingerprint(clipped));
  EXPECT_NE(runFingerprint(none), runFingerprint(sign));
  EXPECT_NE(pileFingerprint(sign), pileFingerprint(clipped));
  EXPECT_FALSE(lawInfo(TangentialLaw::SignAwareFreeze).hazard);
  for (const char* name : {"sign_aware_freeze", "unclipped_spring"}) {
    SCOPED_TRACE(name);
    const SpecResult damped = parseJobSpec(std::string(R"({"scene": {"contact": {"eta_t": 5, "tangential": ")") +
                                           name + R"("}}})");
    ASSERT_NE(errorAt(damped, "scene.contact.eta_t"), nullptr);
    const SpecResult in3D = parseJobSpec(std::string(R"({"scene": {"dimension": 3, "contact": {"tangential": ")") +
                                         name + R"("}}})");
    ASSERT_NE(errorAt(in3D, "scene.contact.tangential"), nullptr);
  }
}

namespace {

JobConfig klrScene(const char* energy) {
  return parsed(std::string(R"({"scene": {"table_width": 8,
        "feed": {"interval": 0.4, "height": 3, "position": "uniform"}, "pile": {"settle_time": 2}},
      "run": {"duration": 10, "transient": 0, "sample_interval": 0.05, "seed": 3},
      "observables": {"k_lr_energy": ")") + energy + R"("}, "analysis": {"enabled": false}})");
}

// k_l, k_r by brute force over the particles over the table (k_lr_counts "table").
std::pair<double, double> sides(const Particles& p, double half, bool rotation) {
  double kl = 0, kr = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    if (std::abs(p.x[i]) > half) continue;
    double k = 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
    if (rotation) k += 0.25 * p.mass[i] * p.radius[i] * p.radius[i] * p.omega[i] * p.omega[i];
    if (p.x[i] < -1.0) kl += k;
    else if (p.x[i] > 1.0) kr += k;
  }
  return {kl, kr};
}

}  // namespace

// k_lr_energy "translational" is, at every sample, the sum of m v²/2 over the grains k_l and k_r
// count; "total" adds I ω²/2 (I = m r²/2); the choice changes the columns, never the run, and
// is in the run fingerprint only when not the default.
TEST(ModelReadings, TranslationalKlrIsTheSumOfHalfMvSquared) {
  const JobConfig trans = klrScene("translational"), total = klrScene("total");
  const SimulationState start = buildInitialPile(trans);
  Simulation a(trans, start), b(total, start);
  auto last = [](const Simulation& s, const char* c) { return s.series().find(c)->values.back(); };
  int samples = 0, differ = 0;
  while (!a.finished()) {
    const std::size_t rows = a.series().rows();
    a.step();
    b.step();
    if (a.series().rows() == rows) continue;
    ++samples;
    const auto [tl, tr] = sides(a.particles(), 4.0, false);
    const auto [kl, kr] = sides(b.particles(), 4.0, true);
    EXPECT_NEAR(last(a, "k_l"), tl, 1e-12 * tl) << "t = " << a.time();
    EXPECT_NEAR(last(a, "k_r"), tr, 1e-12 * tr) << "t = " << a.time();
    EXPECT_NEAR(last(b, "k_l"), kl, 1e-12 * kl) << "t = " << b.time();
    EXPECT_NEAR(last(b, "k_r"), kr, 1e-12 * kr) << "t = " << b.time();
    EXPECT_LE(last(a, "k_l"), last(b, "k_l"));
    differ += last(b, "k_l") - last(a, "k_l") > 1e-6 * last(b, "k_l");
  }
  EXPECT_EQ(samples, 200);
  EXPECT_GT(differ, 20);  // the grains spin
  EXPECT_EQ(a.particles().x, b.particles().x);
  EXPECT_EQ(a.series().find("x_top")->values, b.series().find("x_top")->values);
  EXPECT_NE(runFingerprint(trans), runFingerprint(total));
  EXPECT_EQ(pileFingerprint(trans), pileFingerprint(total));
  JobConfig off = trans, offTotal = total;
  off.observables.k_lr = offTotal.observables.k_lr = false;
  EXPECT_EQ(runFingerprint(off), runFingerprint(offTotal));  // no k_l, k_r: nothing differs
  const SpecResult bad = parseJobSpec(R"({"observables": {"k_lr_energy": "spin"}})");
  const FieldError* e = errorAt(bad, "observables.k_lr_energy");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->value, "\"spin\"");
  EXPECT_NE(e->allowed.find("\"total\", \"translational\""), std::string::npos) << e->allowed;
}

// scene.removal_depth D removes exactly the particles whose centre is below y = -D at the
// first removal pass, whatever else they do; a depth of 0 or below is refused with the field,
// the value and the range.
TEST(ModelReadings, RemovalDepthRemovesExactlyTheGrainsBelow) {
  const JobConfig c = parsed(R"({"scene": {"table": false, "initial_pile": false, "removal_depth": 2.5,
      "effects": {"feeding": false, "gravity": false}},
    "run": {"duration": 0.2},
    "observables": {"x_top": false, "k_lr": false, "n_lr": false, "count": false, "kinetic_energy": false}})");
  const std::vector<double> heights = {0.0, -2.4, -2.499, -2.501, -3.0, -10.0, 5.0};
  SimulationState s;
  for (std::size_t k = 0; k < heights.size(); ++k) s.particles.addDisk(2.0 * k, heights[k], 0.45, false);
  Simulation sim(c, std::move(s));
  sim.run(sim.totalSteps());
  ASSERT_TRUE(sim.failure().empty()) << sim.failure();
  std::vector<double> kept;
  for (std::size_t i = 0; i < sim.particles().size(); ++i) kept.push_back(sim.particles().y[i]);
  EXPECT_EQ(kept, (std::vector<double>{0.0, -2.4, -2.499, 5.0}));
  EXPECT_EQ(sim.removedCount(), 3u);
  for (const char* depth : {"0", "-1"}) {
    const SpecResult r = parseJobSpec(std::string(R"({"scene": {"removal_depth": )") + depth + "}}");
    const FieldError* e = errorAt(r, "scene.removal_depth");
    ASSERT_NE(e, nullptr) << depth;
    EXPECT_FALSE(e->allowed.empty());
  }
}

// scene.pile.feed_at_run_interval: the preparation drops every scene.feed.interval, so its
// pile is the pile of feed_interval = T (one key), the preparation's own feeding runs at T,
// and the drift window must hold one of its drops.
TEST(ModelReadings, PileFedAtTheRunsOwnInterval) {
  const JobConfig own = parsed(R"({"scene": {"feed": {"interval": 5}, "pile": {"preparation": "fed",
      "feed_at_run_interval": true}}})");
  const JobConfig same = parsed(R"({"scene": {"feed": {"interval": 5}, "pile": {"preparation": "fed",
      "feed_interval": 5}}})");
  const JobConfig usual = parsed(R"({"scene": {"feed": {"interval": 5}, "pile": {"preparation": "fed"}}})");
  EXPECT_EQ(preparationFeedInterval(own.scene), 5.0);
  EXPECT_EQ(preparationFeedingConfig(own).scene.feed.interval, 5.0);
  EXPECT_EQ(preparationFeedingConfig(usual).scene.feed.interval, 2.0);
  EXPECT_EQ(pileFingerprint(own), pileFingerprint(same));
  EXPECT_NE(pileFingerprint(own), pileFingerprint(usual));
  // Another T, another pile; without the flag the run's T is not in the pile's key.
  JobConfig own80 = own, usual80 = usual;
  own80.scene.feed.interval = usual80.scene.feed.interval = 80;
  EXPECT_NE(pileFingerprint(own80), pileFingerprint(own));
  EXPECT_EQ(pileFingerprint(usual80), pileFingerprint(usual));
  const SpecResult r = parseJobSpec(R"({"scene": {"feed": {"interval": 80}, "pile": {"preparation": "fed",
      "feed_at_run_interval": true, "drift_window": 50}}})");
  const FieldError* e = errorAt(r, "scene.pile.drift_window");
  ASSERT_NE(e, nullptr);
  EXPECT_NE(e->allowed.find("scene.feed.interval"), std::string::npos) << e->allowed;
}

// clipped_spring_ab2 integrates u_t like the positions: on a known slip v_t(t) = cos t (no
// cap reached) its u_t at t = 1 is -sin 1 to second order (the error falls by 4 when dt halves),
// where the default's forward-Euler history, which the force of step n sees as u_{n+1}, is first
// order (by 2).
TEST(ModelReadings, AB2HistoryIsSecondOrder) {
  auto error = [](bool ab2, int steps) {
    const double h = 1.0 / steps, k_t = 2e3, mu = 0.5;
    const ClippedCoulombSpringAB2 history{k_t, mu, h};
    const ClippedCoulombSpring euler{k_t, mu, h};
    ContactGeometry g{0.0, 1.0, 1e-4, 0.0, 0.0, 0.0};
    double u = 0;
    for (int n = 0; n < steps; ++n) {
      g.vt = std::cos(n * h);
      g.vt_prev = std::cos((n - 1) * h);
      if (ab2) history.force(g, -1e9, u);  // the stored u is u_{n+1}
      else euler.force(g, -1e9, u);
    }
    return std::abs(u + std::sin(1.0));
  };
  const double ab2Ratio = error(true, 500) / error(true, 1000);
  const double eulerRatio = error(false, 500) / error(false, 1000);
  EXPECT_NEAR(ab2Ratio, 4.0, 0.1);
  EXPECT_NEAR(eulerRatio, 2.0, 0.05);
  EXPECT_LT(error(true, 1000), 1e-6);
  // The force of a step is that step's spring, clipped to its cap: a slide at 1 holds the cap.
  const ClippedCoulombSpringAB2 law{2e3, 0.5, 1e-3};
  ContactGeometry g{0.0, 1.0, 1e-4, 0.0, 1.0, 0.0};
  g.vt_prev = 1.0;
  double u = 0;
  EXPECT_EQ(law.force(g, -1.0, u), 0.0);  // a new contact: no force in its first step
  EXPECT_NEAR(u, -1e-3, 1e-15);
  for (int n = 0; n < 10; ++n) EXPECT_NEAR(law.force(g, -1.0, u), -0.5, 1e-12);
}

// Under AB2 with the AB2 history a disk rolling on the floor with a small slip keeps an
// undamped tangential oscillation that grows: the physics notes' reference computation (§3,
// e^{0.009 t}) and the linear analysis' rate for k/m = 3 k_t (d = 1, I = m r²/2), where the
// default's forward-Euler history damps it (-1.5 per time unit). The dt guard cannot refuse a
// mode unstable at every dt: the results warn, and another integrator is refused.
TEST(ModelReadings, AB2HistoryGrowsTheRollingDisksSlip) {
  JobConfig c = diskOnFloorConfig(IntegratorKind::AdamsBashforth2, TangentialLaw::ClippedSpringAB2, 100);
  ASSERT_TRUE(validate(c).empty());
  const double slip = 0.005;
  Simulation sim(c, diskOnFloor(c, 1.0, -2.0 * (1.0 - slip)));
  const DiskTrace trace = traceDisk(sim, 10.0);
  ASSERT_TRUE(sim.failure().empty()) << sim.failure();
  ASSERT_EQ(trace.slip.size(), 10u);
  const double measured = std::log(trace.slip.back() / trace.slip.front()) / (trace.t.back() - trace.t.front());
  const double predicted = std::log(tangentialAmplification(IntegratorKind::AdamsBashforth2, 1e-3, 3 * 2e3, 0.0, true)) / 1e-3;
  std::printf("AB2 history: slip amplitude %.4g -> %.4g, rate %.4g per time unit (linear analysis %.4g)\n",
              trace.slip.front(), trace.slip.back(), measured, predicted);
  EXPECT_NEAR(predicted, 0.009, 0.001);
  EXPECT_NEAR(measured, predicted, 0.2 * predicted);
  EXPECT_LT(std::log(tangentialAmplification(IntegratorKind::AdamsBashforth2, 1e-3, 3 * 2e3, 0.0)) / 1e-3, -1.0);
  bool warned = false;
  for (const std::string& w : stabilityWarnings(c)) warned |= w.find("unstable under ab2 at every dt") != std::string::npos;
  EXPECT_TRUE(warned);
  c.run.integrator = IntegratorKind::VelocityVerlet;
  const std::vector<FieldError> refused = validate(c);
  ASSERT_FALSE(refused.empty());
  EXPECT_EQ(refused[0].path, "scene.contact.tangential");
  EXPECT_EQ(refused[0].value, "clipped_spring_ab2");
  EXPECT_NE(refused[0].allowed.find("run.integrator ab2"), std::string::npos) << refused[0].allowed;
  const JobConfig spec = parsed(R"({"scene": {"contact": {"tangential": "clipped_spring_ab2"}}})");
  EXPECT_NE(runFingerprint(spec), runFingerprint(parsed("{}")));
}

// The model-sensitivity parts (docs/reproduction/parts/ms-*.json, written by
// scripts/model-sensitivity-parts.py): every one plans, every child is a valid job, and the
// Fig. a3D parts the paper's way run AB2 with the unbounded shear below half the pair's limit
// (no stability warning).
TEST(ModelReadings, SensitivityPartsPlan) {
  int parts = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(SANDPILE_SOURCE_DIR) + "/docs/reproduction/parts")) {
    const std::string name = entry.path().stem().string();
    if (name.rfind("ms-", 0) != 0) continue;
    SCOPED_TRACE(name);
    ++parts;
    std::ifstream in(entry.path());
    const json part = json::parse(in);
    const SweepPlanResult r = planSweep(part.at("sweep"));
    ASSERT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + " " + r.errors[0].value + ": " + r.errors[0].allowed);
    ASSERT_FALSE(r.plan.children.empty());
    for (const SweepChild& c : r.plan.children) EXPECT_TRUE(validate(c.config).empty());
    if (name.rfind("ms-a3d-paper-", 0) == 0) {
      EXPECT_EQ(r.plan.children.size(), 12u);
      for (const SweepChild& c : r.plan.children) {
        EXPECT_EQ(c.config.scene.contact.tangential, TangentialLaw::ProjectedSpringDashpotUnbounded);
        EXPECT_EQ(c.config.run.integrator, IntegratorKind::AdamsBashforth2);
        for (const std::string& w : stabilityWarnings(c.config)) EXPECT_EQ(w.find("stability limit"), std::string::npos) << w;
      }
    }
  }
  EXPECT_EQ(parts, 26);  // 23 readings at their points (theta and uthist one part where neither ran) and 3 of Fig. a3D
}

// Item 5's fed pile in 3D: the survey over the plate. Columns of spheres of diameter 1 stacked
// on the plate along +x, the column at rho = b + 1/2 holding 20 - b spheres (w = 40: 20 annuli,
// the fit over 5 <= rho <= 15): its top is 20 - b, so the slope is 1, and every sphere is in
// the pile (each touches the plate or the one below).
TEST(ModelReadings, Fed3DSurveyIsTheSlopeAgainstTheAxisDistance) {
  JobConfig c = paperDefaults(3);
  c.scene.table_width = 40;
  c.scene.initial_pile = false;
  c.scene.effects.feeding = false;
  c.scene.effects.gravity = false;
  c.run.duration = 1;
  SimulationState s;
  s.particles.dimension = 3;
  std::size_t n = 0;
  for (int b = 0; b < 20; ++b)
    for (int k = 0; k < 20 - b; ++k, ++n) s.particles.addSphere(b + 0.5, 0.0, 0.5 - 1e-4 + k * (1.0 - 1e-4), 0.5, false);
  Simulation sim(c, std::move(s));
  sim.step();
  const PileSurvey survey = surveyPile(sim);
  EXPECT_EQ(survey.count, static_cast<double>(n));
  EXPECT_NEAR(survey.slope, 1.0 - 1e-4, 1e-6);
}

// A small 3D fed preparation converges (loose tolerances, short windows), its drops the
// preparation's, and the job's spec with "fed" in 3D is no longer refused.
TEST(ModelReadings, Fed3DPreparationConverges) {
  const JobConfig c = parsed(R"({"scene": {"dimension": 3, "table_width": 8, "feed": {"height": 6},
      "pile": {"preparation": "fed", "settle_time": 5, "feed_interval": 1, "drift_window": 10,
               "drift_windows": 1, "count_tolerance": 1, "slope_tolerance": 10, "feed_max_time": 40}},
    "run": {"duration": 1}})");
  const PreparedPile pile = preparePile(c);
  ASSERT_TRUE(pile.record.has_value());
  const PilePreparationRecord& r = *pile.record;
  EXPECT_EQ(r.windows.size(), 2u);  // one quiet pair: the first two windows
  EXPECT_DOUBLE_EQ(r.converged_at, 20.0);
  EXPECT_EQ(r.fed, 20u);
  EXPECT_GT(r.lattice.count, 10.0);
  EXPECT_GT(r.prepared.count, r.lattice.count - static_cast<double>(r.removed));
  EXPECT_EQ(pile.state.particles.dimension, 3);
  EXPECT_TRUE(std::isfinite(r.prepared.slope));
}

// Every new 2D law, and k_l, k_r translational, in a fed scene with drops, removal and samples:
// a run resumed from a checkpoint at any of these steps is the uninterrupted run, bit for bit
// (the AB2 history's previous slip comes from the integrator's checkpointed velocities).
TEST(ModelReadings, NewReadingsResumeBitIdentically) {
  for (const char* law : {"clipped_spring_ab2", "sign_aware_freeze", "unclipped_spring"}) {
    SCOPED_TRACE(law);
    const JobConfig c = parsed(std::string(R"({"scene": {"table_width": 8, "contact": {"tangential": ")") + law +
                               R"("}, "feed": {"interval": 0.5, "height": 3}, "pile": {"settle_time": 2}},
        "run": {"duration": 6, "sample_interval": 0.05, "seed": 5},
        "observables": {"k_lr_energy": "translational"}, "analysis": {"enabled": false}})");
    test::expectResumeBitIdentical(c, buildInitialPile(c), {1, 499, 500, 2345, 5999});
  }
}

// Two disks 0.005 apart (closer than the candidates' margin, not touching) sliding past each
// other feel no force under any 2D law: a candidate out of contact contributes exact zeros
// (unclipped_spring, which has no cap, is masked by the kernel; without it this pair would be
// pushed by -k_t v_t dt, and a run would depend on when the candidates were selected).
TEST(ModelReadings, CandidatesOutOfContactFeelNoForce) {
  for (const TangentialLawInfo& row : tangentialLaws()) {
    if (!row.in_2d) continue;
    SCOPED_TRACE(row.name);
    JobConfig c;
    c.scene.table = false;
    c.scene.initial_pile = false;
    c.scene.effects.feeding = c.scene.effects.gravity = c.scene.effects.removal = false;
    c.scene.contact.tangential = row.law;
    c.scene.contact.eta_t = row.eta_t == EtaTUse::Positive ? 5.0 : 0.0;
    c.run.duration = 0.01;
    c.observables = Observables{false, false, false, false, false};
    SimulationState s;
    const std::size_t a = s.particles.addDisk(0, 0, 0.5, false), b = s.particles.addDisk(1.005, 0, 0.5, false);
    s.particles.vy[a] = 1.0;
    s.particles.vy[b] = -1.0;
    Simulation sim(c, std::move(s));
    sim.run(5);
    EXPECT_EQ(sim.particles().vy[0], 1.0);
    EXPECT_EQ(sim.particles().vy[1], -1.0);
    EXPECT_EQ(sim.particles().vx[0], 0.0);
    EXPECT_EQ(sim.particles().omega[0], 0.0);
  }
}
