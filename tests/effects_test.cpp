// Effects as objects (issue 14): each effect runs at its own cadence, not at another's.
// Scenes are job-spec JSON, i.e. valid API payloads.
#include <gtest/gtest.h>

#include <string>

#include "jobspec.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

// A bare 2D scene: no table, no pile, no feeding, no observables; `more` adds scene fields,
// `run` run fields.
JobConfig bare2D(const std::string& more, const std::string& run) {
  const SpecResult r = parseJobSpec(R"({"scene": {"table": false, "initial_pile": false,
      "effects": {"feeding": false})" + more + R"(}, "run": {"duration": 1)" + run + R"(},
      "observables": {"x_top": false, "k_lr": false, "n_lr": false, "count": false,
                      "kinetic_energy": false}})");
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

SimulationState oneDisk(double y, double vx) {
  SimulationState s;
  const std::size_t i = s.particles.addDisk(0, y, 0.5, false);
  s.particles.vx[i] = vx;
  return s;
}

}  // namespace

// A disk already below -removal_depth is removed at the first removal pass, at step
// removal_interval / dt (250 for 0.25), not at the watchdog's 100.
TEST(Effects, RemovalRunsAtItsOwnCadence) {
  Simulation sim(bare2D(R"(, "removal_interval": 0.25)", ""), oneDisk(-1.5, 0.0));
  sim.run(249);
  EXPECT_EQ(sim.particleCount(), 1u);
  EXPECT_EQ(sim.removedCount(), 0u);
  sim.step();
  EXPECT_EQ(sim.particleCount(), 0u);
  EXPECT_EQ(sim.removedCount(), 1u);
  EXPECT_TRUE(sim.failure().empty());
}

// A disk at 100 d/sqrt(d/g) has 5000 m g d of kinetic energy, above the default 1000: the
// first watchdog check fails the run, at step watchdog_interval / dt (30 for 0.03), not at
// the removal's 0.1.
TEST(Effects, WatchdogRunsAtItsOwnCadence) {
  Simulation sim(bare2D("", R"(, "watchdog_interval": 0.03)"), oneDisk(10.0, 100.0));
  sim.run(29);
  EXPECT_TRUE(sim.failure().empty()) << sim.failure();
  sim.step();
  ASSERT_FALSE(sim.failure().empty());
  EXPECT_EQ(sim.stepCount(), 30u);
  EXPECT_NE(sim.failure().find("kinetic energy"), std::string::npos) << sim.failure();
  const std::uint64_t stopped = sim.stepCount();
  sim.run(10);  // a failed run does nothing
  EXPECT_EQ(sim.stepCount(), stopped);
}

// The cadences are validated: at least one step, with the field, value and range named.
TEST(Effects, CadenceBelowOneStepIsRefused) {
  for (const char* path : {"scene.removal_interval", "run.watchdog_interval",
                           "scene.freezing.check_interval"}) {
    SCOPED_TRACE(path);
    const std::string p = path;
    std::string spec;
    if (p == "scene.removal_interval") spec = R"({"scene": {"removal_interval": 1e-4}})";
    if (p == "run.watchdog_interval") spec = R"({"run": {"watchdog_interval": 1e-4}})";
    if (p == "scene.freezing.check_interval") spec = R"({"scene": {"freezing": {"check_interval": 1e-4}}})";
    const SpecResult r = parseJobSpec(spec);
    bool found = false;
    for (const FieldError& e : r.errors)
      if (e.path == p) {
        found = true;
        EXPECT_EQ(e.value, "1e-04");
        EXPECT_NE(e.allowed.find("run.dt"), std::string::npos) << e.allowed;
      }
    EXPECT_TRUE(found);
  }
}
