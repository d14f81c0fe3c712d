// Integration tests of the job service (api/openapi.yaml): the real sandpile-server started as
// a child process on a free port (--port 0; it prints "listening on http://127.0.0.1:PORT"),
// driven with curl. Covers a job's whole life, its outputs, dismissal, every class of bad
// input (each a problem document, none touching the store), the bearer token, concurrent
// pollers, and a SIGKILL mid-run followed by a restart that finishes bit-identically.
//
// Status codes chosen for bad input: malformed JSON 400 (the body is not JSON at all, so the
// request is malformed; a JSON document that is not a valid spec is 422), wrong type /
// unknown field / out of range 422, a content type other than application/json 415, a body
// over the limit 413 (chunked too), the resource cap 422, an unknown job or a malformed id 404.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "jobspec.h"
#include "server_harness.h"
#include "http_curl.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using sandpile::test::kServer;
using sandpile::test::ServerProcess;
using sandpile::test::slurp;
using sandpile::test::TempDir;
using sandpile::test::runCommand;
using namespace sandpile::test::http;

// The quick spec: w = 20, T = 5, 30 time units sampled after a transient of 5, spectrum
// segments of 10 and a fit over 0.15 < f < 2 (>= 1/segment, <= Nyquist 5).
json quickSpec(double duration = 30) {
  return {{"scene", {{"table_width", 20}, {"feed", {{"interval", 5}}}}},
          {"run", {{"duration", duration}, {"transient", 5}, {"sample_interval", 0.1}, {"seed", 1}}},
          {"analysis", {{"spectrum", {{"segment_length", 10}}}, {"fit", {{"f_lo", 0.15}, {"f_hi", 2}}}}}};
}

// ---- One server shared by the tests that need no special options --------------------------

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    server_ = new ServerProcess(dir_->path);
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
    server_ = nullptr;
    dir_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(server_->started()) << "sandpile-server did not start (" << kServer
                                    << "):\n" << server_->log();
  }
  static std::string url() { return server_->url(); }
  static const fs::path& dir() { return dir_->path; }

  // Submits a spec and returns its job id (empty on failure).
  static std::string submit(const json& spec) {
    const HttpResult r = postText(url(), dir(), spec.dump());
    EXPECT_EQ(r.status, 201) << r.raw;
    return r.document().value("jobID", "");
  }

  static TempDir* dir_;
  static ServerProcess* server_;
};
TempDir* ServerTest::dir_ = nullptr;
ServerProcess* ServerTest::server_ = nullptr;

TEST_F(ServerTest, HealthAndMetrics) {
  const HttpResult health = get(url() + "/health");
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(health.document(), json({{"status", "ok"}}));

  const HttpResult metrics = get(url() + "/metrics");
  EXPECT_EQ(metrics.status, 200);
  EXPECT_EQ(metrics.header("content-type").rfind("text/plain; version=0.0.4", 0), 0u);
  for (const char* line : {"# TYPE sandpile_jobs gauge", "sandpile_jobs{status=\"accepted\"} ",
                           "sandpile_jobs{status=\"running\"} ", "sandpile_jobs{status=\"successful\"} ",
                           "sandpile_jobs{status=\"failed\"} ", "sandpile_jobs{status=\"dismissed\"} ",
                           "# TYPE sandpile_simulated_steps_total counter",
                           "sandpile_simulated_steps_total ", "# TYPE sandpile_busy_workers gauge",
                           "sandpile_busy_workers "})
    EXPECT_NE(metrics.body.find(line), std::string::npos) << line << "\n" << metrics.body;
}

TEST_F(ServerTest, QuickJobRunsToSuccessAndServesItsOutputs) {
  const json spec = quickSpec();
  ASSERT_TRUE(sandpile::parseJobSpec(spec.dump()).ok()) << "the quick spec must be valid";

  const HttpResult created = postText(url(), dir(), spec.dump());
  ASSERT_EQ(created.status, 201) << created.raw;
  const json status = created.document();
  const std::string id = status.value("jobID", "");
  ASSERT_EQ(id.size(), 32u) << created.body;
  EXPECT_EQ(created.header("location"), "/jobs/" + id);
  EXPECT_EQ(created.header("content-type"), "application/json");
  EXPECT_TRUE(hasStatus(status, "accepted") || hasStatus(status, "running") ||
              hasStatus(status, "successful"))
      << created.body;
  for (const char* key : {"progress", "created", "updated", "message", "links", "sim_time",
                          "steps_per_second", "eta_seconds"})
    EXPECT_TRUE(status.contains(key)) << key << " missing in " << created.body;

  const json done = pollJob(url(), id, [](const json& d) {
    return hasStatus(d, "successful") || hasStatus(d, "failed");
  }, 60s);
  ASSERT_TRUE(hasStatus(done, "successful")) << done.dump();
  EXPECT_EQ(done.value("progress", -1), 100);
  EXPECT_TRUE(done["finished"].is_string());
  EXPECT_TRUE(done["started"].is_string());
  std::vector<std::string> rels;
  for (const json& link : done["links"]) rels.push_back(link.value("rel", ""));
  EXPECT_EQ(rels, (std::vector<std::string>{"self", "results", "series", "spectrum", "spec", "spectrum-plot",
                                            "series-plot"}));
  // Every link answers, the plots as SVG.
  for (const json& link : done["links"]) {
    const HttpResult r = get(url() + link.value("href", ""));
    EXPECT_EQ(r.status, 200) << link.dump() << r.body;
    EXPECT_EQ(r.header("content-type").rfind(link.value("type", ""), 0), 0u) << link.dump() << r.header("content-type");
  }

  // Series CSV: units line, header, one row per sample (duration / sample_interval).
  const HttpResult series = get(url() + "/jobs/" + id + "/series");
  ASSERT_EQ(series.status, 200) << series.raw.substr(0, 1000);
  EXPECT_EQ(series.header("content-type").rfind("text/csv", 0), 0u);
  EXPECT_EQ(series.header("transfer-encoding"), "chunked");
  const auto rows = lines(series.body);
  ASSERT_GE(rows.size(), 2u);
  EXPECT_EQ(rows[0].rfind("# units: t=sqrt(d/g) x_top=d", 0), 0u) << rows[0];
  EXPECT_EQ(rows[1].rfind("t,x_top", 0), 0u) << rows[1];
  EXPECT_EQ(rows.size() - 2, 300u);
  for (std::size_t i = 2; i < rows.size(); ++i) ASSERT_EQ(fields(rows[i]), fields(rows[1])) << rows[i];

  const HttpResult two = get(url() + "/jobs/" + id + "/series?channels=t,x_top");
  ASSERT_EQ(two.status, 200);
  const auto twoRows = lines(two.body);
  ASSERT_EQ(twoRows.size(), 302u);
  EXPECT_EQ(twoRows[0], "# units: t=sqrt(d/g) x_top=d");
  EXPECT_EQ(twoRows[1], "t,x_top");
  EXPECT_EQ(fields(twoRows[2]), 2u);

  const HttpResult asJson = get(url() + "/jobs/" + id + "/series?channels=x_top,t&format=json");
  ASSERT_EQ(asJson.status, 200) << asJson.body.substr(0, 500);
  const json sj = asJson.document();
  EXPECT_EQ(sj.value("rows", 0), 300);
  EXPECT_EQ(sj["columns"][0], json({{"name", "x_top"}, {"unit", "d"}}));
  EXPECT_EQ(sj["data"]["t"].size(), 300u);
  // The same numbers in both formats.
  EXPECT_EQ(sj["data"]["t"][0].get<double>(), std::stod(twoRows[2].substr(0, twoRows[2].find(','))));

  const HttpResult unknownChannel = get(url() + "/jobs/" + id + "/series?channels=t,nope");
  expectProblem(unknownChannel, 400, "invalid-parameter", "unknown channel");
  EXPECT_TRUE(unknownChannel.document()["available"].is_array());
  EXPECT_NE(unknownChannel.document().value("detail", "").find("x_top"), std::string::npos);
  expectProblem(get(url() + "/jobs/" + id + "/series?format=xml"), 400, "invalid-parameter",
                "bad format");

  // Spectrum CSV and JSON.
  const HttpResult spectrum = get(url() + "/jobs/" + id + "/spectrum");
  ASSERT_EQ(spectrum.status, 200) << spectrum.raw.substr(0, 500);
  const auto spectrumRows = lines(spectrum.body);
  ASSERT_GE(spectrumRows.size(), 3u);
  EXPECT_EQ(spectrumRows[0].rfind("# units: f=", 0), 0u) << spectrumRows[0];
  EXPECT_EQ(spectrumRows[1].rfind("f,", 0), 0u) << spectrumRows[1];
  EXPECT_EQ(get(url() + "/jobs/" + id + "/spectrum?format=json").status, 200);

  // Results: alpha was fitted.
  const HttpResult results = get(url() + "/jobs/" + id + "/results");
  ASSERT_EQ(results.status, 200);
  EXPECT_EQ(results.header("content-type"), "application/json");
  const json r = results.document();
  ASSERT_TRUE(r.is_object()) << results.body.substr(0, 500);
  ASSERT_TRUE(r.contains("alpha")) << results.body.substr(0, 500);
  EXPECT_TRUE(r["alpha"].is_object() && r["alpha"]["value"].is_number()) << r["alpha"].dump();
  EXPECT_TRUE(r.contains("state_hash"));

  // Listed, and paged: limit=1 gives a next link whose cursor continues the list.
  const HttpResult list = get(url() + "/jobs?status=successful");
  ASSERT_EQ(list.status, 200);
  bool listed = false;
  const json listed_jobs = list.document();
  for (const json& j : listed_jobs["jobs"]) listed |= j.value("jobID", "") == id;
  EXPECT_TRUE(listed) << list.body.substr(0, 500);

  // A finished job cannot be dismissed.
  expectProblem(curl({"-X", "DELETE", url() + "/jobs/" + id}), 409, "job-final", "dismiss final");
}

