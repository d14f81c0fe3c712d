// The sweep routes of the real sandpile-server (api/openapi.yaml): a bad grid is refused
// whole with each error's grid position and nothing is stored; a dry run costs and stores
// nothing; the CPU-hour cap refuses with the estimate; a small sweep runs to success and
// serves its table (JSON, CSV), its children (GET /jobs?sweep=) and its plots (SVG).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "http_curl.h"
#include "server_harness.h"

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
  const auto deadline = Clock::now() + 120s;
  do {
    std::this_thread::sleep_for(200ms);
    status = get(url + "/sweeps/" + id).document();
  } while (status.value("status", "") != "successful" && Clock::now() < deadline);
  ASSERT_EQ(status["status"], "successful") << status.dump();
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
  ASSERT_EQ(csv.size(), 4u) << r.body;  // units, header, two points
  EXPECT_EQ(fields(csv[1]), fields(csv[2]));
  EXPECT_EQ(csv[2].rfind("2,2,2,1,", 0), 0u) << csv[2];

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

}  // namespace
