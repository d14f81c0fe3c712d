// docs/model-sensitivity.md (client/study_sensitivity.cpp): ms-READING-POINT parts written by
// hand, whose answers are known, through `sandpile-study report`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server_harness.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using sandpile::test::runCommand;
using sandpile::test::slurp;
using sandpile::test::TempDir;

const std::string kStudy = std::string(SANDPILE_BIN_DIR) + "/sandpile-study";

struct Hand {
  TempDir dir;
  fs::path out = dir.path / "out";
  // A finished part: meta.json, part.json (its grid: `axes` then the reading's keyword),
  // results.csv (unread here) and children.csv (`children`: its rows after "job,status,").
  void part(const std::string& name, const json& base, const json& grid, int replicas, const std::string& columns,
            const std::vector<std::string>& children) const {
    const fs::path p = out / name;
    fs::create_directories(p);
    const int n = static_cast<int>(children.size());
    std::ofstream(p / "meta.json") << json{{"status", "successful"}, {"children", n}, {"successful", n}, {"cpu_seconds", 36}}.dump();
    std::ofstream(p / "part.json") << json{{"title", "hand"}, {"sweep", {{"base", base}, {"grid", grid}, {"replicas", replicas}}}}.dump();
    std::ofstream(p / "results.csv") << "replicas\n" << replicas << "\n";
    std::ofstream csv(p / "children.csv");
    csv << "# hand\njob,status," << columns << "\n";
    for (std::size_t k = 0; k < children.size(); ++k) csv << "j" << k << ",successful," << children[k] << "\n";
  }
  std::string report() const {
    std::string output;
    EXPECT_EQ(runCommand(kStudy + " report --out " + out.string() + " --parts " + (dir.path / "none").string() +
                             " --markdown " + (dir.path / "report.md").string(),
                         &output),
              0)
        << output;
    return slurp(dir.path / "model-sensitivity.md");
  }
};

// The table row of `part` at `point` for `result`, "" when none.
std::string row(const std::string& md, const std::string& part, const std::string& point, const std::string& result) {
  const std::string start = "| `" + part + "` | " + point + " | " + result + " |";
  const std::size_t at = md.find(start);
  return at == std::string::npos ? std::string() : md.substr(at, md.find('\n', at) - at);
}

// T_a at two widths, the default (removal depth 1) and 3, 3 series each of 100 runs: at w = 20
// 5.0, 5.2, 4.8 against 6.0, 6.2, 5.8, each 5 or 6 ± 0.115 jackknifed over its 3 series:
// d = 1 beyond 4.53 x 0.163 = 0.74, it moves. At w = 80 5.01 ± 0.0115 against 5 ± 0.0115:
// two calibrated errors 0.074 are below half the effect (0.5) and d within them: it does not
// move. alpha at w = 80 is -1 ± 0.1 in both: d = 0 within 0.74, which is above half of
// alpha's effect (0.25): undecided.
TEST(StudySensitivity, ARemovalReadingMovesTaAtOneWidthOnly) {
  Hand h;
  const json base = {{"scene", {{"feed", {{"interval", 80}, {"height", 20}}}}}, {"run", {{"duration", 10000}}}};
  const json grid = json::array({{{"field", "scene.table_width"}, {"values", {20, 80}}},
                                 {{"field", "scene.removal_depth"}, {"values", {1, 3}}}});
  h.part("ms-removal-ta", base, grid, 3, "scene.table_width,scene.removal_depth,T_a,T_a_runs,alpha",
         {"20,1,5.0,100,-1.5", "20,1,5.2,100,-1.5", "20,1,4.8,100,-1.5", "20,3,6.0,100,-1.5", "20,3,6.2,100,-1.5",
          "20,3,5.8,100,-1.5", "80,1,5.0,100,-0.9", "80,1,5.02,100,-1.0", "80,1,4.98,100,-1.1", "80,3.0,5.01,100,-0.9",
          "80,3.0,5.03,100,-1.0", "80,3.0,4.99,100,-1.1"});
  const std::string md = h.report();
  const std::string moved = row(md, "ms-removal-ta", "w = 20", "T_a");
  EXPECT_NE(moved.find("| 3 | 5 ± 0.12 (3) | 6 ± 0.12 (3) | 1 ± 0.16 (z 6.1) | **moves** |"), std::string::npos) << md;
  const std::string still = row(md, "ms-removal-ta", "w = 80", "T_a");
  EXPECT_NE(still.find("| 0.01 ± 0.016 (z 0.61) | does not move |"), std::string::npos) << md;  // "3.0" is the value 3
  const std::string alpha = row(md, "ms-removal-ta", "w = 80", "alpha");
  EXPECT_NE(alpha.find("| 0 ± 0.082 (z 0) | undecided ("), std::string::npos) << md;
  // The T_a row's verdict on each value's number: 6 ± 0.115 is beyond the tolerance by 0.5,
  // within 4.53 errors: untestable, as 5 ± 0.115 is (its margin is above half the effect).
  EXPECT_NE(moved.find("| untestable"), std::string::npos) << moved;
  EXPECT_NE(md.find("- `removal`: T_a at w = 20 (3)\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| `ms-removal-ta` | hand | successful | 12 of 12 | 0.01 |"), std::string::npos) << md;
}

