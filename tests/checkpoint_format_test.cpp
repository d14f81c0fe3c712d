// Checkpoints of the current format written by an earlier build still load and continue
// bit-identically (issue 32: "checkpoints of the current format still load"). The golden
// files in tests/data/checkpoint-v5/ were written by the engine of c43eb26 (format 5) with
// make_golden.cpp beside them: per spec, the sealed checkpoint at the middle of the job's steps,
// the series sampled by then, the state hash there, and the state hash of that build's run
// carried on to its end without a checkpoint. The scenes hold what a refactoring of the state
// can break: sleepers (2D, 3D), frozen spheres, the feed pauses and the kinetic-energy profile.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "jobspec.h"
#include "sandpile/checkpoint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

const std::string kDir = std::string(SANDPILE_SOURCE_DIR) + "/tests/data/checkpoint-v5/";

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

Series readSeries(const std::string& path) {
  Series s;
  std::istringstream in(readFile(path));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string name, unit, count;
    std::getline(fields, name, '\t');
    std::getline(fields, unit, '\t');
    std::getline(fields, count, '\t');
    s.addColumn(name, unit);
    std::string value;
    while (std::getline(fields, value, '\t')) s.columns().back().values.push_back(std::strtod(value.c_str(), nullptr));
    EXPECT_EQ(s.columns().back().values.size(), std::stoul(count)) << name;
  }
  return s;
}

std::map<std::string, std::uint64_t> readExpected(const std::string& path) {
  std::map<std::string, std::uint64_t> out;
  std::istringstream in(readFile(path));
  std::string key, value;
  while (in >> key >> value) out[key] = std::stoull(value, nullptr, key.find("hash") != std::string::npos ? 16 : 10);
  return out;
}

class CheckpointFormat : public testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(CheckpointFormat, AGoldenCheckpointLoadsAndContinuesBitIdentically) {
  const std::string base = kDir + GetParam();
  const SpecResult spec = parseJobSpec(readFile(base + ".json"));
  ASSERT_TRUE(spec.ok()) << spec.errors[0].path << ": " << spec.errors[0].allowed;
  const std::string ckpt = readFile(base + ".ckpt");
  const std::vector<std::uint8_t> bytes(ckpt.begin(), ckpt.end());
  const auto expected = readExpected(base + ".expected");
  CheckpointLoad loaded = loadCheckpoint(spec.config, bytes, readSeries(base + ".series"));
  ASSERT_TRUE(loaded.ok()) << loaded.error;
  Simulation& resumed = *loaded.simulation;
  EXPECT_EQ(resumed.stepCount(), expected.at("step"));
  EXPECT_EQ(resumed.stateHash(), expected.at("hash_at_checkpoint"));
  // What it was written to hold is there: the sets it restores are not empty.
  const std::string name = GetParam();
  if (name.find("sleeping") != std::string::npos) EXPECT_GT(resumed.sleepingCount(), 0u);
  if (name.find("freezing") != std::string::npos) EXPECT_GT(resumed.frozenCount(), 0u);
  // The checkpoint of the loaded state is the golden bytes again (the envelope included).
  EXPECT_EQ(sealCheckpoint(resumed), bytes);
  resumed.run(resumed.totalSteps() - resumed.stepCount());
  EXPECT_EQ(resumed.stepCount(), expected.at("final_step"));
  EXPECT_EQ(resumed.stateHash(), expected.at("final_hash")) << "resumed from the golden checkpoint";
  // And today's build, uninterrupted, ends where that build did.
  Simulation fresh(spec.config, buildInitialPile(spec.config));
  fresh.run(fresh.totalSteps());
  EXPECT_EQ(fresh.stateHash(), expected.at("final_hash")) << "uninterrupted";
}

INSTANTIATE_TEST_SUITE_P(Format5, CheckpointFormat,
                         testing::Values("sleeping-2d", "sleeping-3d", "freezing-3d", "pauses-profile-2d"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });
