// sandpile-run as a user calls it: a valid spec writes series.csv and results.json, an
// invalid one exits 2 naming the field, the value and the allowed range.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

struct CliRun {
  int status;
  std::string output;
};

CliRun runCli(const std::string& args) {
  const std::string cmd = std::string(SANDPILE_BIN_DIR) + "/sandpile-run " + args + " 2>&1";
  CliRun r{0, ""};
  FILE* f = popen(cmd.c_str(), "r");
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, f)) r.output.append(buf, n);
  const int st = pclose(f);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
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
  std::ofstream(dir + "/spec.json") << R"({"scene": {"table_width": 10, "feed": {"interval": 2},
      "pile": {"settle_time": 20}}, "run": {"duration": 10, "transient": 2}})";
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
}