// k_l series (series-K.csv is child row K's): at w = 20 both values have means 1.0, 1.1, 1.2;
// at w = 160 the default 0.10, 0.11, 0.12 and the translational sum 0.5, 0.55, 0.6. The log of
// the mean moves by log 5 at w = 160 and not at w = 20 (d = 0, two calibrated errors 0.34 below
// half of log 2); log(k_l(20) / k_l(160)) goes from log 10 to log 2, and the klw row agrees on
// both ("clearly smaller" by a factor 2: d at least two calibrated errors).
TEST(StudySensitivity, KlwReadingIsReadFromEachChildsSeries) {
  Hand h;
  const json base = {{"scene", {{"feed", {{"interval", 5}, {"height", 20}}}}}, {"run", {{"duration", 2000}}}};
  const json grid = json::array({{{"field", "scene.table_width"}, {"values", {20, 160}}},
                                 {{"field", "observables.k_lr_energy"}, {"values", {"total", "translational"}}}});
  std::vector<std::string> children;
  const double means[4][3] = {{1.0, 1.1, 1.2}, {1.0, 1.1, 1.2}, {0.10, 0.11, 0.12}, {0.5, 0.55, 0.6}};
  const char* points[4] = {"20,total", "20,translational", "160,total", "160,translational"};
  for (int a = 0; a < 4; ++a)
    for (int r = 0; r < 3; ++r) children.push_back(points[a]);
  h.part("ms-klre-klw", base, grid, 3, "scene.table_width,observables.k_lr_energy", children);
  for (int a = 0; a < 4; ++a)
    for (int r = 0; r < 3; ++r) {
      // Each series alternates mean +- 0.01: its mean is the given one.
      std::ofstream s(h.out / "ms-klre-klw" / ("series-" + std::to_string(3 * a + r) + ".csv"));
      s << "# hand\nt,k_l\n";
      for (int k = 0; k < 10; ++k) s << 0.5 * k << "," << means[a][r] + (k % 2 ? 0.01 : -0.01) << "\n";
    }
  const std::string md = h.report();
  EXPECT_NE(row(md, "ms-klre-klw", "w = 160", "log mean k_l").find("| -2.21 ± 0.053 (3) | -0.601 ± 0.053 (3) | 1.61 ± 0.074 (z 22) | **moves** |"), std::string::npos) << md;
  EXPECT_NE(row(md, "ms-klre-klw", "w = 20", "log mean k_l").find("| 0 ± 0.074 (z 0) | does not move |"), std::string::npos) << md;
  const std::string ratio = row(md, "ms-klre-klw", "all points", "log(k_l(20) / k_l(160))");
  EXPECT_NE(ratio.find("| translational | 2.3 ± 0.074 (3) | 0.693 ± 0.074 (3) | -1.61 ± 0.1 (z -15) | **moves** | agrees"),
            std::string::npos)
      << md;
  EXPECT_NE(ratio.find("; agrees"), std::string::npos) << ratio;
}

// The same numbers from children.csv's k_l_mean (fetch.k_l_summary), with no series files.
TEST(StudySensitivity, KlwReadingIsReadFromTheChildrensKlMeans) {
  Hand h;
  const json base = {{"scene", {{"feed", {{"interval", 5}, {"height", 20}}}}}, {"run", {{"duration", 2000}}}};
  const json grid = json::array({{{"field", "scene.table_width"}, {"values", {20, 160}}},
                                 {{"field", "observables.k_lr_energy"}, {"values", {"total", "translational"}}}});
  std::vector<std::string> children;
  const char* rows[12] = {"20,total,1.0,0.5",    "20,total,1.1,0.5",    "20,total,1.2,0.5",
                          "20,translational,1.0,0.5", "20,translational,1.1,0.5", "20,translational,1.2,0.5",
                          "160,total,0.10,0.1",  "160,total,0.11,0.1",  "160,total,0.12,0.1",
                          "160,translational,0.5,0.2", "160,translational,0.55,0.2", "160,translational,0.6,0.2"};
  for (const char* r : rows) children.push_back(r);
  h.part("ms-klre-klw", base, grid, 3, "scene.table_width,observables.k_lr_energy,k_l_mean,k_l_active", children);
  const std::string md = h.report();
  EXPECT_NE(row(md, "ms-klre-klw", "w = 160", "log mean k_l").find("| -2.21 ± 0.053 (3) | -0.601 ± 0.053 (3) | 1.61 ± 0.074 (z 22) | **moves** |"),
            std::string::npos)
      << md;
  EXPECT_NE(row(md, "ms-klre-klw", "all points", "log(k_l(20) / k_l(160))").find("| 2.3 ± 0.074 (3) | 0.693 ± 0.074 (3) |"),
            std::string::npos)
      << md;
}

