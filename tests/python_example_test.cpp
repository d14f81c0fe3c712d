// The Python path (docs/python.md) against the real server: examples/python/alpha_sweep.py
// submits api/examples/sweep-tiny.json, waits, reads the sweep table, a child's results.json
// (json_normalize), series and spectrum into pandas DataFrames and draws alpha(T) to a PNG;
// this test checks the frames' shapes and columns from the script's summary.json and the PNG.
// It runs Debian's python3 (python3-pandas, python3-matplotlib: scripts/install-deps.sh); a
// python3 without them fails the test, naming the packages.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "server_harness.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sandpile::test::runCommand;
using sandpile::test::ServerProcess;
using sandpile::test::slurp;
using sandpile::test::TempDir;

const std::string kSource = SANDPILE_SOURCE_DIR;

// Debian's interpreter, where the apt packages are, before any other python3 on PATH.
std::string python() { return fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3"; }

std::string quoted(const std::string& s) { return "'" + s + "'"; }

bool hasColumn(const json& frame, const std::string& name) {
  const auto& c = frame.at("columns");
  return std::find(c.begin(), c.end(), name) != c.end();
}

TEST(PythonExample, PandasAndMatplotlibAreInstalled) {
  std::string out;
  EXPECT_EQ(runCommand(python() + " -c 'import pandas, matplotlib'", &out), 0)
      << python() << " lacks pandas or matplotlib: apt-get install python3-pandas python3-matplotlib\n" << out;
}

TEST(PythonExample, SweepToDataFramesAndPlot) {
  TempDir dir;
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const fs::path out = dir.path / "out";
  std::string log;
  const int rc = runCommand("MPLBACKEND=Agg " + python() + " " + quoted(kSource + "/examples/python/alpha_sweep.py") +
                                " --server " + server.url() + " --out " + quoted(out.string()) + " --timeout 300",
                            &log);
  ASSERT_EQ(rc, 0) << log << server.log();
  EXPECT_NE(log.find("jobs, about"), std::string::npos) << "the dry run's line\n" << log;

  const json summary = json::parse(slurp(out / "summary.json"));
  const json request = json::parse(slurp(kSource + "/api/examples/sweep-tiny.json"));
  const std::size_t points = request.at("grid").at(0).at("values").size();
  // The table: one row per grid point, the axis a column, the pooled alpha with its error.
  const json& table = summary.at("table");
  EXPECT_EQ(table.at("shape").at(0), points);
  for (const char* c : {"scene.feed.interval", "replicas", "alpha", "alpha_stderr", "T_a", "f_w"})
    EXPECT_TRUE(hasColumn(table, c)) << c << " in " << table.dump();
  // results.json through json_normalize: one row, nested members as dotted columns.
  const json& results = summary.at("results");
  EXPECT_EQ(results.at("shape").at(0), 1);
  for (const char* c : {"alpha.value", "alpha.stderr", "contact.dt_stable", "particles"})
    EXPECT_TRUE(hasColumn(results, c)) << c << " in " << results.dump();
  // The series: duration / sample_interval rows of the four channels asked for.
  const json& series = summary.at("series");
  const json& run = request.at("base").at("run");
  const double samples = run.at("duration").get<double>() / run.at("sample_interval").get<double>();
  EXPECT_NEAR(series.at("shape").at(0).get<double>(), samples, 1.0);
  EXPECT_EQ(series.at("columns"), json({"t", "x_top", "k_l", "k_r"}));
  const json& spectrum = summary.at("spectrum");
  EXPECT_GT(spectrum.at("shape").at(0).get<int>(), 10);
  for (const char* c : {"f", "S_x_top", "S_x_top_stderr", "S_x_top_fit"})
    EXPECT_TRUE(hasColumn(spectrum, c)) << c << " in " << spectrum.dump();

  const std::string png = slurp(out / "alpha.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

// The helper's errors: a refused sweep names each field, value and allowed range; an
// unreachable server is said to be one.
TEST(PythonExample, HelperReportsTheServersErrors) {
  TempDir dir;
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const std::string code =
      "import sys; sys.path.insert(0, " + quoted(kSource + "/examples/python") + "); import sandpile_api as sp\n"
      "try:\n"
      "    sp.Server(sys.argv[1]).submit_sweep({'grid': [{'field': 'scene.feed.interval', 'values': [-1]}]})\n"
      "except sp.SandpileError as e:\n"
      "    print(e.status, e)\n"
      "try:\n"
      "    sp.Server('http://127.0.0.1:1').get_json('/health')\n"
      "except sp.SandpileError as e:\n"
      "    print(e)\n";
  std::ofstream(dir.path / "errors.py") << code;
  std::string out;
  ASSERT_EQ(runCommand(python() + " " + quoted((dir.path / "errors.py").string()) + " " + server.url(), &out), 0) << out;
  EXPECT_NE(out.find("422 POST /sweeps: HTTP 422"), std::string::npos) << out;
  EXPECT_NE(out.find("grid[0].values[0]: value -1; allowed"), std::string::npos) << out;
  EXPECT_NE(out.find("cannot reach the server at http://127.0.0.1:1: [Errno 111] Connection refused"),
            std::string::npos) << out;
}

}  // namespace
