// sandpile-accuracy --quick (the mode of docs/accuracy-cost.md's program that runs in seconds):
// it runs, and writes a well-formed table (one row per integrator x dt, each measured or
// refused by the dt guard), the presets and its SVG plots.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>

#include "test_support.h"

namespace {

std::string readAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(AccuracyProgram, QuickModeWritesTheTableAndPlots) {
  sandpile::test::TempDir dir;
  std::string output;
  const std::string command = std::string(SANDPILE_BIN_DIR) + "/sandpile-accuracy --quick --out " +
                              dir.path.string() + " --pile-cache " + (dir.path / "piles").string();
  ASSERT_EQ(sandpile::test::runCommand(command, &output), 0) << output;
  const std::string md = readAll(dir.path / "accuracy-cost.md");
  ASSERT_NE(md.find("## Integrator x dt"), std::string::npos) << md;
  // The quick plan: 4 integrators x dt in {2e-3, 1e-3}; each row has the header's 12 cells.
  std::istringstream lines(md);
  std::string line;
  int rows = 0;
  for (bool inTable = false; std::getline(lines, line);) {
    if (line.starts_with("| integrator |")) inTable = true;
    else if (inTable && line.empty()) break;
    else if (inTable && !line.starts_with("|---")) {
      ++rows;
      EXPECT_EQ(std::count(line.begin(), line.end(), '|'), 13) << line;
      EXPECT_EQ(line.find("nan"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(rows, 8);
  for (const char* preset : {"| fast |", "| paper |", "| accurate |"})
    EXPECT_NE(md.find(preset), std::string::npos) << preset;
  EXPECT_NE(md.find("## Statistics against dt"), std::string::npos);
  // The 3D table: 4 integrators x 2 dt, 10 cells a row, each measured or refused; velocity
  // Verlet at 1e-3 (the 3D default) measured, AB2 at 1e-3 refused.
  const std::size_t at3 = md.find("| integrator | dt | e plate");
  ASSERT_NE(at3, std::string::npos) << md;
  std::istringstream lines3(md.substr(at3));
  int rows3 = 0;
  for (std::getline(lines3, line); std::getline(lines3, line) && !line.empty();) {
    if (line.starts_with("|---")) continue;
    ++rows3;
    EXPECT_EQ(std::count(line.begin(), line.end(), '|'), 10) << line;
    EXPECT_EQ(line.find("nan"), std::string::npos) << line;
    if (line.starts_with("| velocity_verlet | 0.001 |")) {
      EXPECT_EQ(line.find("refused"), std::string::npos) << line;
    }
    if (line.starts_with("| ab2 | 0.001 |")) {
      EXPECT_NE(line.find("refused"), std::string::npos) << line;
    }
  }
  EXPECT_EQ(rows3, 8);
  for (const char* name : {"ab2", "velocity_verlet", "symplectic_euler", "ab3"}) {
    const std::string svg = readAll(dir.path / (std::string("accuracy-cost-") + name + ".svg"));
    EXPECT_NE(svg.find("<svg"), std::string::npos) << name;
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << name;
    EXPECT_NE(md.find(std::string("(accuracy-cost-") + name + ".svg)"), std::string::npos);
  }
}