// SM2 and the C share from mode-memory.csv, the jobs split by the value their children.csv
// row names: C stays C in 7, 8, 6 of 10 stops under the default and 3, 4, 2 under "all":
// 0.7 and 0.3, each ± 0.0577 jackknifed over its 3 runs; d = -0.4 beyond 4.53 x 0.0816. C
// before the stop in 10 of 20 stops of every run alike under both: d = 0 ± 0, not moved.
TEST(StudySensitivity, ModeMemoryIsSplitByTheJobsValue) {
  Hand h;
  const json base = {{"scene", {{"table_width", 80}, {"feed", {{"interval", 2}}}}}, {"run", {{"duration", 14000}}}};
  const json grid = json::array({{{"field", "observables.k_lr_counts"}, {"values", {"table", "all"}}}});
  h.part("ms-klrc-sm2", base, grid, 3, "observables.k_lr_counts", {"table", "table", "table", "all", "all", "all"});
  std::ofstream csv(h.out / "ms-klrc-sm2" / "mode-memory.csv");
  csv << "job,table,before,after,count,total,fraction,stderr\n";
  const int stays[6] = {7, 8, 6, 3, 4, 2};
  for (int j = 0; j < 6; ++j)
    csv << "j" << j << ",SM1,L or R,same,10,10,0,0\nj" << j << ",SM2,C,C," << stays[j] << ",10,0,0\nj" << j << ",SM2,C,L or R,"
        << 10 - stays[j] << ",10,0,0\nj" << j << ",SM2 centred,C,C,1,10,0,0\n";
  csv.close();
  const std::string md = h.report();
  EXPECT_NE(row(md, "ms-klrc-sm2", "-", "SM2: C after C").find("| all | 0.7 ± 0.058 (3) | 0.3 ± 0.058 (3) | -0.4 ± 0.082 (z -4.9) | **moves** |"),
            std::string::npos)
      << md;
  EXPECT_NE(row(md, "ms-klrc-sm2", "-", "C share before the stop").find("| 0.5 ± 0 (3) | 0.5 ± 0 (3) | 0 ± 0 | does not move |"), std::string::npos)
      << md;
}

// A reading of what is summed, its sweep with "run_seeds": "per_replica": the children of a
// replica share their seed, and d is taken replica by replica. alpha -1, -1.5, -2 against
// -1.1, -1.62, -2.08: d = -0.1 ± 0.012 (the spread of the three differences), beyond 4.53
// errors: moves, where the arms' own errors (0.29 each) could not have told. T_a 4, 5, 6
// against 4.02, 5, 5.98 (100 runs each): pooled 5 in both, each replica left out of both
// arms at once gives -0.01, 0, 0.01: d = 0 ± 0.012, within 0.052 < 0.5: does not move.
TEST(StudySensitivity, ARunSeedsPerReplicaPartIsComparedReplicaByReplica) {
  Hand h;
  const json base = {{"scene", {{"table_width", 20}, {"feed", {{"interval", 80}, {"height", 20}}}}},
                     {"run", {{"duration", 10000}}}};
  const json grid = json::array({{{"field", "observables.k_lr_energy"}, {"values", {"total", "translational"}}}});
  h.part("ms-klre-ta", base, grid, 3, "observables.k_lr_energy,seed,T_a,T_a_runs,alpha",
         {"total,11,4,100,-1", "total,12,5,100,-1.5", "total,13,6,100,-2", "translational,11,4.02,100,-1.1",
          "translational,12,5,100,-1.62", "translational,13,5.98,100,-2.08"});
  json part = json::parse(slurp(h.out / "ms-klre-ta" / "part.json"));
  part["sweep"]["run_seeds"] = "per_replica";
  std::ofstream(h.out / "ms-klre-ta" / "part.json") << part.dump();
  const std::string md = h.report();
  EXPECT_NE(row(md, "ms-klre-ta", "-", "alpha").find("| -1.5 ± 0.29 (3) | -1.6 ± 0.28 (3) | -0.1 ± 0.012 (z -8.7), paired over 3 "
                                                     "replicas | **moves** |"),
            std::string::npos)
      << md;
  EXPECT_NE(row(md, "ms-klre-ta", "-", "T_a").find("| 0 ± 0.012 (z 0), paired over 3 replicas | does not move |"), std::string::npos)
      << md;
  // The same numbers unpaired: the arms' errors combined decide neither.
  part["sweep"].erase("run_seeds");
  std::ofstream(h.out / "ms-klre-ta" / "part.json") << part.dump();
  const std::string unpaired = h.report();
  EXPECT_NE(row(unpaired, "ms-klre-ta", "-", "alpha").find("| undecided ("), std::string::npos) << unpaired;
  EXPECT_NE(row(unpaired, "ms-klre-ta", "-", "T_a").find("| undecided ("), std::string::npos) << unpaired;
}