// A run the watchdog stops fails with its diagnostic as its message, and none of its outputs
// are stored. (A real blow-up needs a dt the spec's guard refuses; a kinetic-energy bound far
// below a falling grain's trips the same path.)
TEST_F(ServerTest, ARunStoppedByTheWatchdogFailsWithItsDiagnostic) {
  json spec = quickSpec(200);
  spec["run"]["max_kinetic_energy"] = 1e-9;
  const std::string id = submit(spec);
  ASSERT_EQ(id.size(), 32u);
  const json done = pollJob(url(), id, [](const json& d) {
    return hasStatus(d, "successful") || hasStatus(d, "failed");
  }, 60s);
  ASSERT_TRUE(hasStatus(done, "failed")) << done.dump();
  EXPECT_NE(done.value("message", "").find("watchdog at t = "), std::string::npos) << done.dump();
  EXPECT_EQ(get(url() + "/jobs/" + id + "/results").status, 409);
  EXPECT_EQ(get(url() + "/jobs/" + id + "/series").status, 409);
}

TEST_F(ServerTest, IdempotencyKeyReturnsTheSameJob) {
  const std::string body = quickSpec(10).dump();
  const std::string key = "test-key-" + std::to_string(getpid());
  const HttpResult first = postText(url(), dir(), body, "application/json", {"-H", "Idempotency-Key: " + key});
  const HttpResult second = postText(url(), dir(), body, "application/json", {"-H", "Idempotency-Key: " + key});
  ASSERT_EQ(first.status, 201) << first.raw;
  EXPECT_EQ(second.status, 200) << second.raw;
  EXPECT_EQ(first.document().value("jobID", "a"), second.document().value("jobID", "b"));
  expectProblem(postText(url(), dir(), quickSpec(11).dump(), "application/json",
                         {"-H", "Idempotency-Key: " + key}),
                422, "idempotency-key-reused", "same key, other spec");
}

