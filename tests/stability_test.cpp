// Numerical stability (issue 7): the rolling disk's undamped tangential oscillation per
// integrator, the literal Θ-freeze hazard law running away against the clipped reading, and a
// kicked pile coming to rest and staying there for 1e6 steps. The rolling disk's full 1e4 time
// units are in stability_validation_test.cpp; docs/stability.md shows the curves.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "jobspec.h"
#include "sandpile/calibration.h"
#include "stability_checks.h"

using namespace sandpile;

namespace {
const IntegratorKind kIntegrators[] = {IntegratorKind::AdamsBashforth2, IntegratorKind::VelocityVerlet,
                                       IntegratorKind::SymplecticEuler, IntegratorKind::AdamsBashforth3};
}  // namespace

// 500 time units per integrator here; the validation suite runs 1e4.
TEST(Stability, RollingDiskOscillationStaysBounded) {
  for (IntegratorKind kind : kIntegrators) test::expectRollingDiskBounded(kind, 500);
}

// Physics notes §2: under the literal Θ-freeze rule a disk sliding at 1 on the floor gets a
// spring force k_t|v|dt = 2 in its first step against a cap of mu m g = 0.5, which then stays
// frozen after the slip reverses, so the disk accelerates backwards without bound; under the
// clipped reading it ends rolling at 2/3.
TEST(Stability, LiteralFreezeRunsAwayClippedEndsRolling) {
  for (IntegratorKind kind : kIntegrators) {
    SCOPED_TRACE(toString(kind));
    JobConfig literal = diskOnFloorConfig(kind, TangentialLaw::LiteralFreeze, 200);
    {  // The watchdog stops the runaway, on the kinetic energy.
      Simulation stopped(literal, diskOnFloor(literal, 1.0, 0.0));
      stopped.run(stopped.totalSteps());
      EXPECT_NE(stopped.failure().find("kinetic"), std::string::npos) << stopped.failure();
      EXPECT_LT(stopped.time(), 200.0);
    }
    literal.run.max_kinetic_energy = 1e12;  // watchdog off, to see where it goes
    Simulation runaway(literal, diskOnFloor(literal, 1.0, 0.0));
    const DiskTrace t = traceDisk(runaway, 10.0);
    ASSERT_TRUE(runaway.failure().empty()) << runaway.failure();
    ASSERT_EQ(t.vx.size(), 20u);
    std::printf("%s literal: vx(10) = %.4g, vx(100) = %.4g, vx(200) = %.4g\n", toString(kind),
                t.vx[0], t.vx[9], t.vx.back());
    EXPECT_LT(t.vx.back(), -100.0);
    for (std::size_t k = 1; k < t.vx.size(); ++k) EXPECT_LT(t.vx[k], t.vx[k - 1]);  // no end

    const JobConfig clipped = diskOnFloorConfig(kind, TangentialLaw::ClippedSpring, 200);
    Simulation rolls(clipped, diskOnFloor(clipped, 1.0, 0.0));
    rolls.run(rolls.totalSteps());
    EXPECT_NEAR(rolls.particles().vx[0], 2.0 / 3.0, 2e-3);
  }
}

// The hazard law is never a default, is named in the results' warnings, and has no dashpot.
TEST(Stability, LiteralFreezeIsAnOptInHazard) {
  EXPECT_EQ(JobConfig{}.scene.contact.tangential, TangentialLaw::ClippedSpring);
  EXPECT_EQ(parseJobSpec("{}").config.scene.contact.tangential, TangentialLaw::ClippedSpring);
  for (const std::string& w : stabilityWarnings(JobConfig{}))
    EXPECT_EQ(w.find("HAZARD"), std::string::npos) << w;
  const SpecResult r = parseJobSpec(R"({"scene": {"effects": {"friction": "literal_freeze"}}})");
  ASSERT_TRUE(r.ok());
  bool warned = false;
  for (const std::string& w : stabilityWarnings(r.config))
    warned |= w.find("literal_freeze is a HAZARD") != std::string::npos;
  EXPECT_TRUE(warned);
  const SpecResult damped = parseJobSpec(
      R"({"scene": {"contact": {"eta_t": 72}, "effects": {"friction": "literal_freeze"}}})");
  ASSERT_EQ(damped.errors.size(), 1u);
  EXPECT_EQ(damped.errors[0].path, "scene.contact.eta_t");
}

// A settled pile for 1e6 steps (~3 s: cheap enough for the default suite).
TEST(Stability, KickedPileFor1e6StepsComesToRestAndStays) { test::expectPileStable(1000000); }
