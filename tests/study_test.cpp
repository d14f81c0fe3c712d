// sandpile-study (client/study.h): the reduced study, tiny parts through a real sandpile-server
// and the report generated from what they wrote (the same code path as docs/reproduction.md),
// and the report's verdicts on results with known answers.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>

#include <nlohmann/json.hpp>

#include "http_client.h"
#include "job_cost.h"
#include "server_harness.h"
#include "study_parts.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using sandpile::test::runCommand;
using sandpile::test::ServerProcess;
using sandpile::test::slurp;
using sandpile::client::HttpClient;
using sandpile::client::HttpResponse;
using sandpile::test::TempDir;

const std::string kStudy = std::string(SANDPILE_BIN_DIR) + "/sandpile-study";

void writeJson(const fs::path& path, const json& j) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << j.dump(2);
}

// A tiny w = 20 base spec: 300 time units, spectra of 100 (fit 0.02 < f < 1).
json tinyBase(double duration = 300) {
  return {{"scene", {{"table_width", 20}, {"feed", {{"height", 20}}}}},
          {"run", {{"duration", duration}, {"transient", 20}, {"sample_interval", 0.1}, {"seed", 7}}},
          {"analysis", {{"spectrum", {{"segment_length", 100}}}, {"fit", {{"f_lo", 0.02}, {"f_hi", 1.0}}}}}};
}

json part(const std::string& title, json base, json grid, int replicas, json fetch = json::object()) {
  return {{"title", title}, {"fetch", fetch},
          {"sweep", {{"base", base}, {"grid", grid}, {"replicas", replicas}, {"executor", "local"}}}};
}

struct Study {
  TempDir dir;
  fs::path parts = dir.path / "parts", out = dir.path / "out", state = dir.path / "state";
  int run(const std::string& name, const std::string& server, std::string* output) const {
    return runCommand(kStudy + " run " + name + " --server " + server + " --parts " + parts.string() + " --out " +
                          out.string() + " --state " + state.string() + " --poll 0.2 --label test",
                      output);
  }
  int plan(const std::string& server, std::string* output) const {
    return runCommand(kStudy + " plan --server " + server + " --parts " + parts.string() + " --out " + out.string(),
                      output);
  }
  int report(std::string* output) const {
    return runCommand(kStudy + " report --out " + out.string() + " --parts " + parts.string() + " --markdown " +
                          (dir.path / "report.md").string(),
                      output);
  }
  // The report's summary row that starts with `start` (empty when there is none), after
  // writing the report.
  std::string reportRow(const std::string& start) const {
    std::string output;
    EXPECT_EQ(report(&output), 0) << output;
    const std::string md = slurp(dir.path / "report.md");
    const std::size_t at = md.find("| " + start);
    return at == std::string::npos ? std::string() : md.substr(at, md.find('\n', at) - at);
  }
};

