// Determinism: the same spec and seed give bit-identical results, also after a checkpoint
// and resume at any step.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "jobspec.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"
#include "engine_checks.h"

using namespace sandpile;

namespace {

JobConfig example(const std::string& name) {
  std::ifstream in(std::string(SANDPILE_SOURCE_DIR) + "/api/examples/" + name);
  std::stringstream text;
  text << in.rdbuf();
  SpecResult r = parseJobSpec(text.str());
  EXPECT_TRUE(r.ok());
  return r.config;
}

// The quick example shortened to 30 time units after its transient.
JobConfig shortQuick() {
  JobConfig c = example("quick-2d.json");
  c.run.transient = 5;
  c.run.duration = 25;
  return c;
}

}  // namespace

// Golden hash of the quick example's final state and series. It changes only when the
// physics, the pile builder or the observables change on purpose: then update it and say why
// in the commit.
TEST(Determinism, QuickExampleGoldenHash) {
  const JobConfig c = example("quick-2d.json");
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  // 0x3f6f1c4fec3d9cfe until issue 16 made k_l, k_r count the particles over the table only
  // (observables.k_lr_counts "table"): the state is the same, the k_l, k_r columns are not.
  // With "all" the run is bit for bit the old one (docs/model.md "What k_l and k_r count").
  EXPECT_EQ(sim.stateHash(), 0x513f4fb0ec0a7f63ULL) << std::hex << "actual 0x" << sim.stateHash();
}

TEST(Determinism, SameSpecSameBits) {
  const JobConfig c = shortQuick();
  Simulation a(c, buildInitialPile(c)), b(c, buildInitialPile(c));
  a.run(a.totalSteps());
  b.run(b.totalSteps());
  EXPECT_EQ(a.stateHash(), b.stateHash());
  EXPECT_GT(a.fedCount(), 0u);
}

// Checkpoint at several steps (including ones right at a feed, a removal check and a sample),
// resume from the bytes, and compare with the uninterrupted run bit for bit.
TEST(Determinism, CheckpointResumeIsBitIdentical) {
  const JobConfig c = shortQuick();
  test::expectResumeBitIdentical(c, buildInitialPile(c), {1, 4999, 5000, 12345, 20000, 29999});
}

TEST(Determinism, CheckpointRejectsOtherConfigAndDamage) {
  const JobConfig c = shortQuick();
  Simulation sim(c, buildInitialPile(c));
  sim.run(100);
  std::vector<std::uint8_t> bytes = sim.checkpoint();
  JobConfig other = c;
  other.scene.feed.interval = 7;
  EXPECT_THROW(Simulation::fromCheckpoint(other, bytes, sim.series()), std::runtime_error);
  Series longer = sim.series();  // the series must be the one recorded up to the checkpoint
  for (auto& column : longer.columns()) column.values.push_back(0.0);
  EXPECT_THROW(Simulation::fromCheckpoint(c, bytes, longer), std::runtime_error);
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW(Simulation::fromCheckpoint(c, bytes, sim.series()), std::runtime_error);
}

// The pile snapshot cache returns exactly what a fresh build gives.
TEST(Determinism, PileCacheRoundTrip) {
  JobConfig c = shortQuick();
  const std::string dir = ::testing::TempDir() + "/sandpile-pile-cache-test";
  std::filesystem::remove_all(dir);
  bool built = false;
  const PileCache cache(dir);
  const SimulationState a = cache.get(c, &built);
  EXPECT_TRUE(built);
  const SimulationState b = cache.get(c, &built);
  EXPECT_FALSE(built);
  Simulation sa(c, a), sb(c, b);
  sa.run(2000);
  sb.run(2000);
  EXPECT_EQ(sa.stateHash(), sb.stateHash());
  std::filesystem::remove_all(dir);
}

// The neighbour list is sorted and the contact candidates keep its order, so the results do
// not depend on the skin (which only changes which non-touching pairs are listed and when the
// list is rebuilt).
TEST(Determinism, SkinDoesNotChangeTheBits) {
  const JobConfig c = shortQuick();
  const SimulationState pile = buildInitialPile(c);
  Simulation a(c, pile);
  a.run(a.totalSteps());
  JobConfig other = c;
  other.run.skin = 0.35;
  Simulation b(other, pile);
  b.run(b.totalSteps());
  EXPECT_NE(a.neighbours().builds(), b.neighbours().builds());
  EXPECT_EQ(a.stateHash(), b.stateHash());
}
