// sandpile-sleep-study (engine/bench/sleep_study_*.cpp, docs/sleeping.md) end to end at its test
// sizes: a 2D and a 3D point run in the frontier's layout, and the report reads them back. The
// 3D point's CSV has alpha_phi and alpha_theta; a 3D scene does not observe k_l, so its active
// fraction is NaN, where the replica used to crash on the missing column.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "server_harness.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using sandpile::test::runCommand;
using sandpile::test::slurp;

const std::string kSleepStudy = std::string(SANDPILE_BIN_DIR) + "/sandpile-sleep-study";

TEST(SleepStudy, TinyPointsRunAndTheFrontierReadsThem) {
  sandpile::test::TempDir dir;
  const fs::path frontier = dir.path / "frontier", piles = dir.path / "piles";
  std::string out;
  for (const char* point : {"tiny", "tiny_3d"}) {
    ASSERT_EQ(runCommand(kSleepStudy + " run --point " + point + " --replicas 2 --dir " +
                             frontier.string() + " --setting default --setting slip2 --pile-cache " + piles.string(),
                         &out),
              0)
        << out;
  }
  const std::string csv3 = slurp(frontier / "tiny_3d.csv");
  EXPECT_NE(csv3.find("3D, paper parameters, freezing off"), std::string::npos) << csv3;
  EXPECT_NE(csv3.find(",mode_competitive,alpha_phi,alpha_theta\n"), std::string::npos) << csv3;
  const std::string csv2 = slurp(frontier / "tiny.csv");
  EXPECT_NE(csv2.find(",mode_right,mode_competitive\n"), std::string::npos) << csv2;
  EXPECT_EQ(csv2.find("alpha_phi"), std::string::npos) << csv2;
  // Two replicas in three arms each, a header and a comment line per file.
  for (const std::string* csv : {&csv2, &csv3}) EXPECT_EQ(std::count(csv->begin(), csv->end(), '\n'), 8) << *csv;
  // Run again: nothing left to run, nothing appended.
  ASSERT_EQ(runCommand(kSleepStudy + " run --point tiny_3d --replicas 2 --dir " + frontier.string() +
                           " --setting default --setting slip2 --pile-cache " + piles.string(),
                       &out),
            0)
      << out;
  EXPECT_EQ(slurp(frontier / "tiny_3d.csv"), csv3);
  const fs::path md = dir.path / "sleeping.md";
  ASSERT_EQ(runCommand(kSleepStudy + " report --dir " + dir.path.string() + " --out " + md.string(), &out), 0) << out;
  const std::string report = slurp(md);
  EXPECT_NE(report.find("## Frontier"), std::string::npos) << report;
  EXPECT_NE(report.find("| tiny_3d | alpha_phi | slip2 | "), std::string::npos) << report;
  EXPECT_NE(report.find("| tiny_3d | active | slip2 | nan ± nan (0) | nan ± nan (0) |"), std::string::npos) << report;
  EXPECT_EQ(report.find("| tiny | alpha_phi |"), std::string::npos) << report;
}

}  // namespace
