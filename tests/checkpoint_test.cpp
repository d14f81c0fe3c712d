// The checkpoint loader (sandpile/checkpoint.h), the one entry point for stored checkpoint
// bytes: a sealed checkpoint resumes bit-identically; flipped, truncated, extended, foreign
// or old-format bytes come back as an error, never as an exception or a crash. Deterministic:
// the byte positions are fixed, not random.
#include "sandpile/checkpoint.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "jobspec.h"
#include "small_job.h"
#include "sandpile/byte_stream.h"
#include "sandpile/initial_pile.h"

namespace sandpile {
namespace {

using test::smallJob;

struct Fixture {
  JobConfig config = smallJob();
  SimulationState pile = buildInitialPile(config);
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// The simulation at `step` and its sealed checkpoint.
std::pair<std::vector<std::uint8_t>, Series> checkpointAt(std::uint64_t step) {
  Simulation sim(fixture().config, fixture().pile);
  sim.run(step);
  return {sealCheckpoint(sim), sim.series()};
}

TEST(Checkpoint, SealedBytesResumeBitIdentically) {
  const Fixture& f = fixture();
  Simulation whole(f.config, f.pile);
  whole.run(whole.totalSteps());
  for (std::uint64_t step : {std::uint64_t{1}, std::uint64_t{1234}, whole.totalSteps()}) {
    auto [bytes, series] = checkpointAt(step);
    CheckpointLoad load = loadCheckpoint(f.config, bytes, series);
    ASSERT_TRUE(load.ok()) << load.error;
    EXPECT_TRUE(load.error.empty());
    Simulation& resumed = *load.simulation;
    EXPECT_EQ(resumed.stepCount(), step);
    EXPECT_EQ(sealCheckpoint(resumed), bytes);
    resumed.run(resumed.totalSteps() - resumed.stepCount());
    EXPECT_EQ(resumed.stateHash(), whole.stateHash()) << "resumed at step " << step;
    EXPECT_EQ(resumed.series().rows(), whole.series().rows());
  }
}

// The state only: a checkpoint late in the run is no bigger than one early in it beyond the
// particles fed meanwhile (the series, 60 rows here, is not in it).
TEST(Checkpoint, HoldsStateNotHistory) {
  const auto [early, earlySeries] = checkpointAt(100);
  const auto [late, lateSeries] = checkpointAt(2900);
  EXPECT_GT(lateSeries.rows(), 50u);
  const std::size_t seriesBytes = lateSeries.rows() * lateSeries.columns().size() * sizeof(double);
  EXPECT_LT(late.size(), early.size() + seriesBytes / 2) << "the series is in the checkpoint";
}

TEST(Checkpoint, FlippedBytesAreAnErrorNeverACrash) {
  const auto [bytes, series] = checkpointAt(1500);
  // Every byte of the 24-byte envelope header, then every 31st byte of the state, each with
  // one bit flipped (the bit cycling through 0..7).
  std::vector<std::size_t> positions;
  for (std::size_t i = 0; i < 24; ++i) positions.push_back(i);
  for (std::size_t i = 24; i < bytes.size(); i += 31) positions.push_back(i);
  ASSERT_GT(positions.size(), 100u);
  for (std::size_t i : positions) {
    std::vector<std::uint8_t> damaged = bytes;
    damaged[i] ^= static_cast<std::uint8_t>(1u << (i % 8));
    CheckpointLoad load;
    EXPECT_NO_THROW(load = loadCheckpoint(fixture().config, damaged, series)) << i;
    EXPECT_FALSE(load.ok()) << "a flip at byte " << i << " went unnoticed";
    EXPECT_FALSE(load.error.empty()) << i;
  }
}

TEST(Checkpoint, TruncatedOrExtendedBytesAreAnError) {
  const auto [bytes, series] = checkpointAt(1500);
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{23}, std::size_t{24},
                        std::size_t{25}, bytes.size() / 2, bytes.size() - 1}) {
    const std::vector<std::uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    const CheckpointLoad load = loadCheckpoint(fixture().config, cut, series);
    EXPECT_FALSE(load.ok()) << n << " bytes";
    EXPECT_FALSE(load.error.empty());
  }
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(loadCheckpoint(fixture().config, longer, series).ok());
}

// Bytes whose envelope is intact (a checksum recomputed over damaged state, as a fuzzer that
// knows the format writes them): the state parser itself must refuse them or load them,
// never throw or read out of bounds.
TEST(Checkpoint, DamagedStateUnderAValidChecksumIsAnErrorOrALoad) {
  const auto [bytes, series] = checkpointAt(1500);
  const std::size_t header = 24;
  int refused = 0;
  for (std::size_t i = header; i < bytes.size(); i += 37) {
    for (std::uint8_t value : {std::uint8_t{0xff}, std::uint8_t{0x00}, std::uint8_t{0x80}}) {
      std::vector<std::uint8_t> damaged = bytes;
      damaged[i] = value;
      const std::uint64_t sum = fnv1a(damaged.data() + header, damaged.size() - header);
      std::memcpy(damaged.data() + 16, &sum, 8);
      CheckpointLoad load;
      EXPECT_NO_THROW(load = loadCheckpoint(fixture().config, damaged, series)) << i;
      if (!load.ok()) ++refused;
    }
  }
  EXPECT_GT(refused, 0);
}

TEST(Checkpoint, AnotherJobsOrAMismatchedSeriesOrTheOldFormatIsAnError) {
  const auto [bytes, series] = checkpointAt(1500);
  JobConfig other = fixture().config;
  other.run.seed = 6;
  const CheckpointLoad foreign = loadCheckpoint(other, bytes, series);
  EXPECT_FALSE(foreign.ok());
  EXPECT_NE(foreign.error.find("different job configuration"), std::string::npos) << foreign.error;

  Series shorter = series;
  for (auto& c : shorter.columns()) c.values.pop_back();
  const CheckpointLoad mismatched = loadCheckpoint(fixture().config, bytes, shorter);
  EXPECT_FALSE(mismatched.ok());
  EXPECT_NE(mismatched.error.find("recorded series"), std::string::npos) << mismatched.error;
  EXPECT_FALSE(loadCheckpoint(fixture().config, bytes, Series{}).ok());

  // What Simulation::checkpoint() wrote before the envelope (magic "SPCK" first).
  Simulation sim(fixture().config, fixture().pile);
  sim.run(10);
  const CheckpointLoad old = loadCheckpoint(fixture().config, sim.checkpoint(), sim.series());
  EXPECT_FALSE(old.ok());
  EXPECT_NE(old.error.find("magic"), std::string::npos) << old.error;
}

}  // namespace
}  // namespace sandpile