// A boolean reading (scene.pile.feed_at_run_interval) as children.csv writes it, 0 and 1; a
// failed child without its series (children.csv row 0) leaves the others' series to their own
// rows; a child whose value is none of the part's is counted and left out.
TEST(StudySensitivity, BooleanValuesAndAFailedChildKeepTheRowsApart) {
  Hand h;
  const json base = {{"scene", {{"table_width", 20}, {"feed", {{"interval", 80}}}}}, {"run", {{"duration", 10000}}}};
  const json grid = json::array({{{"field", "scene.pile.feed_at_run_interval"}, {"values", {false, true}}}});
  h.part("ms-pilet-klw", base, grid, 3, "scene.pile.feed_at_run_interval,seed",
         {"0,1", "0,2", "0,3", "1,4", "1,5", "1,6", "2,7"});
  // Row 0 failed: its status, and no series-0.csv.
  const fs::path dir = h.out / "ms-pilet-klw";
  std::string children = slurp(dir / "children.csv");
  children.replace(children.find("j0,successful"), 13, "j0,failed");
  std::ofstream(dir / "children.csv") << children;
  const double means[7] = {0, 1.0, 1.2, 2.0, 2.2, 2.4, 9};  // rows 1-2: false; 3-5: true
  for (int k = 1; k < 7; ++k) {
    std::ofstream series(dir / ("series-" + std::to_string(k) + ".csv"));
    series << "t,k_l\n0," << means[k] << "\n1," << means[k] << "\n";
  }
  const std::string md = h.report();
  // false: log 1.0, log 1.2 = 0.0912 ± 0.091; true: log 2, 2.2, 2.4 = 0.786 ± 0.053.
  EXPECT_NE(row(md, "ms-pilet-klw", "-", "log mean k_l").find("| true | 0.0912 ± 0.091 (2) | 0.786 ± 0.053 (3) |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- `ms-pilet-klw`: 1 successful children have a value of `scene.pile.feed_at_run_interval` that is none "
                    "of the part's values; they are left out."),
            std::string::npos)
      << md;
}

// Paired by seed: a replica that one value lacks is left out of both (seeds 11, 12 in both,
// 13 only in the default): d over 2 replicas, -0.1 and -0.12, is -0.11 ± 0.01.
TEST(StudySensitivity, APairedPartPairsOnlyTheReplicasBothValuesHave) {
  Hand h;
  const json base = {{"scene", {{"table_width", 20}}}, {"run", {{"duration", 10000}}}};
  const json grid = json::array({{{"field", "observables.k_lr_counts"}, {"values", {"table", "all"}}}});
  h.part("ms-klrc-ta", base, grid, 3, "observables.k_lr_counts,seed,alpha",
         {"table,11,-1", "table,12,-1.5", "table,13,-3", "all,11,-1.1", "all,12,-1.62", "all,14,-9"});
  json part = json::parse(slurp(h.out / "ms-klrc-ta" / "part.json"));
  part["sweep"]["run_seeds"] = "per_replica";
  std::ofstream(h.out / "ms-klrc-ta" / "part.json") << part.dump();
  const std::string md = h.report();
  EXPECT_NE(row(md, "ms-klrc-ta", "-", "alpha").find("| -0.11 ± 0.01 (z -11), paired over 2 replicas |"), std::string::npos)
      << md;
}

// A part.json whose grid is not what the report reads is named and left out, not a crash.
TEST(StudySensitivity, AMalformedPartIsLeftOutWithItsReason) {
  Hand h;
  h.part("ms-theta-ta", {{"run", {{"duration", 10}}}}, json::array({7}), 1, "seed", {"1"});
  const std::string md = h.report();
  EXPECT_NE(md.find("- `ms-theta-ta` is left out: its part.json has a grid axis that is not"), std::string::npos) << md;
}

TEST(StudySensitivity, NoPartsNoResults) {
  Hand h;
  fs::create_directories(h.out);
  EXPECT_NE(h.report().find("No model-sensitivity part has results yet."), std::string::npos);
}

}  // namespace
