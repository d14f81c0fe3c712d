// The cost model (engine/include/sandpile/cost_model.h) against the real builders and a real
// run: the lattice count is buildInitialPile's exactly (settle_time 0), a settled pile keeps
// at least 80 % of it (settling only spills particles off the table's ends), the table is
// makeTable's, the fed count, steps and samples are what a short Simulation does; and the caps
// name their field, value and bound. The scenes are valid job specs.
#include "sandpile/cost_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "jobspec.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

namespace sandpile {
namespace {

JobConfig spec(const std::string& text) {
  const SpecResult r = parseJobSpec(text);
  EXPECT_TRUE(r.ok()) << text << ": " << (r.errors.empty() ? "" : r.errors[0].path + " " + r.errors[0].allowed);
  return r.config;
}

// Lattice sites of the pile, unsettled: settle_time 0 (the builder runs no step).
struct Scene {
  int dimension;
  double width, slope, spacing;
};

std::string sceneSpec(const Scene& s) {
  return R"({"scene": {"dimension": )" + std::to_string(s.dimension) +
         R"(, "table_width": )" + std::to_string(s.width) + R"(, "pile": {"slope": )" +
         std::to_string(s.slope) + R"(, "lattice_spacing": )" + std::to_string(s.spacing) +
         R"(, "settle_time": 0}}, "run": {"duration": 1}})";
}

TEST(CostModel, PileAndTableCountsAreTheBuildersExactly2DAnd3D) {
  const Scene scenes[] = {{2, 8, 0.5, 1.02},  {2, 20, 0.5, 1.02}, {2, 33.3, 1.3, 1.1},
                          {2, 80, 0.25, 1.0}, {2, 4, 2.0, 1.5},   {3, 8, 1.2, 1.02},
                          {3, 15, 0.6, 1.05}, {3, 30, 1.2, 1.02}, {3, 21.7, 2.0, 1.3}};
  for (const Scene& s : scenes) {
    const JobConfig c = spec(sceneSpec(s));
    SCOPED_TRACE(sceneSpec(s));
    const SimulationState built = buildInitialPile(c);
    EXPECT_EQ(initialPileSites(c), built.particles.mobileCount());
    EXPECT_EQ(tableParticles(c.scene), built.particles.fixed);
    const CostEstimate e = estimateCost(c);
    EXPECT_EQ(e.pile_particles + e.table_particles, static_cast<double>(built.particles.size()));
  }
}

TEST(CostModel, NoPileNoTableCountsNothing) {
  const JobConfig c = spec(R"({"scene": {"initial_pile": false, "table": false}, "run": {"duration": 1}})");
  EXPECT_EQ(initialPileSites(c), 0u);
  EXPECT_EQ(tableParticles(c.scene), 0u);
  EXPECT_EQ(estimateCost(c).settle_steps, 0);
}

// Settling removes only what spills off the table: at most 20 % of the lattice in these scenes.
TEST(CostModel, SettledPileKeepsMostOfTheLattice) {
  for (const char* text :
       {R"({"scene": {"table_width": 20, "pile": {"settle_time": 20}}, "run": {"duration": 1}})",
        R"({"scene": {"dimension": 3, "table_width": 10, "pile": {"settle_time": 5}}, "run": {"duration": 1}})"}) {
    SCOPED_TRACE(text);
    const JobConfig c = spec(text);
    const double sites = static_cast<double>(initialPileSites(c));
    const double settled = static_cast<double>(buildInitialPile(c).particles.mobileCount());
    EXPECT_LE(settled, sites);
    EXPECT_GE(settled, 0.8 * sites);
  }
}

// Feeding, steps and samples as a real run does them (transient 2, duration 10, T = 1.5,
// samples every 0.25 with dt 1e-3; the series has t, x_top, y_top, k_l, k_r, N_l, N_r,
// count and kinetic_energy).
TEST(CostModel, FedStepsAndSamplesMatchARun) {
  const JobConfig c = spec(R"({"scene": {"table_width": 8, "initial_pile": false, "feed": {"interval": 1.5}},
                               "run": {"duration": 10, "transient": 2, "sample_interval": 0.25},
                               "analysis": {"enabled": false}})");
  const CostEstimate e = estimateCost(c);
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  EXPECT_EQ(e.fed_particles, static_cast<double>(sim.fedCount()));
  EXPECT_EQ(e.fed_particles, 8);  // floor(12 / 1.5)
  EXPECT_EQ(e.run_steps, static_cast<double>(sim.totalSteps()));
  EXPECT_EQ(e.run_steps, 12000);
  EXPECT_EQ(e.channels, static_cast<double>(sim.series().columns().size()));
  EXPECT_EQ(e.samples, static_cast<double>(sim.series().columns().front().values.size()));
  EXPECT_EQ(e.samples, 40);
  // Particle-steps: the table's 8 disks for every step, and the fed ones on average half the
  // run (each is present from its drop on: sum over drops of (12000 - 1500 k) = 54000).
  EXPECT_EQ(e.particle_steps, 12000.0 * (8 + 4));
  EXPECT_NEAR(e.particle_steps, static_cast<double>(sim.particleSteps()), 0.25 * e.particle_steps);
  EXPECT_EQ(e.fft_samples, 0);
  EXPECT_EQ(e.analysis_bytes, 0);
}

// With removal, what lands beyond the heap the table carries rolls off: the estimate bounds
// the particles present without counting every drop (T = 0.25 on w = 8 for 100 time units:
// 400 drops, a few dozen stay), and is an upper bound of a real run's peak and work.
TEST(CostModel, RemovalBoundsTheFedParticlesThatStay) {
  const JobConfig c = spec(R"({"scene": {"table_width": 8, "pile": {"settle_time": 5}, "feed": {"interval": 0.25}},
                               "run": {"duration": 100}, "analysis": {"enabled": false}})");
  const CostEstimate e = estimateCost(c);
  EXPECT_EQ(e.fed_particles, 400);
  EXPECT_LT(e.fed_capacity, 100);
  Simulation sim(c, buildInitialPile(c));
  std::size_t peak = sim.particleCount();
  while (!sim.finished()) {
    sim.run(std::min<std::uint64_t>(500, sim.totalSteps() - sim.stepCount()));
    peak = std::max(peak, sim.particleCount());
  }
  EXPECT_GE(e.peak_particles, static_cast<double>(peak));
  EXPECT_LE(e.peak_particles, 3.0 * static_cast<double>(peak));
  const double runPart = e.particle_steps - e.settle_steps * (e.pile_particles + e.table_particles);
  EXPECT_GE(runPart, static_cast<double>(sim.particleSteps()));
  EXPECT_LE(runPart, 3.0 * static_cast<double>(sim.particleSteps()));
  // Without removal every drop stays.
  JobConfig kept = c;
  kept.scene.effects.removal = false;
  EXPECT_EQ(estimateCost(kept).peak_particles, e.pile_particles + e.table_particles + 400);
}