TEST_F(ServerTest, PagingFollowsTheNextLink) {
  for (int i = 0; i < 3; ++i) submit(quickSpec(10 + i));
  std::vector<std::string> ids;
  std::string next = "/jobs?limit=2";
  for (int page = 0; page < 50 && !next.empty(); ++page) {
    const HttpResult r = get(url() + next);
    ASSERT_EQ(r.status, 200) << r.raw;
    const json d = r.document();
    ASSERT_LE(d["jobs"].size(), 2u);
    for (const json& j : d["jobs"]) ids.push_back(j.value("jobID", ""));
    next.clear();
    for (const json& link : d["links"])
      if (link.value("rel", "") == "next") next = link.value("href", "");
  }
  EXPECT_GE(ids.size(), 3u);
  std::vector<std::string> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::unique(sorted.begin(), sorted.end()), sorted.end()) << "a job listed twice";
}

TEST_F(ServerTest, BadInputsAreProblemsAndStoreNothing) {
  const auto jobCount = [&] {
    std::size_t n = 0;
    std::string next = "/jobs?limit=100";
    while (!next.empty()) {
      const json d = get(url() + next).document();
      n += d["jobs"].size();
      next.clear();
      for (const json& link : d["links"])
        if (link.value("rel", "") == "next") next = link.value("href", "");
    }
    return n;
  };
  const std::size_t before = jobCount();
  resetSlowestRequest();

  // Malformed JSON: 400 (not JSON at all), with the parser's error.
  const HttpResult malformed = postText(url(), dir(), "{\"scene\": {\"table_width\": 20");
  expectProblem(malformed, 400, "malformed-json", "malformed JSON");
  EXPECT_EQ(malformed.document()["errors"][0].value("path", "?"), "");

  // Wrong type, unknown field, out of range: 422 naming the path.
  const auto validation = [&](const std::string& body, const std::string& path, const char* what) {
    const HttpResult r = postText(url(), dir(), body);
    expectProblem(r, 422, "validation", what);
    bool named = false;
    const json problem = r.document();
    for (const json& e : problem["errors"]) {
      named |= e.value("path", "") == path;
      EXPECT_TRUE(e.contains("value") && e.contains("allowed")) << e.dump();
    }
    EXPECT_TRUE(named) << what << ": " << r.body;
  };
  validation(R"({"scene": {"table_width": "wide"}})", "scene.table_width", "wrong type");
  validation(R"({"run": {"dt": 0.001, "speed": 3}})", "run.speed", "unknown field");
  validation(R"({"run": {"dt": 5}})", "run.dt", "out of range");
  validation(R"({"scene": {"walls": [{"nx": 0.6, "ny": 0.6}]}})", "scene.walls[0]", "wall normal");
  validation(R"([1, 2])", "", "not an object");

  // Content type: 415.
  expectProblem(postText(url(), dir(), quickSpec().dump(), "text/plain"), 415,
                "unsupported-media-type", "text/plain");
  expectProblem(postText(url(), dir(), quickSpec().dump(), "application/x-www-form-urlencoded"), 415,
                "unsupported-media-type", "form");

  // Body over the limit (1 MiB): 413, with Content-Length and chunked.
  const fs::path big = dir() / "big.json";
  {
    std::ofstream out(big, std::ios::binary);
    out << "{\"scene\": {\"table_width\": 20}" << std::string(1536 * 1024, ' ') << "}";
  }
  expectProblem(postFile(url(), big), 413, "payload-too-large", "big, Content-Length");
  expectProblem(postFile(url(), big, "application/json", {"-H", "Transfer-Encoding: chunked"}), 413,
                "payload-too-large", "big, chunked");
  // A chunked body under the limit is fine as far as size goes (here: validation).
  const fs::path small = dir() / "small.json";
  std::ofstream(small) << R"({"run": {"dt": 5}})";
  expectProblem(postFile(url(), small, "application/json", {"-H", "Transfer-Encoding: chunked"}), 422,
                "validation", "small, chunked");

  // The resource cap: 422 naming the estimate and the cap.
  const HttpResult cap = postText(url(), dir(), R"({"scene": {"table_width": 2000}, "run": {"duration": 1e7}})");
  expectProblem(cap, 422, "resource-cap", "resource cap");
  EXPECT_TRUE(cap.document()["estimate"].is_number());
  EXPECT_EQ(cap.document().value("cap", 0.0), 2e12);
  EXPECT_NE(cap.document().value("detail", "").find("run.duration = 1e+07"), std::string::npos) << cap.body;
  EXPECT_EQ(cap.document()["errors"][0].value("path", ""), "scene.table_width") << cap.body;

  // Unknown jobs and malformed ids: 404 on every job route.
  const std::string unknown = "/jobs/0123456789abcdef0123456789abcdef";
  for (const std::string suffix : {"", "/results", "/series", "/spectrum"}) {
    expectProblem(get(url() + unknown + suffix), 404, "not-found", "unknown job" + suffix);
    expectProblem(get(url() + "/jobs/NOT-AN-ID" + suffix), 404, "not-found", "bad id" + suffix);
  }
  expectProblem(curl({"-X", "DELETE", url() + unknown}), 404, "not-found", "dismiss unknown");
  expectProblem(curl({"-X", "DELETE", url() + "/jobs/0123456789ABCDEF0123456789ABCDEF"}), 404,
                "not-found", "dismiss upper-case id");

  // Routes and methods.
  expectProblem(get(url() + "/nowhere"), 404, "not-found", "unknown route");
  const HttpResult put = curl({"-X", "PUT", "--data", "x", url() + "/jobs"});
  expectProblem(put, 405, "method-not-allowed", "PUT /jobs");
  EXPECT_EQ(put.header("allow"), "GET, POST");
  expectProblem(curl({"-X", "POST", url() + "/jobs"}), 411, "length-required", "POST without a body");

  // Query parameters: 400.
  for (const char* query : {"?limit=0", "?limit=101", "?limit=ten", "?status=done", "?cursor=x",
                            "?limit=1&limit=2"})
    expectProblem(get(url() + "/jobs" + query), 400, "invalid-parameter", query);

  // None waited for a read timeout: the bound is the server's read timeout (5 s), which a
  // request that waited for it takes at least, and one that did not takes milliseconds of.
  EXPECT_LT(slowestRequestSeconds(), 5.0);
  // Nothing was stored; the server still serves.
  EXPECT_EQ(jobCount(), before);
  EXPECT_EQ(get(url() + "/health").status, 200);
}

