// The sweep routes of the real sandpile-server (api/openapi.yaml): a bad grid is refused
// whole with each error's grid position and nothing is stored; a dry run costs and stores
// nothing; the CPU-hour cap refuses with the estimate; a small sweep runs to success and
// serves its table (JSON, CSV), its children (GET /jobs?sweep=) and its plots (SVG).
#include <gtest/gtest.h>

#include <sstream>
#include <nlohmann/json.hpp>

#include "http_curl.h"
#include "server_harness.h"
#include "test_support.h"

namespace {

using namespace sandpile::test::http;
using sandpile::test::ServerProcess;
using sandpile::test::TempDir;

json tinySweep(int replicas = 2) {
  return {{"base",
           {{"scene", {{"table_width", 8}, {"pile", {{"settle_time", 20}}}}},
            {"run", {{"duration", 40}, {"transient", 10}, {"seed", 3}}},
            {"analysis", {{"spectrum", {{"segment_length", 20}}}, {"fit", {{"f_lo", 0.1}, {"f_hi", 2}}}}}}},
          {"grid", {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}},
          {"replicas", replicas}};
}

HttpResult postSweep(const std::string& url, const TempDir& dir, const json& body,
                     const std::string& query = "") {
  static int counter = 0;
  const fs::path file = dir.path / ("sweep" + std::to_string(counter++) + ".json");
  std::ofstream(file) << body.dump();
  return postFileTo(url + "/sweeps" + query, file);
}

TEST(SweepServer, RefusesBadGridsAndOverCapSweepsStoringNothing) {
  TempDir dir;
  ServerProcess server(dir.path, {"--max-sweep-cpu-hours", "1e-6"});
  ASSERT_TRUE(server.started()) << server.log();
  json bad = tinySweep();
  bad["grid"][0]["values"] = {2, -1};
  HttpResult r = postSweep(server.url(), dir, bad);
  expectProblem(r, 422, "sweep-validation", "bad grid value");
  const json errors = r.document()["errors"];
  ASSERT_EQ(errors.size(), 1u) << r.body;
  EXPECT_EQ(errors[0]["path"], "grid[0].values[1]");
  EXPECT_EQ(errors[0]["value"], "-1");
  EXPECT_EQ(errors[0]["allowed"], "(0, 1e+07]");

  r = postSweep(server.url(), dir, tinySweep());
  expectProblem(r, 422, "resource-cap", "over the CPU-hour cap");
  EXPECT_NE(r.document().value("detail", "").find("CPU hours"), std::string::npos) << r.body;
  EXPECT_GT(r.document()["sweep_estimate"]["particle_steps"].get<double>(), 0) << r.body;
  EXPECT_EQ(r.document()["cap_cpu_hours"], 1e-6);

  expectProblem(postSweep(server.url(), dir, tinySweep(), "?dry_run=maybe"), 400, "invalid-parameter", "dry_run");
  EXPECT_EQ(get(server.url() + "/sweeps").document()["sweeps"].size(), 0u);
  EXPECT_EQ(get(server.url() + "/jobs").document()["jobs"].size(), 0u);
}

TEST(SweepServer, ASmallSweepRunsAndServesItsTableJobsAndPlots) {
  TempDir dir;
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const std::string url = server.url();

  HttpResult r = postSweep(url, dir, tinySweep(), "?dry_run=true");
  ASSERT_EQ(r.status, 200) << r.raw;
  EXPECT_EQ(r.document()["children"], 4);
  EXPECT_EQ(r.document()["points"].size(), 2u);
  EXPECT_EQ(get(url + "/sweeps").document()["sweeps"].size(), 0u);  // a dry run stores nothing
  const json dryEstimate = r.document()["estimate"];
  EXPECT_EQ(dryEstimate["cached_piles"], 0) << dryEstimate.dump();

  r = postSweep(url, dir, tinySweep());
  ASSERT_EQ(r.status, 201) << r.raw;
  const std::string id = r.document()["sweepID"];
  EXPECT_EQ(r.header("location"), "/sweeps/" + id);
  EXPECT_EQ(r.document()["children"], 4);
  EXPECT_GT(r.document()["estimate"]["cpu_seconds"].get<double>(), 0);

  json status;
  const bool done = sandpile::test::waitUntil(
      [&] {
        status = get(url + "/sweeps/" + id).document();
        return status.value("status", "") == "successful";
      },
      120s, "the sweep to succeed", 50ms);
  ASSERT_TRUE(done) << status.dump();
  EXPECT_EQ(status["counts"]["successful"], 4);
  EXPECT_EQ(status["progress"], 100);
  EXPECT_EQ(status["eta_seconds"], 0);
  EXPECT_TRUE(status["eta_basis"].is_null());
  // Its children left their piles in the server's cache: the same sweep again builds none.
  const json again = postSweep(url, dir, tinySweep(), "?dry_run=true").document()["estimate"];
  EXPECT_GT(again["piles"].get<int>(), 0);
  EXPECT_EQ(again["cached_piles"], again["piles"]) << again.dump();
  EXPECT_LT(again["particle_steps"].get<double>(), dryEstimate["particle_steps"].get<double>());
  // Sent to SLURM, its jobs have a pile cache of their own: every pile is counted.
  json external = tinySweep();
  external["executor"] = "external";
  const json elsewhere = postSweep(url, dir, external, "?dry_run=true").document()["estimate"];
  EXPECT_EQ(elsewhere["cached_piles"], 0) << elsewhere.dump();
  EXPECT_EQ(elsewhere["particle_steps"], dryEstimate["particle_steps"]);

  const json children = get(url + "/jobs?sweep=" + id + "&limit=100").document();
  ASSERT_EQ(children["jobs"].size(), 4u);
  // A child's CSVs: the units line first, or with ?units=false the header first.
  const std::string child = "/jobs/" + children["jobs"][0]["jobID"].get<std::string>();
  for (const std::string& path : {child + "/series?channels=t,x_top", child + "/spectrum"}) {
    const auto with = lines(get(url + path).body);
    const auto without = lines(get(url + path + (path.find('?') == std::string::npos ? "?" : "&") + "units=false").body);
    ASSERT_GT(with.size(), 2u) << path;
    EXPECT_EQ(with[0].rfind("# units: ", 0), 0u) << with[0];
    EXPECT_EQ(without, std::vector<std::string>(with.begin() + 1, with.end())) << path;
  }
  expectProblem(get(url + child + "/series?units=maybe"), 400, "invalid-parameter", "units=maybe");
  expectProblem(get(url + "/jobs?sweep=0123"), 400, "invalid-parameter", "unknown sweep filter");

  r = get(url + "/sweeps/" + id + "/results?format=json");
  ASSERT_EQ(r.status, 200) << r.raw;
  const json results = r.document();
  EXPECT_TRUE(results["complete"]);
  ASSERT_EQ(results["rows"].size(), 2u);
  for (const json& row : results["rows"]) {
    EXPECT_EQ(row["replicas_successful"], 2);
    EXPECT_TRUE(row["alpha"]["value"].is_number()) << row.dump();
    EXPECT_EQ(row["alpha"]["segments"], 4);  // two segments of 20 in 40, two replicas
  }
  r = get(url + "/sweeps/" + id + "/results");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.header("content-type"), "text/csv; charset=utf-8");
  const auto csv = lines(r.body);
  ASSERT_EQ(csv.size(), 5u) << r.body;  // units, a note, header, two points
  EXPECT_EQ(fields(csv[2]), fields(csv[3]));
  EXPECT_EQ(csv[3].rfind("2,2,2,1,", 0), 0u) << csv[3];
  // The units line names every column of the header, in order, with its unit.
  EXPECT_EQ(csv[0].rfind("# units: scene.feed.interval=sqrt(d/g) replicas=1 ", 0), 0u) << csv[0];
  std::size_t after = 0;
  std::istringstream header(csv[2]);
  for (std::string column; std::getline(header, column, ',');) {
    const std::size_t at = csv[0].find(" " + column + "=", after);
    ASSERT_NE(at, std::string::npos) << column << " in " << csv[0];
    after = at + 1;
  }
  EXPECT_EQ(csv[1].rfind("# complete: ", 0), 0u) << csv[1];
  // ?units=false: the header and the rows only.
  r = get(url + "/sweeps/" + id + "/results?units=false");
  ASSERT_EQ(r.status, 200) << r.raw;
  EXPECT_EQ(lines(r.body), std::vector<std::string>(csv.begin() + 2, csv.end()));