// The finding of issue 13: a 3D plate of diameter 2000 is about 1.3e9 spheres (the cone of
// radius 998.6 and height 1.2 x 998.6 over a 1.02 lattice), where w^2/6 + w said 6.7e5.
TEST(CostModel, ThreeDPlateOf2000IsAboutAConeOfSpheres) {
  const JobConfig c = spec(R"({"scene": {"dimension": 3, "table_width": 2000}, "run": {"duration": 1}})");
  const CostEstimate e = estimateCost(c);
  const double R = 1000 - 0.8 - 0.5 - 0.05, a = 1.02;
  const double cone = M_PI / 3 * R * R * (1.2 * R) / (a * a * a);
  EXPECT_NEAR(e.pile_particles, cone, 0.02 * cone);
  const auto errors = checkCaps(c, ResourceCaps{});
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors[0].path, "scene.table_width");
  EXPECT_NE(errors[0].value.find("2000 (3D)"), std::string::npos) << errors[0].value;
  EXPECT_NE(errors[0].allowed.find("--max-particles"), std::string::npos) << errors[0].allowed;
}

TEST(CostModel, CapsNameFieldValueAndBound) {
  const JobConfig paper = spec(R"({"run": {"duration": 1000}})");
  EXPECT_TRUE(checkCaps(paper, ResourceCaps{}).empty());
  const CostEstimate e = estimateCost(paper);

  ResourceCaps particles;
  particles.max_particles = e.peak_particles - 1;
  auto errors = checkCaps(paper, particles);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "scene.table_width");

  ResourceCaps work;
  work.max_particle_steps = e.particle_steps * 0.999;
  errors = checkCaps(paper, work);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "run.duration");
  EXPECT_NE(errors[0].allowed.find("--max-particle-steps"), std::string::npos);

  // A long finely sampled run: the series is the largest part of the memory.
  const JobConfig sampled = spec(R"({"run": {"duration": 1e6, "sample_interval": 0.001},
                                     "analysis": {"enabled": false}})");
  ResourceCaps memory;
  memory.max_memory_bytes = 1 << 30;
  errors = checkCaps(sampled, estimateCost(sampled), memory);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors.back().path, "run.sample_interval");
  EXPECT_NE(errors.back().allowed.find("--max-job-memory"), std::string::npos);
  // 1e9 samples x 9 channels (t, x_top, y_top, k_l, k_r, N_l, N_r, count, kinetic_energy) x 16 bytes.
  EXPECT_EQ(estimateCost(sampled).series_bytes, 16.0 * 1e9 * 9);
}

// Every estimate is finite at the extremes validate() allows.
TEST(CostModel, FiniteAtTheBounds) {
  for (const char* text :
       {R"({"scene": {"dimension": 3, "table_width": 2000, "pile": {"slope": 2, "lattice_spacing": 1}},
            "run": {"duration": 1e7, "transient": 1e7, "dt": 1e-6, "sample_interval": 1e-6},
            "analysis": {"spectrum": {"segment_length": 1000}, "fit": {"f_lo": 0.01, "f_hi": 1}}})",
        R"({"scene": {"table_width": 2000, "feed": {"interval": 1e-3}},
            "run": {"duration": 1e7, "dt": 1e-6, "sample_interval": 1e-6},
            "analysis": {"spectrum": {"segment_length": 1000}, "fit": {"f_lo": 0.01, "f_hi": 1}}})"}) {
    SCOPED_TRACE(text);
    const CostEstimate e = estimateCost(spec(text));
    for (double v : {e.peak_particles, e.particle_steps, e.samples, e.memory_bytes})
      EXPECT_TRUE(std::isfinite(v) && v > 0) << v;
    EXPECT_EQ(checkCaps(spec(text), ResourceCaps{}).size(), 3u);
  }
}

}  // namespace
}  // namespace sandpile