TEST(Study, TinyPartsRunThroughTheServerAndTheReportReadsThem) {
  Study s;
  writeJson(s.parts / "a2d-w20.json",
            part("tiny a2D", tinyBase(), json::array({{{"field", "scene.feed.interval"}, {"values", {5, 80}}}}), 2));
  json memory = tinyBase(260);
  memory["scene"]["feed"] = {{"height", 20}, {"interval", 2},
                             {"pauses", {{"enabled", true}, {"cycles", 2}, {"k_star", 1e-6}, {"feed_time_min", 40},
                                         {"feed_time_max", 60}, {"max_pause", 100}}}};
  memory["analysis"]["avalanche"] = {{"mode_window_T", 5}, {"gamma", 0.8}};
  writeJson(s.parts / "mode-memory-w80-T2.json",
            part("tiny memory", memory, json::array({{{"field", "scene.feed.interval"}, {"values", {2}}}}), 1,
                 {{"mode_memory", true}}));
  writeJson(s.parts / "klw-T5.json",
            part("tiny klw", tinyBase(100), json::array({{{"field", "scene.feed.interval"}, {"values", {5}}}}), 1,
                 {{"series", {{"children", 1}, {"channels", "t,k_l"}, {"every", 4}}}, {"k_l_summary", true}}));
  fs::create_directories(s.dir.path / "server");
  ServerProcess server(s.dir.path / "server");
  ASSERT_TRUE(server.started()) << server.log();

  std::string out;
  ASSERT_EQ(s.run("a2d-w20", server.url(), &out), 0) << out;
  const fs::path a2d = s.out / "a2d-w20";
  const json meta = json::parse(slurp(a2d / "meta.json"));
  EXPECT_EQ(meta["status"], "successful");
  EXPECT_EQ(meta["successful"], 4);
  EXPECT_GT(meta["cpu_seconds"].get<double>(), 0.0);
  EXPECT_FALSE(fs::exists(s.out / "a2d-w20.partial"));
  const std::string results = slurp(a2d / "results.csv");
  EXPECT_NE(results.find("\n80,2,2,1,"), std::string::npos) << results;  // T = 80: 2 of 2 replicas, complete
  const std::string children = slurp(a2d / "children.csv");
  // 4 children, each with its T and a finite alpha: the header names them.
  EXPECT_NE(children.find("job,status,scene.feed.interval,seed,alpha"), std::string::npos) << children;
  EXPECT_EQ(std::count(children.begin(), children.end(), '\n'), 6) << children;  // comment, header, 4 rows

  // The plan: the server's estimate of every part beside what the one done cost. Three more
  // parts for it alone: one of a2d-w20's family, one that sleeps (no fw part done), one the
  // server refuses.
  writeJson(s.parts / "a2d-extra.json",
            part("extra", tinyBase(), json::array({{{"field", "scene.feed.interval"}, {"values", {5}}}}), 1));
  json sleeping = tinyBase();
  sleeping["scene"]["effects"] = {{"sleeping", true}};
  writeJson(s.parts / "fw-x.json",
            part("sleeping", sleeping, json::array({{{"field", "scene.feed.interval"}, {"values", {80}}}}), 1));
  writeJson(s.parts / "refused-x.json",
            part("refused", tinyBase(), json::array({{{"field", "scene.no_such_field"}, {"values", {1}}}}), 1));
  // A family of two groups, each with a part done by hand (their meta.json alone) at a ratio
  // far below and far above a2d-w20's, so that the awake median stays a2d-w20's: zz-a-T2,
  // not run, is expected at zz-a's ratio, not at the family's median of the two.
  // zz-c-T1's cost is a lower bound (a child counted by its last attempt only): it gives no
  // ratio, so zz-c-T2 is expected at the family's median of zz-a's and zz-b's.
  const std::vector<std::string> zz = {"zz-a-T1", "zz-b-T1", "zz-a-T2", "zz-c-T1", "zz-c-T2"};
  for (const std::string& name : zz)
    writeJson(s.parts / (name + ".json"),
              part(name, tinyBase(), json::array({{{"field", "scene.feed.interval"}, {"values", {5}}}}), 1));
  writeJson(s.out / "zz-a-T1" / "meta.json", {{"status", "successful"}, {"cpu_seconds", 1e-3}});
  writeJson(s.out / "zz-b-T1" / "meta.json", {{"status", "successful"}, {"cpu_seconds", 1e7}});
  writeJson(s.out / "zz-c-T1" / "meta.json",
            {{"status", "successful"}, {"cpu_seconds", 1e-6}, {"resumed_last_attempt_only", 1}});
  out.clear();
  ASSERT_EQ(s.plan(server.url(), &out), 0) << out;
  for (const char* extra : {"a2d-extra", "fw-x", "refused-x"}) fs::remove(s.parts / (std::string(extra) + ".json"));
  for (const std::string& name : zz) {
    fs::remove(s.parts / (name + ".json"));
    fs::remove_all(s.out / name);
  }
  std::istringstream lines(out);
  std::map<std::string, std::vector<std::string>> planRows;
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string word; words >> word;) w.push_back(word);
    if (!w.empty()) planRows[w[0]] = w;
  }
  // part, children, estimate, expected, ran, ran/est, status
  ASSERT_EQ(planRows["a2d-w20"].size(), 7u) << out;
  EXPECT_EQ(planRows["a2d-w20"][1], "4");
  const double estimated = std::stod(planRows["a2d-w20"][2]), ran = std::stod(planRows["a2d-w20"][4]);
  EXPECT_GT(estimated, 0.0);
  // Printed to 3 significant digits: within 0.5 % each, the ratio of two such within 1 %.
  EXPECT_NEAR(ran, meta["cpu_seconds"].get<double>() / 3600, 0.005 * ran) << out;
  const double ratio = std::stod(planRows["a2d-w20"][5]);
  EXPECT_NEAR(ratio, ran / estimated, 0.011 * ran / estimated) << out;
  EXPECT_NEAR(std::stod(planRows["a2d-w20"][3]), ran, 0.011 * ran) << out;  // its own family: what it took
  EXPECT_EQ(planRows["a2d-w20"][6], "successful");
  // klw-T5 not run, of a family not done: its expected cost is its estimate at a2d-w20's ratio.
  ASSERT_GE(planRows["klw-T5"].size(), 8u) << out;
  EXPECT_NEAR(std::stod(planRows["klw-T5"][3]), std::stod(planRows["klw-T5"][2]) * ratio,
              0.02 * std::stod(planRows["klw-T5"][3])) << out;
  EXPECT_EQ(planRows["klw-T5"][4], "-");  // nothing ran
  EXPECT_EQ(planRows["klw-T5"][6] + " " + planRows["klw-T5"][7], "not run");
  // a2d-extra: a2d-w20's ratio; fw-x: no fw part done and it sleeps, so no expected cost.
  ASSERT_GE(planRows["a2d-extra"].size(), 8u) << out;
  EXPECT_NEAR(std::stod(planRows["a2d-extra"][3]), std::stod(planRows["a2d-extra"][2]) * ratio,
              0.02 * std::stod(planRows["a2d-extra"][3])) << out;
  ASSERT_GE(planRows["fw-x"].size(), 8u) << out;
  EXPECT_EQ(planRows["fw-x"][3], "-") << out;
  EXPECT_NE(out.find("not run; upper bound: 1 children sleep or freeze"), std::string::npos) << out;
  ASSERT_GE(planRows["refused-x"].size(), 3u) << out;
  EXPECT_EQ(planRows["refused-x"][1] + planRows["refused-x"][2], "--") << out;  // no children, no estimate
  EXPECT_NE(out.find("not run; refused: HTTP 4"), std::string::npos) << out;
  ASSERT_GE(planRows["zz-a-T1"].size(), 7u) << out;
  ASSERT_GE(planRows["zz-a-T2"].size(), 8u) << out;
  const double zzA = std::stod(planRows["zz-a-T1"][5]), zzB = std::stod(planRows["zz-b-T1"][5]);
  ASSERT_LT(zzA, ratio) << out;
  ASSERT_GT(zzB, ratio) << out;
  EXPECT_NEAR(std::stod(planRows["zz-a-T2"][3]), std::stod(planRows["zz-a-T2"][2]) * zzA,
              0.02 * std::stod(planRows["zz-a-T2"][3])) << out;
  ASSERT_GE(planRows["zz-c-T2"].size(), 8u) << out;
  EXPECT_NEAR(std::stod(planRows["zz-c-T2"][3]), std::stod(planRows["zz-c-T2"][2]) * (zzA + zzB) / 2,
              0.02 * std::stod(planRows["zz-c-T2"][3])) << out;
  EXPECT_NE(out.find("successful; ran is a lower bound (1 child counted by its last attempt only)"), std::string::npos) << out;
  EXPECT_NE(out.find("still to run: 5 parts, "), std::string::npos) << out;
  EXPECT_NE(out.find("else the 3 awake parts done's, "), std::string::npos) << out;
  EXPECT_NE(out.find("; 1 part sleeping or freezing with none of its family done, at most "), std::string::npos) << out;
  EXPECT_NE(out.find("; 1 part without an estimate (refused or unreadable)\n"), std::string::npos) << out;

  // Done parts are not run again; the state file keeps the sweep.
  out.clear();
  EXPECT_EQ(s.run("a2d-w20", server.url(), &out), 0);
  EXPECT_NE(out.find("a2d-w20: done"), std::string::npos) << out;

  out.clear();
  ASSERT_EQ(s.run("mode-memory-w80-T2", server.url(), &out), 0) << out;
  const std::string table = slurp(s.out / "mode-memory-w80-T2" / "mode-memory.csv");
  EXPECT_EQ(table.rfind("job,table,before,after,count", 0), 0u) << table;
  EXPECT_NE(table.find(",SM2 centred,C,C,"), std::string::npos) << table;  // both readings

  out.clear();
  ASSERT_EQ(s.run("klw-T5", server.url(), &out), 0) << out;
  const std::string series = slurp(s.out / "klw-T5" / "series-0.csv");
  // 100 time units at 0.1, every 4th sample kept: about 250 rows plus the header lines.
  const long rows = std::count(series.begin(), series.end(), '\n');
  EXPECT_GT(rows, 240) << series.substr(0, 300);
  EXPECT_LT(rows, 260);
  EXPECT_NE(series.find("t,k_l"), std::string::npos);
  // fetch.k_l_summary: the child's whole k_l series (not the thinned file) reduced to its mean
  // and its share above k_a = 0.05, in children.csv.
  {
    const sandpile::study::CsvTable kids = sandpile::study::readCsv((s.out / "klw-T5" / "children.csv").string());
    ASSERT_EQ(kids.rows.size(), 1u);
    HttpClient http(server.url(), "");
    std::istringstream whole(http.get("/jobs/" + kids.text(0, "job") + "/series?channels=k_l").body);
    std::string line;
    double sum = 0, above = 0, n = 0;
    bool header = true;
    while (std::getline(whole, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (header) {
        header = false;
        continue;
      }
      const double v = std::stod(line.substr(line.rfind(',') + 1));
      sum += v, above += v > 0.05, ++n;
    }
    ASSERT_GT(n, 900);
    EXPECT_NEAR(kids.number(0, "k_l_mean"), sum / n, 1e-12 * std::abs(sum / n));
    EXPECT_DOUBLE_EQ(kids.number(0, "k_l_active"), above / n);
    EXPECT_GT(kids.number(0, "k_l_mean"), 0);
  }

  // f(w) again (a part written after the plan above) from windows of the N_l, N_r series: 3000 samples of 0.1, so 10 is 30 windows of
  // 100, 300 the whole series, 1000 longer than it (left out).
  json fw = tinyBase(300);
  fw["observables"] = {{"n_lr", true}};
  writeJson(s.parts / "fw-w20.json",
            part("tiny fw", fw, json::array({{{"field", "scene.table_width"}, {"values", {20}}}}), 2,
                 {{"f_w_lengths", {10, 300, 1000}}}));
  out.clear();
  ASSERT_EQ(s.run("fw-w20", server.url(), &out), 0) << out;
  const sandpile::study::CsvTable windows = sandpile::study::readCsv((s.out / "fw-w20" / "f-w-length.csv").string());
  const sandpile::study::CsvTable fwChildren = sandpile::study::readCsv((s.out / "fw-w20" / "children.csv").string());
  ASSERT_EQ(windows.rows.size(), 4u);  // 2 children x 2 lengths
  ASSERT_EQ(fwChildren.rows.size(), 2u);
  for (std::size_t r = 0; r < windows.rows.size(); ++r) {
    const bool whole = windows.number(r, "length") == 300;
    EXPECT_EQ(windows.number(r, "window"), whole ? 3000 : 100);
    EXPECT_EQ(windows.number(r, "windows"), whole ? 1 : 30);
    EXPECT_EQ(windows.number(r, "scene.table_width"), 20);
    if (!whole) continue;
    // The whole series is the analysis' own f(w), to the digits children.csv keeps.
    const std::size_t c = windows.text(r, "job") == fwChildren.text(0, "job") ? 0 : 1;
    EXPECT_EQ(windows.text(r, "job"), fwChildren.text(c, "job"));
    EXPECT_NEAR(windows.number(r, "f_w"), fwChildren.number(c, "f_w"), 1e-12 * fwChildren.number(c, "f_w"));
    EXPECT_EQ(windows.number(r, "f_w_sd"), 0);
  }

  out.clear();
  ASSERT_EQ(s.report(&out), 0) << out;
  const std::string md = slurp(s.dir.path / "report.md");
  EXPECT_NE(md.find("generated by `sandpile-study report`"), std::string::npos);
  EXPECT_NE(md.find("| Fig. SD: f(w) against the length of the series at (20, 80) (not in the paper) | one length, 2e6 | "
                    "w = 20: "),
            std::string::npos)
      << md;
  EXPECT_NE(slurp(s.out / "fw-length.csv").find("\n20,300,2,2,"), std::string::npos) << slurp(s.out / "fw-length.csv");
  EXPECT_TRUE(fs::exists(s.out / "fw-length.svg"));
  EXPECT_NE(md.find("| §5.1: T_a at (H, T) = (20, 80)"), std::string::npos) << md;
  EXPECT_NE(md.find("w = 20: "), std::string::npos) << md;  // T_a at T = 80 of the tiny part
  EXPECT_NE(md.find("Table SM1"), std::string::npos);
  EXPECT_NE(md.find("Table SM2: the mode after the restart, C before the stop, at (80, 20, 2); windows centred at the "
                    "stop and restart | C 72 %, L or R 28 % (211 data) | C "),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("data)"), std::string::npos) << md;
  EXPECT_NE(md.find("not yet run (parts feed-T2-*)"), std::string::npos);
  EXPECT_NE(md.find("| `a2d-w20` | tiny a2D | successful | 4 of 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| sleeping, freezing | label |"), std::string::npos) << md;
  EXPECT_TRUE(fs::exists(s.out / "a2d.svg"));
  EXPECT_TRUE(fs::exists(s.out / "klw-T5-0.svg"));
  EXPECT_NE(slurp(s.out / "a2d.csv").find("\n20,5,"), std::string::npos);
  EXPECT_EQ(md.find("Not yet run"), std::string::npos);  // every part of the tiny study ran
}