  for (const char* plot : {"/alpha.svg", "/alpha-vs-ratio.svg"}) {
    r = get(url + "/sweeps/" + id + plot);
    EXPECT_EQ(r.status, 200) << plot;
    EXPECT_EQ(r.header("content-type"), "image/svg+xml") << plot;
    EXPECT_NE(r.body.find("<svg"), std::string::npos);
    EXPECT_NE(r.body.find("</svg>"), std::string::npos);
  }
  expectProblem(get(url + "/sweeps/" + id + "/alpha.svg?x=run.dt"), 400, "invalid-parameter", "x not an axis");
  expectProblem(curl({"-X", "DELETE", url + "/sweeps/" + id}), 409, "job-final", "dismiss a finished sweep");
  expectProblem(get(url + "/sweeps/ffffffffffffffffffffffffffffffff"), 404, "not-found", "unknown sweep");
  expectProblem(curl({"-X", "PUT", "-d", "", url + "/sweeps/" + id}), 405, "method-not-allowed", "PUT");
  EXPECT_EQ(get(url + "/sweeps").document()["sweeps"].size(), 1u);
}

// The cost estimate's measured rate comes from the jobs this server ran, and survives a restart
// (from their stored results): a new process estimates with the rate the old one measured.
TEST(SweepServer, TheMeasuredRateSurvivesARestart) {
  TempDir dir;
  // Long enough to be timed (over the runner's 0.5 s), awake.
  const json job = {{"scene", {{"table_width", 20}, {"feed", {{"interval", 5}}}}},
                    {"run", {{"duration", 400}, {"transient", 50}, {"sample_interval", 0.1}, {"seed", 5}}},
                    {"analysis", {{"spectrum", {{"segment_length", 100}}}, {"fit", {{"f_lo", 0.02}, {"f_hi", 0.5}}}}}};
  const fs::path spec = dir.path / "job.json";
  std::ofstream(spec) << job.dump();
  json before;
  {
    ServerProcess server(dir.path);
    ASSERT_TRUE(server.started()) << server.log();
    EXPECT_EQ(postSweep(server.url(), dir, tinySweep(), "?dry_run=true").document()["estimate"]["rate_source"]
                  .get<std::string>().rfind("default", 0), 0u);
    const HttpResult created = postFileTo(server.url() + "/jobs", spec);
    ASSERT_EQ(created.status, 201) << created.raw;
    const std::string id = created.document()["jobID"];
    json status;
    ASSERT_TRUE(sandpile::test::waitUntil(
        [&] {
          status = get(server.url() + "/jobs/" + id).document();
          return status.value("status", "") == "successful" || status.value("status", "") == "failed";
        },
        120s, "the job to end", 100ms));
    ASSERT_EQ(status["status"], "successful") << status.dump();
    const json results = get(server.url() + "/jobs/" + id + "/results").document();
    ASSERT_GT(results["run_seconds"].get<double>(), 0.5) << "the job is too short to be timed";
    before = postSweep(server.url(), dir, tinySweep(), "?dry_run=true").document()["estimate"];
    EXPECT_EQ(before["rate"], results["particle_steps_per_second"]) << before.dump();
    EXPECT_EQ(before["rate_source"].get<std::string>().rfind("measured: median over the last 1 jobs", 0), 0u)
        << before.dump();
  }
  ServerProcess again(dir.path);
  ASSERT_TRUE(again.started()) << again.log();
  const json after = postSweep(again.url(), dir, tinySweep(), "?dry_run=true").document()["estimate"];
  EXPECT_EQ(after["rate"], before["rate"]) << after.dump();
  EXPECT_EQ(after["rate_source"], before["rate_source"]);
}

}  // namespace
