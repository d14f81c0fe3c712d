// sandpile-run as a user calls it: a valid spec writes series.csv, results.json and the
// analysis files, an invalid one exits 2 naming the field, the value and the allowed range.
#include <gtest/gtest.h>

#include "test_support.h"
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct CliRun {
  int status;
  std::string output;
};

CliRun runCli(const std::string& args) {
  CliRun r{0, ""};
  r.status = sandpile::test::runCommand(std::string(SANDPILE_BIN_DIR) + "/sandpile-run " + args,
                                        &r.output);
  return r;
}

std::vector<std::string> csvLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string tempDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/sandpile-cli-" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

TEST(Cli, InvalidSpecNamesFieldValueAndRange) {
  const std::string dir = tempDir("invalid");
  std::ofstream(dir + "/bad.json") << R"({"scene": {"contact": {"k_n": -5}}, "run": {"dt": "fast"}})";
  const CliRun r = runCli(dir + "/bad.json --out " + dir + "/out");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("scene.contact.k_n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("-5"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run.dt"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/results.json"));
}

TEST(Cli, ShortRunWritesSeriesAndResults) {
  const std::string dir = tempDir("short");
  // Segments of 2.5 (25 samples, 4 of them): frequencies 0.4 k, k = 1..12; the fit range
  // (0.4, 5) holds k = 2..12.
  std::ofstream(dir + "/spec.json") << R"({"scene": {"table_width": 10, "feed": {"interval": 2},
      "pile": {"settle_time": 20}}, "run": {"duration": 10, "transient": 2},
      "analysis": {"spectrum": {"segment_length": 2.5}, "fit": {"f_lo": 0.4, "f_hi": 5}}})";
  const CliRun r = runCli(dir + "/spec.json --out " + dir + "/out --quiet --pile-cache " + dir + "/piles");
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream res(dir + "/out/results.json");
  const auto j = nlohmann::json::parse(res);
  for (const char* key : {"particles", "removed", "wall_seconds", "particle_steps_per_second"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"restitution_table", "restitution_pair", "contact_time", "dt_stable"})
    EXPECT_TRUE(j["contact"].contains(key)) << key;
  std::ifstream csv(dir + "/out/series.csv");
  std::string units, header, line;
  std::getline(csv, units);
  std::getline(csv, header);
  EXPECT_EQ(units.rfind("# units:", 0), 0u);
  EXPECT_EQ(header.rfind("t,x_top,y_top,k_l,k_r,N_l,N_r,count,kinetic_energy", 0), 0u) << header;
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 100);  // 10 time units sampled every 0.1
  EXPECT_EQ(j["samples"], 100);

  // The analysis: results.json keys, spectrum.csv and modes.csv.
  ASSERT_TRUE(j["alpha"].is_object()) << j["analysis_messages"].dump();
  EXPECT_TRUE(j["alpha"]["value"].is_number());
  EXPECT_EQ(j["alpha"]["segments"], 4);
  EXPECT_EQ(j["alpha"]["points"], 11);
  EXPECT_EQ(j["alpha"]["fit_range"], nlohmann::json::array({0.4, 5.0}));
  EXPECT_EQ(j["alpha"]["stderr_method"], "segment_spread");
  for (const char* key : {"stderr", "segment_length", "intercept", "binning"})
    EXPECT_TRUE(j["alpha"].contains(key)) << key;
  for (const char* key : {"alpha_K", "T_a", "T_a_deflickered", "f_w", "T_s", "T_star",
                          "Ts_over_Ta", "modes", "analysis_messages"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["f_w"]["mean"].is_number());
  EXPECT_NE(j["T_a"]["definition"].get<std::string>().find("paper"), std::string::npos);
  EXPECT_TRUE(j["modes"]["durations"]["left"].contains("count"));
  EXPECT_EQ(j["modes"]["window"], 100.0);  // 50 T with T = 2
  EXPECT_EQ(j["spec"]["analysis"]["spectrum"]["segment_length"], 2.5);

  const std::vector<std::string> spectrum = csvLines(dir + "/out/spectrum.csv");
  ASSERT_EQ(spectrum.size(), 2u + 12u);
  EXPECT_EQ(spectrum[0].rfind("# units: f=1/sqrt(d/g)", 0), 0u) << spectrum[0];
  EXPECT_EQ(spectrum[1], "f,S_x_top,S_x_top_stderr,S_x_top_fit,S_K,S_K_stderr,S_K_fit");
  EXPECT_EQ(spectrum[2].rfind("0.40000000000000002,", 0), 0u) << spectrum[2];
  EXPECT_EQ(std::count(spectrum[2].begin(), spectrum[2].end(), ','), 6);
  EXPECT_EQ(spectrum[2].substr(spectrum[2].rfind(',')), ",");  // f = 0.4 is outside the fit

  const std::vector<std::string> modes = csvLines(dir + "/out/modes.csv");
  ASSERT_EQ(modes.size(), 2u + 100u);
  EXPECT_EQ(modes[0].rfind("# units:", 0), 0u);
  EXPECT_EQ(modes[1], "t,K,K_prime,mode");
}

// With the default segment of 1e4 a short run gets no spectra, says why, and keeps the rest.
TEST(Cli, ShortRunWithDefaultSegmentNotesTheSkippedSpectra) {
  const std::string dir = tempDir("default-segment");
  std::ofstream(dir + "/spec.json") << R"({"scene": {"table_width": 10, "feed": {"interval": 2},
      "pile": {"settle_time": 20}}, "run": {"duration": 10, "transient": 2}})";
  const CliRun r = runCli(dir + "/spec.json --out " + dir + "/out --quiet --pile-cache " + dir + "/piles");
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream res(dir + "/out/results.json");
  const auto j = nlohmann::json::parse(res);
  EXPECT_TRUE(j["alpha"].is_null());
  EXPECT_TRUE(j["alpha_K"].is_null());
  EXPECT_TRUE(j["T_a"].is_object());
  EXPECT_TRUE(j["modes"].is_object());
  const std::string messages = j["analysis_messages"].dump();
  EXPECT_NE(messages.find("analysis.spectrum.segment_length = 10000"), std::string::npos) << messages;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/spectrum.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/modes.csv"));
  EXPECT_EQ(j["analysis_files"], nlohmann::json::array({"modes.csv"}));
}