TEST(Study, ABadPartIsRefusedWithTheFieldAndAStaleSweepIsSubmittedAgain) {
  Study s;
  writeJson(s.parts / "bad.json",
            part("bad", tinyBase(), json::array({{{"field", "scene.feed.interval"}, {"values", {-1}}}}), 1));
  writeJson(s.parts / "tiny.json",
            part("tiny", tinyBase(50), json::array({{{"field", "scene.feed.interval"}, {"values", {5}}}}), 1));
  fs::create_directories(s.state);
  std::ofstream(s.state / "tiny.sweep") << "0123456789abcdef0123456789abcdef\n";
  fs::create_directories(s.dir.path / "server");
  ServerProcess server(s.dir.path / "server");
  ASSERT_TRUE(server.started()) << server.log();
  std::string out;
  EXPECT_EQ(s.run("bad", server.url(), &out), 2);
  EXPECT_NE(out.find("grid[0].values[0]"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(s.out / "bad"));
  // A bad fetch.f_w_lengths is refused before anything is submitted, naming the field.
  for (const json& lengths : {json::array({0}), json::array(), json("1e6")}) {
    writeJson(s.parts / "badlen.json", part("bad lengths", tinyBase(50),
                                            json::array({{{"field", "scene.feed.interval"}, {"values", {5}}}}), 1,
                                            {{"f_w_lengths", lengths}}));
    out.clear();
    EXPECT_EQ(s.run("badlen", server.url(), &out), 2) << lengths;
    EXPECT_NE(out.find("badlen.json: fetch.f_w_lengths: "), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(s.state / "badlen.sweep"));
  }
  fs::remove(s.parts / "badlen.json");
  out.clear();
  EXPECT_EQ(s.run("no-such-part", server.url(), &out), 2);
  out.clear();
  EXPECT_EQ(s.run("../escape", server.url(), &out), 2);
  EXPECT_NE(out.find("letters, digits"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(s.run("tiny", server.url(), &out), 0) << out;
  EXPECT_NE(out.find("is not on this server; submitting again"), std::string::npos) << out;
  EXPECT_NE(slurp(s.state / "tiny.sweep"), "0123456789abcdef0123456789abcdef\n");
  out.clear();
  EXPECT_EQ(s.run("tiny", "http://127.0.0.1:1", &out), 0) << out;  // done: no server needed
  out.clear();
  ASSERT_EQ(s.report(&out), 0) << out;
  EXPECT_NE(slurp(s.dir.path / "report.md").find("Not yet run (`bash scripts/study.sh --commit PART`):\n\n- `bad`: bad\n"),
            std::string::npos);
}

// A part edited after its sweep was submitted is submitted again and its old sweep, still
// running, dismissed, instead of followed: the old sweep's results would go out under the new
// part's title. A state file naming a dismissed sweep is submitted again too.
TEST(Study, AnEditedPartOrADismissedSweepIsSubmittedAgain) {
  Study s;
  const json grid = json::array({{{"field", "scene.feed.interval"}, {"values", {5}}}});
  writeJson(s.parts / "tiny.json", part("tiny, long", tinyBase(1e5), grid, 1));
  fs::create_directories(s.dir.path / "server");
  ServerProcess server(s.dir.path / "server");
  ASSERT_TRUE(server.started()) << server.log();
  std::string out;
  // Submitted, then the tool is stopped (SIGTERM: 143) while the sweep runs: as soon as the
  // state file has both its lines (the sweep and its request's hash), not after a fixed time
  // (a sanitizer build on a loaded machine had not submitted within 3 s).
  const std::string state = (s.state / "tiny.sweep").string();
  EXPECT_EQ(runCommand("bash -c '" + kStudy + " run tiny --server " + server.url() + " --parts " + s.parts.string() +
                           " --out " + s.out.string() + " --state " + s.state.string() + " --poll 0.2 & p=$!; " +
                           "for i in $(seq 2400); do [ \"$(wc -l 2>/dev/null < " + state + ")\" = 2 ] && break; sleep 0.05; done; " +
                           "kill $p; wait $p'",
                       &out),
            143)
      << out;
  const std::string first = slurp(s.state / "tiny.sweep");
  ASSERT_EQ(first.size(), 32u + 1 + 16 + 1) << first;  // ID and request hash, a line each
  const std::string firstID = first.substr(0, 32);
  HttpClient http(server.url(), "");
  ASSERT_EQ(json::parse(http.get("/sweeps/" + firstID).body)["status"], "running");

  // Edited (a shorter run): a new sweep, the old one dismissed.
  writeJson(s.parts / "tiny.json", part("tiny", tinyBase(60), grid, 1));
  out.clear();
  ASSERT_EQ(s.run("tiny", server.url(), &out), 0) << out;
  EXPECT_NE(out.find("tiny.json changed since sweep " + firstID + " was submitted"), std::string::npos) << out;
  EXPECT_EQ(json::parse(http.get("/sweeps/" + firstID).body)["status"], "dismissed");
  const std::string second = slurp(s.state / "tiny.sweep");
  EXPECT_NE(second.substr(0, 32), firstID);
  EXPECT_NE(second.substr(33), first.substr(33));
  EXPECT_EQ(json::parse(slurp(s.out / "tiny" / "meta.json"))["sweep"], second.substr(0, 32));

  // A state file (of the older kind, without the request's hash) naming a sweep dismissed
  // before it finished: submitted again, not collected as dismissed.
  fs::remove(s.out / "tiny" / "meta.json");
  json slow = json::parse(slurp(s.parts / "tiny.json"))["sweep"];
  slow["base"]["run"]["duration"] = 1e5;
  const HttpResponse posted = http.post("/sweeps", slow.dump(), "application/json");
  ASSERT_EQ(posted.status, 201) << posted.body;
  const std::string dismissed = json::parse(posted.body)["sweepID"];
  ASSERT_EQ(http.del("/sweeps/" + dismissed).status, 200);
  std::ofstream(s.state / "tiny.sweep") << dismissed << " \r\n";  // trailing blanks are no part of the ID
  out.clear();
  ASSERT_EQ(s.run("tiny", server.url(), &out), 0) << out;
  EXPECT_NE(out.find("sweep " + dismissed + " was dismissed; submitting again"), std::string::npos) << out;
  EXPECT_EQ(json::parse(slurp(s.out / "tiny" / "meta.json"))["status"], "successful");
}

// The verdicts on results written by hand, whose answers are known.
// A finished part written by hand: meta.json (successful, `children` of them, an hour), its
// part.json, its results.csv and an empty children.csv.
void writeHandPart(const fs::path& dir, int children, const json& base, const json& grid, int replicas,
                   const std::string& results) {
  fs::create_directories(dir);
  writeJson(dir / "meta.json",
            {{"status", "successful"}, {"children", children}, {"successful", children}, {"cpu_seconds", 3600}});
  writeJson(dir / "part.json", part("hand", base, grid, replicas));
  std::ofstream(dir / "results.csv") << results;
  std::ofstream(dir / "children.csv") << "job,status\n";
}

void writeA2dPart(const fs::path& out, const std::string& name, double w,
                  const std::vector<std::array<double, 6>>& rows) {  // T, alpha, se, T_a, T_a se, f_w
  std::ostringstream csv;
  csv << "scene.feed.interval,alpha,alpha_stderr,T_a,T_a_stderr,f_w,f_w_stderr\n";
  for (const auto& r : rows) csv << r[0] << "," << r[1] << "," << r[2] << "," << r[3] << "," << r[4] << "," << r[5] << ",0.1\n";
  writeHandPart(out / name, 20, {{"scene", {{"table_width", w}}}, {"run", {{"duration", 10000}}}},
                json::array({{{"field", "scene.feed.interval"}, {"values", {1}}}}), 10, csv.str());
}

TEST(Study, ReportVerdictsFollowTheNumbers) {
  Study s;
  // w = 20 rises steeply below T = 10, w = 160 is flat and lower: the paper's trends.
  writeA2dPart(s.out, "a2d-w20", 20, {{1, -0.6, 0.05, 100, 10, 5}, {10, -1.3, 0.05, 6, 0.2, 5}, {80, -1.5, 0.05, 5.0, 0.1, 5}});
  writeA2dPart(s.out, "a2d-w160", 160, {{1, -1.5, 0.05, 100, 10, 30}, {5, -1.55, 0.05, 9, 1, 30}, {10, -1.6, 0.05, 6, 0.2, 30}, {80, -1.65, 0.05, 3.0, 0.1, 30}});
  std::string out;
  ASSERT_EQ(s.report(&out), 0) << out;
  const std::string md = slurp(s.dir.path / "report.md");
  auto row = [&](const std::string& start) {
    const std::size_t at = md.find("| " + start);
    return at == std::string::npos ? std::string() : md.substr(at, md.find('\n', at) - at);
  };
  // w = 20: slope -0.7 per decade of T below 10 (T = 1, 10), -0.22 above (T = 10, 80): steeper
  // by 0.48 +- 0.13 (T = 10 in both), beyond 2.32 errors (10 runs).
  const std::string rise = row("Fig. a2D: alpha increases drastically");
  EXPECT_NE(rise.find("w = 20: slope per decade of T below 10 -0.7 ± 0.071, above 10 -0.22 ± 0.078, steeper below by 0.48 ± 0.13"),
            std::string::npos)
      << rise;
  EXPECT_NE(rise.find("| agrees: 0.48 beyond 2 calibrated errors 0.3 (2.32 x 0.13, 10 runs) |"), std::string::npos) << rise;
  // Lower at larger w at every T, but by -1, -0.33 and -0.17 per decade at T = 1, 10, 80: one
  // slope over them, its error scaled by sqrt(chi2/dof), cannot exclude half the paper's effect.
  const std::string trend = row("Fig. a2D: alpha tends to decrease with w");
  EXPECT_NE(trend.find("one intercept per T: -0.5 ± 0.25 (chi2/dof 32); each T: T = 1: -1 ± 0.078 (z = -13, 2 widths)"),
            std::string::npos)
      << trend;
  EXPECT_NE(trend.find("| untestable: 0.5 within 2 calibrated errors 0.59"), std::string::npos) << trend;
  EXPECT_NE(row("Fig. a2D: for w = 160").find("over T = 1, 10, 80: 0.9 ± 0.071 against 0.15 ± 0.071 |"), std::string::npos)
      << md;
  EXPECT_NE(row("Fig. a2D: for w = 160").find("| agrees: 0.75 beyond 2 calibrated errors 0.23"), std::string::npos) << md;
  // Read as a range of T: w = 20's alpha(10) is 2.8 errors off alpha(80), beyond 2.32; w = 160's
  // alpha(5) 1.4 and alpha(1) 2.1, within, so w = 160 changes at no T.
  const std::string byT = row("Fig. a2D: for w = 160 the range in which alpha changes with T is small (read");
  EXPECT_NE(byT.find("(0: none): w = 160: 0; w = 20 over T = 1, 10, 80: 10 |"), std::string::npos) << byT;
  EXPECT_NE(byT.find("| agrees (ordinal"), std::string::npos) << byT;
  // T_a: 5.0 at w = 20 and 3.0 at w = 160: w = 160 is 1.5 beyond the tolerance of 0.5.
  const std::string ta = row("§5.1: T_a");
  EXPECT_NE(ta.find("| differs: w = 160: off by 2, beyond the tolerance 0.5 by 1.5 beyond 2 calibrated errors 0.23"),
            std::string::npos)
      << ta;
  EXPECT_NE(row("Fig. SD").find("(d log f / d log w over the T = 80 points: 0.86 ± 0.0098) "), std::string::npos) << md;
  EXPECT_NE(row("Fig. SD").find("| agrees: 0.86 beyond 2 calibrated errors"), std::string::npos) << md;
  // T* = T_a / f_w at T = 80: 1 at w = 20, 0.1 at w = 160.
  EXPECT_NE(slurp(s.out / "a2d.csv").find("\n160,1,-1.5,0.05,100,10,30,0.1,0.1,10,30,10000,a2d-w160"), std::string::npos)
      << slurp(s.out / "a2d.csv");
}

void writeFwPart(const fs::path& out, const std::string& name, double w, double f, double se, double duration,
                 int replicas = 2) {
  std::ostringstream csv;
  csv << "scene.table_width,f_w,f_w_stderr\n" << w << "," << f << "," << se << "\n";
  writeHandPart(out / name, replicas, {{"scene", {{"table_width", w}, {"feed", {{"interval", 80}}}}}, {"run", {{"duration", duration}}}},
                json::array({{{"field", "scene.table_width"}, {"values", {w}}}}), replicas, csv.str());
}

// T* = T_a / f(w) at T = 80 takes f(w) from the long fw-* series, as the paper's Fig. SD, when
// every width has one, and from the T = 80 points' own series otherwise: never of mixed lengths.
TEST(Study, TStarTakesTheLongSeriesFwWhenEveryWidthHasOne) {
  Study s;
  writeA2dPart(s.out, "a2d-w20", 20, {{1, -0.6, 0.05, 100, 10, 5}, {10, -1.3, 0.05, 6, 0.2, 5}, {80, -1.5, 0.05, 5.0, 0.1, 5}});
  writeA2dPart(s.out, "a2d-w160", 160, {{1, -1.5, 0.05, 100, 10, 30}, {80, -1.65, 0.05, 3.0, 0.1, 30}});
  writeFwPart(s.out, "fw-w20", 20, 8, 0.5, 1e6);
  std::string out;
  ASSERT_EQ(s.report(&out), 0) << out;
  // Only w = 20 has a long series: both widths keep their T = 80 points' f(w) (5 and 30), and
  // so does the Fig. SD row's verdict, which compares widths of one series length only.
  const std::string sd = s.reportRow("Fig. SD");
  EXPECT_NE(sd.find("long series (fw-*): w = 20: 8 ± 0.5 [series of 1e+06]; T = 80 points (a2d-*): w = 20: 5 ± 0.1 "
                    "[series of 1e+04]; w = 160: 30 ± 0.1 [series of 1e+04] (d log f / d log w over the T = 80 points"),
            std::string::npos)
      << sd;
  EXPECT_NE(slurp(s.out / "a2d.csv").find("\n160,1,-1.5,0.05,100,10,30,0.1,0.1,10,30,10000,a2d-w160"), std::string::npos)
      << slurp(s.out / "a2d.csv");
  EXPECT_NE(slurp(s.out / "a2d.csv").find("\n20,1,-0.6,0.05,100,10,5,0.1,1,1,5,10000,a2d-w20"), std::string::npos)
      << slurp(s.out / "a2d.csv");
  writeFwPart(s.out, "fw-w160", 160, 60, 2, 1e6);
  ASSERT_EQ(s.report(&out), 0) << out;
  const std::string csv = slurp(s.out / "a2d.csv");
  EXPECT_NE(csv.find("\n160,1,-1.5,0.05,100,10,30,0.1,0.05,20,60,1e+06,a2d-w160"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n20,1,-0.6,0.05,100,10,5,0.1,0.625,1.6,8,1e+06,a2d-w20"), std::string::npos) << csv;
  const std::string fw = s.reportRow("Fig. SD");
  const std::string md = slurp(s.dir.path / "report.md");
  EXPECT_NE(fw.find("w = 20: 8 ± 0.5 [series of 1e+06]; w = 160: 60 ± 2 [series of 1e+06]"), std::string::npos) << fw;
  // log10(60 / 8) / log10(8) = 0.97, its error from 0.5 / 8 and 2 / 60; 2 replicas: 13.97 errors.
  EXPECT_NE(fw.find("(d log f / d log w over the long series: 0.97 ± 0.034) "), std::string::npos) << fw;
  EXPECT_NE(fw.find("| agrees: 0.97 beyond 2 calibrated errors 0.48 (14 x 0.034, 2 runs) |"), std::string::npos) << fw;
  EXPECT_NE(md.find("; T* with f(w) of series of 1e+06)"), std::string::npos) << md;
}

// f(w) against the series length: w = 20 grows from 1e5 (21 ± 0.49 over 20 windows) to 1e6 (36 ±
// 1 over 2), z = 13; w = 160 does not (70 ± 1.1 to 71 ± 2, z = 0.44).
TEST(Study, FwLengthRowSaysWhereFwStillGrows) {
  Study s;
  const auto fwPart = [&](const std::string& name, double w, const std::string& rows) {
    writeFwPart(s.out, name, w, 1, 0.1, 1e6);
    std::ofstream(s.out / name / "f-w-length.csv") << "# units: length=sqrt(d/g)\njob,scene.table_width,length,window,windows,f_w,f_w_sd\n"
                                                   << rows;
  };
  fwPart("fw-w20", 20, "a,20,10000,10000,100,9,1\na,20,100000,100000,10,20,2\na,20,1000000,1000000,1,35,0\n"
                       "b,20,10000,10000,100,10,1\nb,20,100000,100000,10,22,2\nb,20,1000000,1000000,1,37,0\n");
  fwPart("fw-w160", 160, "a,160,100000,100000,10,70,5\na,160,1000000,1000000,1,69,0\n"
                         "b,160,100000,100000,10,70,5\nb,160,1000000,1000000,1,73,0\n");
  const std::string row = s.reportRow("Fig. SD: f(w) against the length");
  // w = 20 at 2e6: 36 x 2^0.234 = 42.3, beyond its error of 1; w = 160: 71 x 2^0.0062 = 71.3, within 2.
  EXPECT_NE(row.find("w = 20: 9.5 ± 0.079 [1e+04], 21 ± 0.49 [1e+05], 36 ± 1 [1e+06]; from 1e+05 to 1e+06: z = 13, as "
                     "length^0.23, so about 42.3 at 2e6; w = 160: 70 ± 1.1 [1e+05], 71 ± 2 [1e+06]; from 1e+05 to 1e+06: "
                     "z = 0.44, as length^0.0062, so about 71.3 at 2e6"),
            std::string::npos)
      << row;
  EXPECT_NE(row.find("| not in the paper; still growing over the last factor 4 of our length (z > 2) at w = 20; no "
                     "significant growth over the last factor 4 of our length at w = 160; f(w) at the paper's 2e6, by that "
                     "growth, within our error at w = 160; beyond our error at w = 20 (+18 %) |"),
            std::string::npos)
      << row;
  EXPECT_NE(slurp(s.out / "fw-length.csv").find("\n20,1e+06,2,2,36,1,fw-w20\n"), std::string::npos) << slurp(s.out / "fw-length.csv");
  // Without the files, the row says what to run.
  fs::remove(s.out / "fw-w20" / "f-w-length.csv");
  fs::remove(s.out / "fw-w160" / "f-w-length.csv");
  EXPECT_NE(s.reportRow("Fig. SD: f(w) against the length").find("| not yet run (parts fw-* with fetch.f_w_lengths) |"),
            std::string::npos);
}

// Fig. aTaTs: T* = T_a / f(w) at T = 80 is 1 at w = 20 and 0.1 at w = 160. alpha = -0.5 - 0.3
// log10(T / T*) at both widths falls on one line against T / T* (chi2 0) but not against T
// (an offset of 0.3, chi2/dof 14); the same alpha at the same T is the reverse (chi2/dof 9.3
// against T / T*). 8 points, 5 dof: within the errors up to chi2/dof 2.26, times 9/7 for
// errors from 10 runs each: 2.9.
TEST(Study, ATaTsVerdictWeighsTheResidualsByTheErrors) {
  const auto rows = [](double Tstar, double T_a, double f_w) {
    std::vector<std::array<double, 6>> out;
    for (const double T : {1.0, 5.0, 10.0, 80.0})
      out.push_back({T, -0.5 - 0.3 * std::log10(T / Tstar), 0.05, T_a, 0.1, f_w});
    return out;
  };
  Study s;
  writeA2dPart(s.out, "a2d-w20", 20, rows(1, 5, 5));
  writeA2dPart(s.out, "a2d-w160", 160, rows(0.1, 3, 30));
  std::string row = s.reportRow("Fig. aTaTs");
  EXPECT_NE(row.find("against T rms residual 0.19, chi2/dof 14; against T / T* rms residual "), std::string::npos) << row;
  EXPECT_NE(row.find("(5 dof; within the errors: chi2/dof up to 2.9; T* with f(w) of series of 1e+04)"), std::string::npos)
      << row;
  EXPECT_NE(row.find("| agrees: on T / T* the widths fall on one curve within their errors, against T they do not |"),
            std::string::npos)
      << row;
  writeA2dPart(s.out, "a2d-w160", 160, rows(1, 3, 30));  // alpha of w = 20's T
  row = s.reportRow("Fig. aTaTs");
  EXPECT_NE(row.find("chi2/dof 9.3 (5 dof"), std::string::npos) << row;
  EXPECT_NE(row.find("| differs: T / T* does not bring the widths closer than T, nor onto one curve within their errors |"),
            std::string::npos)
      << row;
  fs::remove_all(s.out / "a2d-w160");
  EXPECT_NE(s.reportRow("Fig. aTaTs").find("| not yet run (two widths with T = 80) |"), std::string::npos);
}

// Fig. SD: f(w) rising with w is the slope of log f against log w over every width. With a dip
// to w = 40 (8 ± 0.5 to 7.5 ± 0.5) and 60 ± 2 at w = 160 it is 1.1 ± 0.29 (scaled by
// sqrt(chi2/dof)): from 2 replicas (13.97 errors) it cannot exclude half of f ~ w, from 10
// (2.32 errors) it is beyond them. Falling with w, it differs.
TEST(Study, FigSdIsTheSlopeOfLogFOverEveryWidth) {
  Study s;
  writeFwPart(s.out, "fw-w20", 20, 8, 0.5, 1e6);
  writeFwPart(s.out, "fw-w40", 40, 7.5, 0.5, 1e6);
  writeFwPart(s.out, "fw-w160", 160, 60, 2, 1e6);
  std::string row = s.reportRow("Fig. SD: f(w), the standard");
  EXPECT_NE(row.find("(d log f / d log w over the long series: 1.1 ± 0.29) "), std::string::npos) << row;
  EXPECT_NE(row.find("| untestable: 1.1 within 2 calibrated errors 4 (14 x 0.29, 2 runs), half the paper's effect 0.5 not "
                     "excluded; about 14 runs would decide it |"),
            std::string::npos)
      << row;
  for (const auto& [name, w, f, se] : std::vector<std::tuple<std::string, double, double, double>>{
           {"fw-w20", 20, 8, 0.5}, {"fw-w40", 40, 7.5, 0.5}, {"fw-w160", 160, 60, 2}})
    writeFwPart(s.out, name, w, f, se, 1e6, 10);
  row = s.reportRow("Fig. SD: f(w), the standard");
  EXPECT_NE(row.find("| agrees: 1.1 beyond 2 calibrated errors 0.67 (2.32 x 0.29, 10 runs) |"), std::string::npos) << row;
  for (const auto& [name, w, f, se] : std::vector<std::tuple<std::string, double, double, double>>{
           {"fw-w20", 20, 8, 0.5}, {"fw-w40", 40, 5, 0.5}, {"fw-w160", 160, 3, 0.5}})
    writeFwPart(s.out, name, w, f, se, 1e6, 10);
  row = s.reportRow("Fig. SD: f(w), the standard");
  EXPECT_NE(row.find("| differs: "), std::string::npos) << row;
}

// Without w = 160 the rows about w = 160 name its parts as the ones still to run, not the
// widths that have run.
TEST(Study, ReportNamesOnlyThePartsStillToRun) {
  Study s;
  writeA2dPart(s.out, "a2d-w20", 20, {{1, -0.6, 0.05, 100, 10, 5}, {10, -1.3, 0.05, 6, 0.2, 5}, {80, -1.5, 0.05, 5.0, 0.1, 5}});
  writeA2dPart(s.out, "a2d-w40", 40, {{1, -0.7, 0.05, 100, 10, 8}, {10, -1.3, 0.05, 6, 0.2, 8}, {80, -1.5, 0.05, 5.0, 0.1, 8}});
  const std::string range = s.reportRow("Fig. a2D: for w = 160");
  EXPECT_NE(range.find("max - min of alpha over T: w = 20: 0.9; w = 40: 0.8"), std::string::npos) << range;
  EXPECT_NE(range.find("| not yet run (parts a2d-w160-*) |"), std::string::npos) << range;
}

// A part that prepared the piles of a width (piles-w160) is among the runs behind the a2D
// rows, and in their core-hours, once a part of that width is: not before.
TEST(Study, APilePartCountsBehindTheA2dRowsOfItsWidth) {
  Study s;
  writeA2dPart(s.out, "a2d-w20", 20, {{1, -0.6, 0.05, 100, 10, 5}, {10, -1.3, 0.05, 6, 0.2, 5}, {80, -1.5, 0.05, 5.0, 0.1, 5}});
  writeHandPart(s.out / "piles-w160", 10, {{"scene", {{"table_width", 160}}}, {"run", {{"duration", 100}}}},
                json::array({{{"field", "scene.feed.interval"}, {"values", {80}}}}), 10,
                "scene.feed.interval,alpha,alpha_stderr\n80,-1,0.5\n");
  const std::string before = s.reportRow("Fig. a2D: alpha increases drastically");
  EXPECT_EQ(before.find("piles-w160"), std::string::npos) << before;
  EXPECT_NE(before.find("(1 core-h in all)"), std::string::npos) << before;
  writeA2dPart(s.out, "a2d-w160-T80", 160, {{80, -1.65, 0.05, 3.0, 0.1, 30}});
  const std::string after = s.reportRow("Fig. a2D: alpha increases drastically");
  EXPECT_NE(after.find("`piles-w160`: 1 point x 10 replicas x 100 [sqrt(d/g)], 1.00 core-h"), std::string::npos) << after;
  EXPECT_NE(after.find("(3 core-h in all)"), std::string::npos) << after;
}

// The feed cases from one part each (feed-T80-centre, -uniform, -excluded) are read together.
TEST(Study, FeedCasesFromOnePartEachAreReadTogether) {
  Study s;
  // One hand-written part per case at feed interval T: x_f = 0, A and B with these alphas (+- 0.05).
  const auto writeCases = [&](int T, double centre, double uniform, double excluded) {
    for (const auto& [position, alpha] : std::vector<std::pair<std::string, double>>{
             {"centre", centre}, {"uniform", uniform}, {"excluded", excluded}}) {
      std::ostringstream csv;
      csv << "scene.feed.position,alpha,alpha_stderr\n" << position << "," << alpha << ",0.05\n";
      writeHandPart(s.out / ("feed-T" + std::to_string(T) + "-" + position), 10,
                    {{"scene", {{"table_width", 80}, {"feed", {{"interval", T}}}}}},
                    json::array({{{"field", "scene.feed.position"}, {"values", {position}}}}), 10, csv.str());
    }
  };
  writeCases(80, -1.5, -1.52, -1.2);
  const std::string a = s.reportRow("Figs. dwdl1/dwdl2: case A (uniform x_f) has the exponent of x_f = 0 at (80, 100, 80)");
  EXPECT_NE(a.find("x_f = 0: -1.5 ± 0.05; A: -1.52 ± 0.05 (z = -0.28)"), std::string::npos) << a;
  EXPECT_NE(a.find("`feed-T80-{centre,excluded,uniform}`: 1 point x 10 replicas x 100 [sqrt(d/g)] each, 3.00 core-h"),
            std::string::npos)
      << a;
  EXPECT_NE(a.find("| agrees: off by 0.02 within 2 calibrated errors 0.16 (2.32 x 0.071, 10 runs) < half the paper's effect 0.25 |"),
            std::string::npos)
      << a;
  const std::string b = s.reportRow("Figs. dwdl1/dwdl2: case B (w_e = 10) has the same exponent as x_f = 0 at (80, 100, 80)");
  EXPECT_NE(b.find("B: -1.2 ± 0.05 (z = 4.2)"), std::string::npos) << b;
  EXPECT_NE(b.find("| differs: off by 0.3 beyond 2 calibrated errors 0.16 (2.32 x 0.071, 10 runs) |"), std::string::npos) << b;

  // At T = 2 the other sides: A 0.2 below x_f = 0 (z = -2.8, "lower"), B 0.5 below (smaller, as
  // the paper has it).
  writeCases(2, -1.0, -1.2, -1.5);
  const std::string a2 = s.reportRow("Figs. dwdl1/dwdl2: case A (uniform x_f) has the exponent of x_f = 0 at (80, 100, 2)");
  EXPECT_NE(a2.find("x_f = 0: -1 ± 0.05; A: -1.2 ± 0.05 (z = -2.8)"), std::string::npos) << a2;
  EXPECT_NE(a2.find("| differs: off by 0.2 beyond 2 calibrated errors 0.16 (2.32 x 0.071, 10 runs) |"), std::string::npos) << a2;
  const std::string b2 = s.reportRow("Figs. dwdl1/dwdl2: case B (w_e = 10) has a smaller exponent than x_f = 0 at (80, 100, 2)");
  EXPECT_NE(b2.find("B: -1.5 ± 0.05 (z = -7.1)"), std::string::npos) << b2;
  EXPECT_NE(b2.find("| agrees: 0.5 beyond 2 calibrated errors 0.16 (2.32 x 0.071, 10 runs) |"), std::string::npos) << b2;
}

// The runs behind a result: parts of one shape whose names differ after their last '-' are one
// entry, in natural order (T5 before T10); a part of another shape, or of another stem, is its own.
TEST(Study, RunsOfGroupsPartsOfOneShape) {
  const auto part = [](const std::string& name, int points, int replicas, double duration, double seconds) {
    sandpile::study::Part p;
    p.name = name;
    p.part = {{"sweep", {{"replicas", replicas}, {"base", {{"run", {{"duration", duration}}}}}}}};
    p.results.rows.resize(points);
    p.meta = {{"cpu_seconds", seconds}};
    return p;
  };
  const std::vector<sandpile::study::Part> parts = {
      part("a2d-w80-T10", 1, 10, 1e4, 1800), part("a2d-w80-T5", 1, 10, 1e4, 3600), part("a2d-w80-T2", 1, 16, 1e4, 36),
      part("a2d-w20", 7, 10, 1e4, 720), part("a2d-w160-T80", 1, 10, 1e4, 7200), part("solo", 1, 1, 100, 0)};
  std::vector<const sandpile::study::Part*> all;
  for (const auto& p : parts) all.push_back(&p);
  EXPECT_EQ(sandpile::study::runsOf(all),
            "`a2d-w20`: 7 points x 10 replicas x 10000 [sqrt(d/g)], 0.20 core-h; "
            "`a2d-w80-T2`: 1 point x 16 replicas x 10000 [sqrt(d/g)], 0.01 core-h; "
            "`a2d-w80-{T5,T10}`: 1 point x 10 replicas x 10000 [sqrt(d/g)] each, 1.50 core-h; "
            "`a2d-w160-T80`: 1 point x 10 replicas x 10000 [sqrt(d/g)], 2.00 core-h; "
            "`solo`: 1 point x 1 replica x 100 [sqrt(d/g)], 0.00 core-h");
  EXPECT_EQ(sandpile::study::runsOf({}), "");
}

// A w = 160 run at a subset of T is compared with each smaller width over the T both have:
// w = 20 rises by 0.7 from T = 5 to T = 1, which w = 160 does not have, and is flat from 5 to
// 80 (range 0.1), so w = 160's range of 0.3 over T = 5, 10, 80 is not the smaller one.
TEST(Study, W160RangeIsComparedOverTheTItHas) {
  Study s;
  writeA2dPart(s.out, "a2d-w20", 20,
               {{1, -0.6, 0.05, 100, 10, 5}, {5, -1.3, 0.05, 9, 1, 5}, {10, -1.35, 0.05, 6, 0.2, 5}, {80, -1.4, 0.05, 5.0, 0.1, 5}});
  writeA2dPart(s.out, "a2d-w160", 160, {{5, -1.2, 0.05, 9, 1, 30}, {10, -1.35, 0.05, 6, 0.2, 30}, {80, -1.5, 0.05, 3.0, 0.1, 30}});
  const std::string range = s.reportRow("Fig. a2D: for w = 160");
  // Each range's error from its two points: sqrt(0.05^2 + 0.05^2) = 0.071; w = 20's less w = 160's
  // -0.2 ± 0.1, which with 2.32 errors excludes half the paper's effect (0.25).
  EXPECT_NE(range.find("w = 20 against w = 160 over T = 5, 10, 80: 0.1 ± 0.071 against 0.3 ± 0.071 |"), std::string::npos)
      << range;
  EXPECT_NE(range.find("| differs: w = 20: -0.2 + 2 calibrated errors 0.23 (2.32 x 0.1, 10 runs) below half the paper's effect 0.25 |"),
            std::string::npos)
      << range;
  // Read as a range of T: w = 160's alpha(5) is 4.2 errors off alpha(80) and alpha(10) 2.1 (within
  // 2.32), w = 20's at no T of 5, 10.
  const std::string byT = s.reportRow("Fig. a2D: for w = 160 the range in which alpha changes with T is small (read");
  EXPECT_NE(byT.find("w = 160: 5; w = 20 over T = 5, 10, 80: 0 |"), std::string::npos) << byT;
  EXPECT_NE(byT.find("| differs (ordinal): alpha changes up to as large a T at w = 20 |"), std::string::npos) << byT;
}

// What T_a is made of, from children written by hand: at w = 20 runs per grain 1.9, 2, 2.1
// and T_a 4, 4.2, 3.8; at w = 80 runs per grain 2.9, 3, 3.1 and T_a 2.8, 2.6, 3.0 (8000 time
// units at T = 80: 100 grains). T_a pooled over the runs: 3.997 +- 0.118 and 2.802 +- 0.117.
// Active time per grain 7.99 +- 0.23 and 8.41 +- 0.46: z = 0.81;
// runs per grain 2 and 3 +- 0.058 each: z = 12. The same w = 20 sampled every 1: T_a 6 +- 0.12.
TEST(Study, LifetimeMakeupSplitsTaIntoActiveTimeAndRuns) {
  Study s;
  auto write = [&](const std::string& name, double w, const std::vector<std::array<double, 2>>& children, double dt_s = 0.1) {
    fs::create_directories(s.out / name);
    writeJson(s.out / name / "meta.json", {{"status", "successful"}, {"children", 3}, {"successful", 3}, {"cpu_seconds", 60}});
    writeJson(s.out / name / "part.json",
              part("hand", {{"scene", {{"table_width", w}, {"feed", {{"height", 20}, {"interval", 80}}}}}, {"run", {{"duration", 8000}, {"sample_interval", dt_s}}}},
                   json::array({{{"field", "scene.pile.preparation"}, {"values", {"fed"}}}}), 3));
    std::ofstream(s.out / name / "results.csv") << "scene.pile.preparation,alpha,alpha_stderr\nfed,-1.3,0.1\n";
    std::ofstream csv(s.out / name / "children.csv");
    csv << "# hand\njob,status,scene.pile.preparation,T_a,T_a_runs,T_a_deflickered\n";
    for (const auto& c : children) csv << "j,successful,fed," << c[0] << "," << c[1] << ",6\n";
  };
  write("pile-state-w20-T80", 20, {{4.0, 190}, {4.2, 200}, {3.8, 210}});
  write("pile-state-w80-T80", 80, {{2.8, 290}, {2.6, 300}, {3.0, 310}});
  write("ta-hand", 20, {{6.0, 130}, {6.2, 130}, {5.8, 130}}, 1.0);  // the same w, sampled every 1
  std::string out;
  ASSERT_EQ(s.report(&out), 0) << out;
  const std::string md = slurp(s.dir.path / "report.md");
  const std::size_t at = md.find("| §5.1: what T_a at (20, 80) is made of, by w and sample interval dt_s");
  ASSERT_NE(at, std::string::npos) << md;
  const std::string row = md.substr(at, md.find('\n', at) - at);
  EXPECT_NE(row.find("w = 20, dt_s 0.1 (3 series): T_a 4 ± 0.12 = active time per grain 7.99 ± 0.23 / runs per grain 2 ± 0.058"),
            std::string::npos) << row;
  EXPECT_NE(row.find("w = 80, dt_s 0.1 (3 series): T_a 2.8 ± 0.12 = active time per grain 8.41 ± 0.46"), std::string::npos) << row;
  EXPECT_NE(row.find("at dt_s 0.1: T_a: depends on w (largest pairwise z = 7.2); active time per grain: no significant dependence on w "
                     "(largest pairwise z = 0.81), runs per grain: "
                     "depends on w (largest pairwise z = 12)"),
            std::string::npos) << row;
  EXPECT_NE(row.find("w = 20: T_a from dt_s 0.1 to 1 goes 4 ± 0.12 to 6 ± 0.12 (z = 12)"), std::string::npos) << row;
  // The T_a rows, one per sample interval, judge every fed child at (w, 20, 80): at 0.1, w = 80's
  // 2.8 ± 0.12 (jackknifed over its 3 series) is 1.7 beyond the tolerance, beyond 4.53 errors.
  std::string ta = s.reportRow("§5.1: T_a at (H, T) = (20, 80) is around 5.0 for every w (k_a = 0.05), sampled every 0.1");
  EXPECT_NE(ta.find("| w = 20: 4 ± 0.12 [3 series]; w = 80: 2.8 ± 0.12 [3 series] |"), std::string::npos) << ta;
  EXPECT_NE(ta.find("| differs: w = 80: off by 2.2, beyond the tolerance 0.5 by 1.7 beyond 2 calibrated errors 0.54 (4.53 x "
                    "0.12, 3 runs) |"),
            std::string::npos)
      << ta;
  // a2d-* points at T = 80 without children rows stand in only where no fed child is: here
  // both widths have children, which keep the row.
  writeA2dPart(s.out, "a2d-w20", 20, {{80, -1.4, 0.1, 3.8, 0.1, 5}});
  writeA2dPart(s.out, "a2d-w80", 80, {{80, -1.5, 0.1, 3.7, 0.1, 9}});
  EXPECT_EQ(s.reportRow("§5.1: T_a at (H, T) = (20, 80) is around 5.0 for every w (k_a = 0.05), sampled every 0.1"), ta);
  // Sampled every 1: w = 20's 6 ± 0.12 is 0.5 beyond the tolerance, within 4.53 errors (0.52)
  // that are above half the effect (0.5): untestable; w = 80's 5.5 ± 0.058 agrees.
  write("ta-hand80", 80, {{5.4, 130}, {5.6, 130}, {5.5, 130}}, 1.0);
  ta = s.reportRow("§5.1: T_a at (H, T) = (20, 80) is around 5.0 for every w (k_a = 0.05), sampled every 1");
  EXPECT_NE(ta.find("| w = 20: 6 ± 0.12 [3 series]; w = 80: 5.5 ± 0.058 [3 series] |"), std::string::npos) << ta;
  EXPECT_NE(ta.find("| untestable at w = 20; about "), std::string::npos) << ta;
  // Only the intervals measured have rows.
  EXPECT_EQ(s.reportRow("§5.1: T_a at (H, T) = (20, 80) is around 5.0 for every w (k_a = 0.05), sampled every 0.5"), "");
}

// The mode memory's rows from 4 runs of 10 stops each (mode-memory.csv by job): SM1's same
// 5, 6, 7, 6 of 10 is 0.6 ± 0.041 between the runs (0.077 if every stop were independent),
// 0.02 off the paper's 0.58 within 3.31 errors of it and the paper's combined: agrees. C is
// the mode before 40 of the 80 stops in every run alike: 0.5 ± 0, which excludes half the
// paper's 0.60 - 1/2: differs.
// A mode-memory part of the jobs `from` to `to` - 1 of four whose SM1 "same" counts are 5, 6, 7, 6
// of 10 stops each.
void writeMemoryPart(const fs::path& dir, int from, int to) {
  fs::create_directories(dir);
  writeJson(dir / "meta.json", {{"status", "successful"}, {"children", to - from}, {"successful", to - from}, {"cpu_seconds", 60}});
  writeJson(dir / "part.json", part("hand", {{"scene", {{"table_width", 80}}}, {"run", {{"duration", 1000}}}}, json::array(), to - from));
  std::ofstream(dir / "results.csv") << "replicas\n" << to - from << "\n";
  std::ofstream(dir / "children.csv") << "job,status\n";
  std::ofstream csv(dir / "mode-memory.csv");
  csv << "job,table,before,after,count,total,fraction,stderr\n";
  const int same[] = {5, 6, 7, 6};
  for (int j = from; j < to; ++j) {
    const std::string job = std::string("j") + std::to_string(j);
    csv << job << ",SM1,L or R,same," << same[j] << ",10,0,0\n" << job << ",SM1,L or R,C," << 10 - same[j] << ",10,0,0\n"
        << job << ",SM1,L or R,contrary,0,10,0,0\n" << job << ",SM2,C,C,7,10,0,0\n" << job << ",SM2,C,L or R,3,10,0,0\n";
  }
}

// A continuation part (more replicas of the same sweep) is pooled with the first: the same four
// jobs split over two parts give the rows of one part of four.
TEST(Study, ModeMemoryContinuationsArePooled) {
  Study s;
  writeMemoryPart(s.out / "mode-memory-w80-T2", 0, 2);
  writeMemoryPart(s.out / "mode-memory-w80-T2-b", 2, 4);
  writeMemoryPart(s.out / "mode-memory-w80-T2-c", 1, 4);  // 3 replicas: another sweep, left out
  const std::string sm1 = s.reportRow("Table SM1: the mode after the restart, L or R before the stop, at (80, 20, 2) |");
  EXPECT_NE(sm1.find("| same 0.6 ± 0.041 (within the runs 0.077), C 0.4 ± 0.041 (within the runs 0.077), contrary 0 ± 0 (40 "
                     "data, 4 runs) |"),
            std::string::npos)
      << sm1;
  EXPECT_NE(sm1.find("`mode-memory-w80-T2`"), std::string::npos) << sm1;
  EXPECT_NE(sm1.find("`mode-memory-w80-T2-b`"), std::string::npos) << sm1;
  EXPECT_EQ(sm1.find("`mode-memory-w80-T2-c`"), std::string::npos) << sm1;
  EXPECT_NE(slurp(s.dir.path / "report.md").find("Left out, their sweep or their table's columns not `mode-memory-w80-T2`'s: `mode-memory-w80-T2-c`."),
            std::string::npos);
}

TEST(Study, ModeMemoryRowsTakeTheirErrorsBetweenRuns) {
  Study s;
  writeMemoryPart(s.out / "mode-memory-w80-T2", 0, 4);
  const std::string sm1 = s.reportRow("Table SM1: the mode after the restart, L or R before the stop, at (80, 20, 2) |");
  EXPECT_NE(sm1.find("| same 0.6 ± 0.041 (within the runs 0.077), C 0.4 ± 0.041 (within the runs 0.077), contrary 0 ± 0 (40 "
                     "data, 4 runs) |"),
            std::string::npos)
      << sm1;
  EXPECT_NE(sm1.find("| agrees at all 3 |"), std::string::npos) << sm1;
  const std::string share = s.reportRow("§4.3: the competitive mode appears more frequently than L or R (before the stop, at (80, 20, 2)) |");
  EXPECT_NE(share.find("| C before the stop in 40 of 80 = 0.5 ± 0 (4 runs) |"), std::string::npos) << share;
  EXPECT_NE(share.find("| differs: 0 + 2 calibrated errors 0 "), std::string::npos) << share;
  // The closing note counts them against the verdicts before, read from verdicts-before.csv.
  std::ofstream(s.out / "verdicts-before.csv") << "key,verdict,rule\nsm1,differs,the old rule\n";
  std::string out;
  ASSERT_EQ(s.report(&out), 0) << out;
  const std::string md = slurp(s.dir.path / "report.md");
  EXPECT_NE(md.find("1 differ, 0 untestable, of 1. After, on the same rows: 1 agree, 0 differ, 0 untestable, of 1;"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- Table SM1: the mode after the restart, L or R before the stop, at (80, 20, 2): differs → **agrees**. "
                    "Before: the old rule. Now: agrees at all 3"),
            std::string::npos)
      << md;
}

// alpha_K - alpha at small T is paired: each replica's own difference, 0.3 ± 0.0082 over 4
// replicas, against alpha_K and alpha each ± 0.05: beyond 3.31 errors, it differs.
TEST(Study, AlphaKRowPairsEachReplicasExponents) {
  Study s;
  const fs::path dir = s.out / "a2d-w80-T2";
  fs::create_directories(dir);
  writeJson(dir / "meta.json", {{"status", "successful"}, {"children", 4}, {"successful", 4}, {"cpu_seconds", 60}});
  writeJson(dir / "part.json", part("hand", {{"scene", {{"table_width", 80}, {"feed", {{"interval", 2}}}}}, {"run", {{"duration", 10000}}}},
                                    json::array(), 4));
  std::ofstream(dir / "results.csv") << "alpha,alpha_stderr,alpha_K,alpha_K_stderr\n-1,0.05,-0.7,0.05\n";
  std::ofstream(dir / "children.csv") << "job,status,alpha,alpha_stderr,alpha_K\na,successful,-1.0,0.2,-0.72\n"
                                         "b,successful,-1.1,0.2,-0.78\nc,successful,-0.9,0.2,-0.6\nd,successful,-1.0,0.2,-0.7\n";
  const std::string row = s.reportRow("§4.1: for small T the exponents of x_top and K are about equal");
  EXPECT_NE(row.find("T = 2: alpha_K -0.7 ± 0.05, alpha -1 ± 0.05, alpha_K - alpha 0.3 ± 0.0082 (paired over 4 runs)"),
            std::string::npos)
      << row;
  EXPECT_NE(row.find("| differs: T = 2: off by 0.3 beyond 2 calibrated errors 0.027 (3.31 x 0.0082, 4 runs) |"), std::string::npos) << row;
}

// A klw part with each run's k_l mean and share above k_a in children.csv (fetch.k_l_summary)
// and no series: w = 20's means 1.0, 1.1, 1.2 and w = 160's 0.10, 0.11, 0.12 give log 10 ±
// 0.074 (each mean's relative error 0.0525 combined), beyond 4.53 errors: agrees, "clearly
// smaller"; the row's key is its part's suffix.
TEST(Study, KlwRowReadsTheChildrensKlMeans) {
  Study s;
  const fs::path dir = s.out / "klw-T5-fed10";
  fs::create_directories(dir);
  writeJson(dir / "meta.json", {{"status", "successful"}, {"children", 6}, {"successful", 6}, {"cpu_seconds", 60}});
  writeJson(dir / "part.json", part("hand", {{"scene", {{"feed", {{"interval", 5}}}, {"pile", {{"preparation", "fed"}}}}},
                                            {"run", {{"duration", 10000}}}},
                                    json::array({{{"field", "scene.table_width"}, {"values", {20, 160}}}}), 3));
  std::ofstream(dir / "results.csv") << "scene.table_width\n20\n160\n";
  std::ofstream(dir / "children.csv") << "job,status,scene.table_width,scene.pile.preparation,k_l_mean,k_l_active\n"
                                         "a,successful,20,fed,1.0,0.5\nb,successful,20,fed,1.1,0.6\nc,successful,20,fed,1.2,0.7\n"
                                         "d,successful,160,fed,0.10,0.1\ne,successful,160,fed,0.11,0.1\nf,successful,160,fed,0.12,0.1\n";
  const std::string row = s.reportRow("Figs. klw160/klw020: k_l at (160, 20, 5) is clearly smaller than at (20, 20, 5) (fed piles)");
  EXPECT_NE(row.find("mean k_l over a series: w = 160 0.11 ± 0.0058, w = 20 1.1 ± 0.058 (ratio 0.1); fraction of samples with "
                     "k_l > k_a: 0.1 ± 0 and 0.6 ± 0.058 [fed piles]; log(k_l(20) / k_l(160)) 2.3 ± 0.074"),
            std::string::npos)
      << row;
  EXPECT_NE(row.find("| agrees: 2.3 beyond 2 calibrated errors 0.34"), std::string::npos) << row;
}

// Two fed piles (fed at T = 2 and at T = 20): rows named by the grid's leaf field; alpha and
// T_a agree, f_w is 5 standard errors off.
TEST(Study, PileStateComparesTwoFedPiles) {
  Study s;
  const std::string name = "pile-state-w20-T80-feed";
  fs::create_directories(s.out / name);
  writeJson(s.out / name / "meta.json", {{"status", "successful"}, {"children", 20}, {"successful", 20}, {"cpu_seconds", 600}});
  writeJson(s.out / name / "part.json",
            part("hand", {{"scene", {{"table_width", 20}, {"feed", {{"height", 20}, {"interval", 80}}}, {"pile", {{"preparation", "fed"}}}}},
                          {"run", {{"duration", 10000}}}},
                 json::array({{{"field", "scene.pile.feed_interval"}, {"values", {2, 20}}}}), 10));
  std::ofstream(s.out / name / "results.csv")
      << "scene.pile.feed_interval,alpha,alpha_stderr,T_a,T_a_stderr,f_w,f_w_stderr\n"
         "2,-1.3,0.1,3.8,0.2,2.0,0.1\n20,-1.4,0.1,3.9,0.2,2.5,0.0\n";
  std::ofstream(s.out / name / "children.csv") << "job,status\n";
  std::string out;
  ASSERT_EQ(s.report(&out), 0) << out;
  const std::string md = slurp(s.dir.path / "report.md");
  EXPECT_NE(md.find("| Pile state: the statistics at (20, 20, 80) do not depend on how the initial pile was built "
                    "(pile.feed_interval 2 vs pile.feed_interval 20) | (not in the paper: its runs start from fed piles) | "
                    "alpha: pile.feed_interval 2 -1.3 ± 0.1, pile.feed_interval 20 -1.4 ± 0.1 (z = -0.71); T_a: pile.feed_interval 2 "
                    "3.8 ± 0.2, pile.feed_interval 20 3.9 ± 0.2 (z = 0.35); f_w: pile.feed_interval 2 2 ± 0.1, "
                    "pile.feed_interval 20 2.5 ± 0 (z = 5) |"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| depends on the pile for f_w |"), std::string::npos) << md;
}

// alpha's error by repetition: three independent sets at (80, 20, 80) from fed piles, 10 runs
// each. -1.6, -1.4, -1.5 +- 0.05: chi2 = 2 x 2^2 = 8 on 2 dof, beyond (2 + 4) 9 / 7 = 7.7, so
// the errors are understated. -1.55, -1.45, -1.5: chi2 2, within. A part of other series
// lengths at the same point is not a set.
TEST(Study, AlphaErrorIsTestedByIndependentSets) {
  for (const bool spread : {true, false}) {
    Study s;
    const std::string low = spread ? "-1.6" : "-1.55", high = spread ? "-1.4" : "-1.45";
    const json fed = {{"scene", {{"table_width", 80}, {"feed", {{"height", 20}, {"interval", 80}}}, {"pile", {{"preparation", "fed"}}}}},
                      {"run", {{"duration", 10000}, {"transient", 1000}}}};
    const json one = json::array({{{"field", "scene.feed.interval"}, {"values", {80}}}});
    auto alphaRow = [](const std::string& a) { return "scene.feed.interval,alpha,alpha_stderr\n80," + a + ",0.05\n"; };
    writeHandPart(s.out / "a2d-w80-T80", 10, fed, one, 10, alphaRow(low));
    writeHandPart(s.out / "replicate-w80-T80", 10, fed, one, 10, alphaRow("-1.5"));
    json base = fed;
    base["scene"].erase("pile");
    writeHandPart(s.out / "pile-state-w80-T80", 20, base,
                  json::array({{{"field", "scene.pile.preparation"}, {"values", {"lattice", "fed"}}}}), 10,
                  "scene.pile.preparation,alpha,alpha_stderr\nlattice,-3,0.05\nfed," + high + ",0.05\n");
    json shorter = fed;
    shorter["run"]["duration"] = 2000;
    writeHandPart(s.out / "replicate-w80-T80-short", 10, shorter, one, 10, alphaRow("-9"));
    std::string out;
    ASSERT_EQ(s.report(&out), 0) << out;
    const std::string md = slurp(s.dir.path / "report.md");
    const std::size_t at = md.find("| alpha's error at (80, 20, 80)");
    ASSERT_NE(at, std::string::npos) << md;
    const std::string row = md.substr(at, md.find('\n', at) - at);
    // The lattice point is not a fed set: it would add (3 - 1.5)^2 / 0.05^2 = 900 to chi2.
    EXPECT_NE(row.find("`pile-state-w80-T80` " + high + " ± 0.05 [10 runs]"), std::string::npos) << row;
    // Understated, the mean's error is scaled by sqrt(chi2 / dof) = 2, and the scatter is
    // sqrt(8 / (2 x 9 / 7)) = 1.76 times what the errors say.
    EXPECT_NE(row.find(spread ? "weighted mean -1.5 ± 0.029 (± 0.058 from the sets' scatter), chi2 8 on 2 dof"
                              : "weighted mean -1.5 ± 0.029, chi2 2 on 2 dof"),
              std::string::npos)
        << row;
    EXPECT_NE(row.find(spread ? "| understated: chi2 8 beyond its bound 7.7; the sets scatter about 1.8 times what their errors "
                                "say (sqrt of chi2 over its mean 2.6) |"
                              : "| hold: chi2 2 within its bound 7.7 (3 sets) |"),
              std::string::npos)
        << row;
  }
}

// A child's cost: its wall seconds; resumed at step 750 of 1000, its step loop (run_seconds
// for the last 250 steps) is scaled to all 1000: 10 + 8 (4 - 1) = 34 s.
TEST(Study, ResumedChildCostIsScaledToAllItsSteps) {
  int estimated = 0, unknown = 0;
  EXPECT_EQ(sandpile::resultSeconds({{"wall_seconds", 10.0}, {"run_seconds", 8.0}}, estimated, unknown), 10.0);
  const json resumed = {{"wall_seconds", 10.0}, {"run_seconds", 8.0}, {"resumed", true}, {"steps", 1000}, {"resumed_from_step", 750}};
  EXPECT_DOUBLE_EQ(sandpile::resultSeconds(resumed, estimated, unknown), 34.0);
  json older = resumed;
  older.erase("resumed_from_step");
  EXPECT_EQ(sandpile::resultSeconds(older, estimated, unknown), 10.0);
  EXPECT_EQ(estimated, 1);
  EXPECT_EQ(unknown, 1);
}

}  // namespace