TEST_F(ServerTest, DismissStopsARunningJob) {
  const std::string id = submit(quickSpec(5000));
  ASSERT_FALSE(id.empty());
  const json running = pollJob(url(), id, [](const json& d) { return hasStatus(d, "running"); }, 30s, 50ms);
  ASSERT_TRUE(hasStatus(running, "running")) << running.dump();

  const HttpResult dismissed = curl({"-X", "DELETE", url() + "/jobs/" + id});
  const auto t0 = Clock::now();
  ASSERT_EQ(dismissed.status, 200) << dismissed.raw;
  EXPECT_TRUE(hasStatus(dismissed.document(), "dismissed")) << dismissed.body;

  // The store says so at once: the first read after the DELETE's answer.
  const json after = get(url() + "/jobs/" + id).document();
  EXPECT_TRUE(hasStatus(after, "dismissed")) << after.dump();
  EXPECT_TRUE(after["finished"].is_string());

  // Its worker is free again within a second, and the job never becomes successful: a worker
  // is counted busy until it has stored what its run gave, so once none is busy, anything the
  // run could still have done to the job is done.
  ASSERT_TRUE(sandpile::test::waitUntil([&] { return busyWorkers(url()) == 0; }, 60s, "sandpile_busy_workers 0", 20ms));
  // The bound is the promise (docs/reliability.md: free within 1 s of the DELETE's answer,
  // polling included); it takes tens of milliseconds, so a loaded machine keeps it.
  EXPECT_LT(Clock::now() - t0, 1s);
  EXPECT_TRUE(hasStatus(get(url() + "/jobs/" + id).document(), "dismissed"));
  expectProblem(get(url() + "/jobs/" + id + "/results"), 409, "job-dismissed", "results of dismissed");
  expectProblem(get(url() + "/jobs/" + id + "/series"), 409, "job-dismissed", "series of dismissed");
  expectProblem(curl({"-X", "DELETE", url() + "/jobs/" + id}), 409, "job-final", "dismiss twice");
}

