// Issue 13's findings 1-4 against the real sandpile-server binary, and its caps as server
// options (docs/reliability.md "Input limits"). Each refusal is problem+json naming the field, the
// value and the bound; none stores a job; the server stays up and healthy after every one.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "http_curl.h"
#include "server_harness.h"

namespace sandpile::test {
namespace {

using json = nlohmann::json;
using namespace http;

HttpResult postTo(const std::string& url, const fs::path& dir, const std::string& route, const std::string& body) {
  static std::atomic<int> counter{0};
  const fs::path file = dir / ("limits" + std::to_string(counter++) + ".json");
  std::ofstream(file, std::ios::binary) << body;
  return postFileTo(url + route, file);
}

const json* errorAt(const json& problem, const std::string& path) {
  if (!problem.contains("errors")) return nullptr;
  for (const json& e : problem["errors"])
    if (e.value("path", "") == path) return &e;
  return nullptr;
}

void expectHealthyAndEmpty(const std::string& url) {
  EXPECT_EQ(get(url + "/health").status, 200);
  const HttpResult jobs = get(url + "/jobs");
  ASSERT_EQ(jobs.status, 200) << jobs.body;
  EXPECT_TRUE(jobs.document()["jobs"].empty()) << jobs.body;
}

class LimitsServerTest : public ::testing::Test {
 protected:
  TempDir dir;
};

// Finding 1: 400 000 levels of '[' in a sweep request killed the server (stack overflow).
TEST_F(LimitsServerTest, DeeplyNestedSweepIsRefusedNotACrash) {
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const std::string deep = "{\"executor\":" + std::string(400000, '[') + std::string(400000, ']') + "}";
  const HttpResult r = postTo(server.url(), dir.path, "/sweeps", deep);
  expectProblem(r, 422, "sweep-validation", "deep sweep");
  EXPECT_NE(r.document()["errors"][0].value("value", "").find("nesting deeper than 32"), std::string::npos) << r.body;
  // Unclosed, it is malformed JSON: 400.
  expectProblem(postTo(server.url(), dir.path, "/sweeps", std::string(400000, '[')), 400, "malformed-json",
                "unclosed deep sweep");
  // POST /jobs guards depth too.
  expectProblem(postTo(server.url(), dir.path, "/jobs", "{\"run\":" + std::string(100000, '[') + std::string(100000, ']') + "}"),
                422, "validation", "deep job");
  expectHealthyAndEmpty(server.url());
}

// Finding 2: a number that overflows a double in a sweep was a 500; it is a 400 as on POST
// /jobs (not JSON a double can hold), and a finite value over a bound a 422.
TEST_F(LimitsServerTest, NonFiniteNumbersInASweepAreProblemsNot500) {
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  HttpResult r = postTo(server.url(), dir.path, "/sweeps", R"({"base":{"run":{"duration":1e400}},"grid":[]})");
  expectProblem(r, 400, "malformed-json", "1e400");
  EXPECT_NE(r.body.find("1e400"), std::string::npos) << r.body;
  // A finite value over the field's bound, in the base and on an axis.
  r = postTo(server.url(), dir.path, "/sweeps",
             R"({"base":{"run":{"duration":1e300}},"grid":[{"field":"scene.feed.height","values":[20,1e308]}]})");
  expectProblem(r, 422, "sweep-validation", "1e300, 1e308");
  EXPECT_NE(errorAt(r.document(), "base.run.duration"), nullptr) << r.body;
  r = postTo(server.url(), dir.path, "/sweeps", R"({"grid":[{"field":"scene.feed.height","values":[20,1e308]}]})");
  const json grid = r.document();
  const json* e = errorAt(grid, "grid[0].values[1]");
  ASSERT_NE(e, nullptr) << r.body;
  EXPECT_EQ(e->value("allowed", ""), "[0, 1000]");
  // And POST /jobs.
  expectProblem(postTo(server.url(), dir.path, "/jobs", R"({"run":{"duration":1e400}})"), 400, "malformed-json", "job 1e400");
  expectHealthyAndEmpty(server.url());
}

// Finding 3: a 3D plate of 2000 passed the w^2/6 + w estimate and grew past 5.8 GB.
TEST_F(LimitsServerTest, ThreeDPlateOf2000IsOverTheParticleCap) {
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const HttpResult r =
      postTo(server.url(), dir.path, "/jobs", R"({"scene":{"dimension":3,"table_width":2000},"run":{"duration":1}})");
  expectProblem(r, 422, "resource-cap", "3D w = 2000");
  const json d = r.document();
  const json* e = errorAt(d, "scene.table_width");
  ASSERT_NE(e, nullptr) << r.body;
  EXPECT_NE(e->value("value", "").find("2000 (3D)"), std::string::npos) << r.body;
  EXPECT_NE(e->value("allowed", "").find("at most 1e+06 particles"), std::string::npos) << r.body;
  EXPECT_GT(d["cost"].value("pile_particles", 0.0), 1e9);
  EXPECT_EQ(d["caps"].value("max_particles", 0.0), 1e6);
  // The same through a sweep's grid names the point.
  const HttpResult s = postTo(server.url(), dir.path, "/sweeps",
                              R"({"base":{"scene":{"dimension":3},"run":{"duration":1}},
                                  "grid":[{"field":"scene.table_width","values":[10,2000]}]})");
  expectProblem(s, 422, "resource-cap", "sweep 3D w = 2000");
  EXPECT_NE(errorAt(s.document(), "grid point {\"scene.table_width\":2000}: scene.table_width"), nullptr) << s.body;
  expectHealthyAndEmpty(server.url());
}

// Finding 4: feed heights of 1e308 and 9.2e18 were accepted and spun the workers for good.
TEST_F(LimitsServerTest, HugeFeedHeightsAreRefused) {
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  for (const char* height : {"1e308", "9.2e18", "1000.5"}) {
    const HttpResult r =
        postTo(server.url(), dir.path, "/jobs", std::string(R"({"scene":{"feed":{"height":)") + height + "}}}");
    expectProblem(r, 422, "validation", height);
    const json d = r.document();
    const json* e = errorAt(d, "scene.feed.height");
    ASSERT_NE(e, nullptr) << r.body;
    EXPECT_EQ(e->value("allowed", ""), "[0, 1000]");
  }
  expectHealthyAndEmpty(server.url());
}

// The caps are server options; each refusal names its option.
TEST_F(LimitsServerTest, CapsAreServerOptions) {
  ServerProcess server(dir.path, {"--max-particles", "50", "--max-job-memory", "64", "--max-particle-steps", "1e9"});
  ASSERT_TRUE(server.started()) << server.log();
  // The default 2D pile over w = 20: 80 lattice sites + 20 table disks + 20 drops.
  HttpResult r = postTo(server.url(), dir.path, "/jobs", "{}");
  expectProblem(r, 422, "resource-cap", "--max-particles 50");
  ASSERT_NE(errorAt(r.document(), "scene.table_width"), nullptr) << r.body;
  EXPECT_NE(r.body.find("--max-particles"), std::string::npos);
  // A long, finely sampled run over memory (and particle-steps).
  r = postTo(server.url(), dir.path, "/jobs",
             R"({"scene":{"table_width":4,"effects":{"feeding":false}},"run":{"duration":1e6,"sample_interval":0.001}})");
  expectProblem(r, 422, "resource-cap", "--max-job-memory 64");
  ASSERT_NE(errorAt(r.document(), "run.sample_interval"), nullptr) << r.body;
  ASSERT_NE(errorAt(r.document(), "run.duration"), nullptr) << r.body;
  EXPECT_NE(r.body.find("--max-job-memory"), std::string::npos);
  expectHealthyAndEmpty(server.url());
  // Bad option values are refused at start.
  ServerProcess bad(dir.path, {"--max-particles", "0"});
  EXPECT_FALSE(bad.started());
}

// --max-profile-values: the kinetic-energy profile's samples x bins (the default spec with the
// profile: 1000 samples x 20 bins), refused at submit time naming the bin width; a job without
// the profile adds nothing to it.
TEST_F(LimitsServerTest, ProfileValuesAreCappedByTheirOwnOption) {
  ServerProcess server(dir.path, {"--max-profile-values", "19999"});
  ASSERT_TRUE(server.started()) << server.log();
  HttpResult r = postTo(server.url(), dir.path, "/jobs", R"({"observables":{"kinetic_energy_profile":true}})");
  expectProblem(r, 422, "resource-cap", "--max-profile-values 19999");
  const json problem = r.document();
  const json* e = errorAt(problem, "observables.kinetic_energy_bin");
  ASSERT_NE(e, nullptr) << r.body;
  EXPECT_NE(e->value("value", "").find("20000 values"), std::string::npos) << r.body;
  EXPECT_NE(e->value("allowed", "").find("--max-profile-values"), std::string::npos) << r.body;
  EXPECT_EQ(problem.at("cost").value("profile_values", 0.0), 20000.0);
  EXPECT_EQ(problem.at("caps").value("max_profile_values", 0.0), 19999.0);
  expectHealthyAndEmpty(server.url());
  ServerProcess bad(dir.path, {"--max-profile-values", "-1"});
  EXPECT_FALSE(bad.started());
}

// --max-queued-jobs: accepted jobs not yet started, an external sweep's children included.
TEST_F(LimitsServerTest, QueueBoundAnswers503WithRetryAfter) {
  ServerProcess server(dir.path, {"--max-queued-jobs", "2"});
  ASSERT_TRUE(server.started()) << server.log();
  const std::string external = R"({"base":{"scene":{"table_width":8},"run":{"duration":1}},
      "grid":[{"field":"scene.feed.interval","values":[2,3]}],"executor":"external"})";
  ASSERT_EQ(postTo(server.url(), dir.path, "/sweeps", external).status, 201);
  const HttpResult r = postTo(server.url(), dir.path, "/jobs", R"({"run":{"duration":1}})");
  expectProblem(r, 503, "queue-full", "third queued job");
  EXPECT_EQ(r.header("retry-after"), "60");
  EXPECT_EQ(r.document().value("max_queued_jobs", 0), 2);
  EXPECT_EQ(r.document().value("queued", 0), 2);
  // A sweep's children count as a whole: 2 more are refused, a dry run is not.
  expectProblem(postTo(server.url(), dir.path, "/sweeps", external), 503, "queue-full", "second sweep");
  const fs::path dry = dir.path / "dry.json";
  std::ofstream(dry) << external;
  EXPECT_EQ(postFileTo(server.url() + "/sweeps?dry_run=true", dry).status, 200);
  EXPECT_EQ(get(server.url() + "/health").status, 200);
}

}  // namespace
}  // namespace sandpile::test