TEST_F(ServerTest, FiftyConcurrentPollersWhileTwoJobsRun) {
  const std::string a = submit(quickSpec(5000));
  const std::string b = submit(quickSpec(5000));
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  for (const std::string& id : {a, b}) {
    const json d = pollJob(url(), id, [](const json& j) { return hasStatus(j, "running"); }, 30s, 50ms);
    ASSERT_TRUE(hasStatus(d, "running")) << d.dump();
  }
  // Results of a running job: 409 with its progress.
  const HttpResult early = get(url() + "/jobs/" + a + "/results");
  expectProblem(early, 409, "job-not-ready", "results while running");
  EXPECT_NE(early.document().value("detail", "").find("job is running ("), std::string::npos) << early.body;

  std::atomic<int> ok{0}, failed{0};
  std::vector<std::string> failures;
  std::mutex failuresMutex;
  std::vector<std::thread> pollers;
  for (int i = 0; i < 50; ++i) {
    pollers.emplace_back([&, i] {
      const std::vector<std::string> paths = {"/jobs/" + (i % 2 ? a : b), "/jobs?limit=5",
                                              "/metrics", "/jobs/" + (i % 2 ? b : a)};
      for (const std::string& path : paths) {
        const HttpResult r = get(url() + path);
        if (r.status == 200) {
          ++ok;
        } else {
          ++failed;
          std::lock_guard lock(failuresMutex);
          failures.push_back(path + ": " + r.raw.substr(0, 200));
        }
      }
    });
  }
  for (std::thread& t : pollers) t.join();
  EXPECT_EQ(ok.load(), 200);
  EXPECT_EQ(failed.load(), 0) << (failures.empty() ? "" : failures.front());

  for (const std::string& id : {a, b}) EXPECT_EQ(curl({"-X", "DELETE", url() + "/jobs/" + id}).status, 200);
}

// ---- Servers with their own options -------------------------------------------------------

TEST(ServerToken, EveryRouteButHealthNeedsTheBearerToken) {
  TempDir dir;
  ServerProcess server(dir.path, {"--token", "s3cret"});
  ASSERT_TRUE(server.started()) << server.log();
  const std::string url = server.url();

  EXPECT_EQ(get(url + "/health").status, 200);
  const HttpResult missing = get(url + "/jobs");
  expectProblem(missing, 401, "unauthorized", "no token");
  EXPECT_EQ(missing.header("www-authenticate").rfind("Bearer", 0), 0u) << missing.raw;
  expectProblem(get(url + "/jobs", {"-H", "Authorization: Bearer wrong"}), 401, "unauthorized",
                "wrong token");
  expectProblem(get(url + "/metrics"), 401, "unauthorized", "metrics without token");
  expectProblem(postText(url, dir.path, quickSpec().dump()), 401, "unauthorized", "submit without token");
  expectProblem(get(url + "/nowhere"), 401, "unauthorized", "unknown route without token");
  const fs::path big = dir.path / "big.json";
  std::ofstream(big, std::ios::binary) << std::string(2 << 20, ' ');
  expectProblem(postFile(url, big), 401, "unauthorized", "big body (Expect: 100-continue) without token");

  const std::vector<std::string> auth = {"-H", "Authorization: Bearer s3cret"};
  EXPECT_EQ(get(url + "/jobs", auth).status, 200);
  EXPECT_EQ(get(url + "/metrics", auth).status, 200);
  EXPECT_EQ(postText(url, dir.path, quickSpec().dump(), "application/json", auth).status, 201);
  expectProblem(get(url + "/nowhere", auth), 404, "not-found", "unknown route with token");
}

TEST(ServerRestart, SigkillMidRunThenRestartFinishesBitIdentically) {
  // The same spec run uninterrupted in one server, and in another (its own database) killed
  // with SIGKILL once past 30 % with checkpoints taken, then restarted on the same database.
  const std::string body = quickSpec(2000).dump();
  const std::vector<std::string> options = {"--checkpoint-interval", "0.2"};
  TempDir refDir, killDir;
  ServerProcess reference(refDir.path, options);
  auto killed = std::make_unique<ServerProcess>(killDir.path, options);
  ASSERT_TRUE(reference.started()) << reference.log();
  ASSERT_TRUE(killed->started()) << killed->log();

  const HttpResult refCreated = postText(reference.url(), refDir.path, body);
  const HttpResult killCreated = postText(killed->url(), killDir.path, body);
  ASSERT_EQ(refCreated.status, 201) << refCreated.raw;
  ASSERT_EQ(killCreated.status, 201) << killCreated.raw;
  const std::string refId = refCreated.document().value("jobID", "");
  const std::string id = killCreated.document().value("jobID", "");

  const json midway = pollJob(killed->url(), id, [](const json& d) {
    return d.value("progress", 0) > 30 || (!hasStatus(d, "running") && !hasStatus(d, "accepted"));
  }, 60s, 20ms);
  ASSERT_TRUE(hasStatus(midway, "running")) << "the job must still run when killed: " << midway.dump();
  ASSERT_LT(midway.value("progress", 100), 100);
  killed->kill9();

  killed = std::make_unique<ServerProcess>(killDir.path, options);
  ASSERT_TRUE(killed->started()) << killed->log();
  // The waits are bounds for a wedged server, not timings: under ASan on a loaded 2-core
  // machine the resumed run alone takes about 85 s.
  const json resumed = pollJob(killed->url(), id, [](const json& d) {
    return hasStatus(d, "successful") || hasStatus(d, "failed");
  }, 300s, 200ms);
  ASSERT_TRUE(hasStatus(resumed, "successful")) << resumed.dump() << "\n" << killed->log();
  const json reference_done = pollJob(reference.url(), refId, [](const json& d) {
    return hasStatus(d, "successful") || hasStatus(d, "failed");
  }, 300s, 200ms);
  ASSERT_TRUE(hasStatus(reference_done, "successful")) << reference_done.dump();

  const HttpResult refSeries = get(reference.url() + "/jobs/" + refId + "/series");
  const HttpResult series = get(killed->url() + "/jobs/" + id + "/series");
  ASSERT_EQ(refSeries.status, 200);
  ASSERT_EQ(series.status, 200);
  EXPECT_EQ(lines(series.body).size(), 2u + 20000u);
  EXPECT_TRUE(series.body == refSeries.body) << "series CSV differs after the restart";

  const json refResults = get(reference.url() + "/jobs/" + refId + "/results").document();
  const json results = get(killed->url() + "/jobs/" + id + "/results").document();
  ASSERT_TRUE(refResults.contains("state_hash"));
  EXPECT_EQ(results.value("state_hash", "x"), refResults.value("state_hash", "y"));
  if (results.contains("resumed")) {
    EXPECT_NE(results["resumed"], json(false)) << "it did not resume from its checkpoint";
  }
}

}  // namespace
