// The HTTP API's handlers in-process (server/api/api_handlers.h): no socket, no HTTP library.
// Admission (Host, token, route, method, body framing) before any body is read, each refusal
// a problem document of its own type; one byte range or none (against the closed-form slice);
// channels de-duplicated and bounded (against the series stored); a job's life through the
// handlers.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "analysis_output.h"
#include "api_handlers.h"
#include "job_results.h"
#include "job_runner.h"
#include "job_store.h"
#include "jobspec.h"
#include "sandpile/job_pipeline.h"
#include "sweep_service.h"
#include "test_support.h"

namespace {

using json = nlohmann::json;
using namespace sandpile;

const std::string kQuickSpec =
    R"({"scene":{"table_width":20,"feed":{"interval":5}},"run":{"duration":30,"transient":5,)"
    R"("sample_interval":0.1,"seed":1},"analysis":{"spectrum":{"segment_length":10},)"
    R"("fit":{"f_lo":0.15,"f_hi":2}}})";

ApiRequest request(const std::string& method, const std::string& path,
                   std::map<std::string, std::string> headers = {}) {
  ApiRequest r;
  r.method = method;
  r.path = path;
  r.headers = std::move(headers);
  if (!r.headers.count("host")) r.headers["host"] = "127.0.0.1:8080";
  return r;
}

std::string header(const ApiResponse& response, const std::string& name) {
  for (const auto& [key, value] : response.headers)
    if (key == name) return value;
  return "";
}

void expectProblem(const ApiResponse& response, int status, const std::string& slug) {
  EXPECT_EQ(response.status, status) << response.body;
  EXPECT_EQ(response.content_type, "application/problem+json") << response.body;
  const json d = json::parse(response.body, nullptr, false);
  ASSERT_TRUE(d.is_object()) << response.body;
  EXPECT_EQ(d.value("type", ""), "https://sandpile.example/problems/" + slug) << response.body;
  EXPECT_EQ(d.value("status", 0), status);
  EXPECT_FALSE(d.value("detail", "").empty());
}

class ApiHandlersTest : public ::testing::Test {
 protected:
  ApiHandlersTest()
      : store_((dir_.path / "sandpile.db").string()),
        runner_(store_, runnerOptions()),
        sweeps_(store_, runner_, SweepOptions{}),
        api_(store_, runner_, sweeps_, apiOptions()) {
    api_.setBoundPort(8080);
  }
  RunnerOptions runnerOptions() const {
    RunnerOptions o;
    o.workers = 1;
    o.pile_cache = (dir_.path / "piles").string();
    return o;
  }
  static ApiOptions apiOptions() {
    ApiOptions o;
    o.allowed_hosts = {"127.0.0.1", "localhost", "[::1]"};
    o.max_body_bytes = 4096;
    o.max_list_items = 4;
    return o;
  }
  // Runs `spec` in-process and stores it as a finished job with its series and `results`
  // (the job's own results.json when empty); the job's id.
  struct StoredRun {
    std::string id;
    JobConfig config;
    Series series;
    nlohmann::json results;
  };
  StoredRun runAndStore(const std::string& spec, bool withResults) {
    const SpecResult parsed = parseJobSpec(spec);
    EXPECT_TRUE(parsed.ok());
    const JobRun run = runJob(parsed.config, JobHooks{});
    EXPECT_EQ(run.outcome, JobRun::Outcome::Finished);
    const JobRecord job = store_.createJob(canonicalJson(parsed.config), "");
    EXPECT_TRUE(store_.setStatus(job.id, JobStatus::Running, ""));
    JobOutputs outputs;
    outputs.series = run.simulation->series();
    const nlohmann::json results = withResults ? jobResults(run) : nlohmann::json::object();
    outputs.results_json = results.dump();
    EXPECT_TRUE(store_.finishJob(job.id, outputs, ""));
    return {job.id, parsed.config, outputs.series, results};
  }
  // A successful job with a stored two-column series: x_top[i] = i / 2, t[i] = i / 4 (exact in binary).
  std::string finishedJob(std::size_t rows) {
    const JobRecord job = store_.createJob(kQuickSpec, "");
    EXPECT_TRUE(store_.setStatus(job.id, JobStatus::Running, ""));
    JobOutputs outputs;
    outputs.series.addColumn("t", "sqrt(d/g)");
    outputs.series.addColumn("x_top", "d");
    for (std::size_t i = 0; i < rows; ++i) {
      outputs.series.columns()[0].values.push_back(static_cast<double>(i) / 4.0);
      outputs.series.columns()[1].values.push_back(0.5 * static_cast<double>(i));
    }
    outputs.results_json = R"({"particles":1})";
    EXPECT_TRUE(store_.finishJob(job.id, outputs, ""));
    return job.id;
  }
  // The whole body of a response, streamed or not.
  static std::string bodyOf(const ApiResponse& response) {
    if (!response.stream) return response.body;
    std::string text;
    EXPECT_TRUE(response.stream([&](const char* data, std::size_t size) {
      text.append(data, size);
      return true;
    }));
    return text;
  }

  test::TempDir dir_;
  JobStore store_;
  JobRunner runner_;
  SweepService sweeps_;
  ApiHandlers api_;
};

TEST_F(ApiHandlersTest, RoutesMethodsAndUnknownPathsAreProblemsOfTheirOwnType) {
  EXPECT_EQ(api_.handle(request("GET", "/health")).status, 200);
  EXPECT_EQ(api_.handle(request("HEAD", "/health")).status, 200);  // HEAD is GET's
  expectProblem(api_.handle(request("GET", "/nowhere")), 404, "not-found");
  expectProblem(api_.handle(request("GET", "/jobs/abc/nothing")), 404, "not-found");
  const ApiResponse put = api_.handle(request("PUT", "/jobs"));
  expectProblem(put, 405, "method-not-allowed");
  EXPECT_EQ(header(put, "Allow"), "GET, POST");
  const ApiResponse del = api_.handle(request("DELETE", "/health"));
  expectProblem(del, 405, "method-not-allowed");
  EXPECT_EQ(header(del, "Allow"), "GET");
  expectProblem(api_.handle(request("BREW", "/jobs/0123")), 405, "method-not-allowed");
  expectProblem(api_.handle(request("GET", "/jobs/NOT-AN-ID")), 404, "not-found");
  // The contract itself, as built in: api/openapi.yaml of this tree, byte for byte.
  const ApiResponse openapi = api_.handle(request("GET", "/openapi.yaml"));
  EXPECT_EQ(openapi.status, 200);
  EXPECT_EQ(openapi.content_type, "application/yaml; charset=utf-8");
  std::ifstream contract(std::string(SANDPILE_SOURCE_DIR) + "/api/openapi.yaml", std::ios::binary);
  EXPECT_EQ(bodyOf(openapi), std::string(std::istreambuf_iterator<char>(contract), {}));
  EXPECT_EQ(header(api_.handle(request("POST", "/openapi.yaml")), "Allow"), "GET");
}

TEST_F(ApiHandlersTest, ABodyIsAdmittedOnlyOnTheTwoPostsAndWithinTheLimit) {
  // A body where none is taken: refused before it is read, and the connection closed.
  for (const auto& [method, path] : std::vector<std::pair<std::string, std::string>>{
           {"GET", "/health"}, {"GET", "/jobs"}, {"DELETE", "/jobs/0123456789abcdef0123456789abcdef"}}) {
    for (const auto& framing : std::vector<std::map<std::string, std::string>>{
             {{"transfer-encoding", "chunked"}}, {{"content-length", "5"}}}) {
      const auto refused = api_.admit(request(method, path, framing));
      ASSERT_TRUE(refused) << method << " " << path;
      expectProblem(*refused, 400, "body-not-allowed");
      EXPECT_TRUE(refused->close);
    }
  }
  EXPECT_FALSE(api_.admit(request("GET", "/health", {{"content-length", "0"}})));  // empty: fine
  // A chunked PUT on /health: 405, unread, closed (finding 6).
  const auto put = api_.admit(request("PUT", "/health", {{"transfer-encoding", "chunked"}}));
  ASSERT_TRUE(put);
  expectProblem(*put, 405, "method-not-allowed");
  EXPECT_TRUE(put->close);
  // POST: a length within the limit or a chunked body; else 411 / 413 / 400.
  EXPECT_FALSE(api_.admit(request("POST", "/jobs", {{"content-length", "4096"}})));
  EXPECT_FALSE(api_.admit(request("POST", "/sweeps", {{"transfer-encoding", "chunked"}})));
  expectProblem(*api_.admit(request("POST", "/jobs")), 411, "length-required");
  const auto big = api_.admit(request("POST", "/jobs", {{"content-length", "4097"}}));
  expectProblem(*big, 413, "payload-too-large");
  EXPECT_TRUE(big->close);
  expectProblem(*api_.admit(request("POST", "/jobs", {{"content-length", "12x"}})), 400, "bad-request");
  // A body that arrived over the limit anyway (chunked) is refused by handle() too.
  ApiRequest chunked = request("POST", "/jobs", {{"transfer-encoding", "chunked"}, {"content-type", "application/json"}});
  chunked.body.assign(4097, ' ');
  expectProblem(api_.handle(chunked), 413, "payload-too-large");
  ApiRequest form = request("POST", "/jobs", {{"content-length", "2"}, {"content-type", "text/plain"}});
  form.body = "{}";
  expectProblem(api_.handle(form), 415, "unsupported-media-type");
}

TEST_F(ApiHandlersTest, WithoutATokenHostMustNameTheBoundAddress) {
  for (const char* host : {"127.0.0.1:8080", "127.0.0.1", "localhost:8080", "LOCALHOST", "[::1]:8080"})
    EXPECT_EQ(api_.handle(request("GET", "/jobs", {{"host", host}})).status, 200) << host;
  for (const char* host : {"evil.example:8080", "evil.example", "127.0.0.1:9999", "127.0.0.1.evil.example", ""})
    expectProblem(api_.handle(request("GET", "/jobs", {{"host", host}})), 421, "misdirected-request");
}

TEST(ApiHandlersToken, EveryRouteButHealthNeedsTheBearerTokenAndHostIsNotChecked) {
  test::TempDir dir;
  JobStore store((dir.path / "db").string());
  RunnerOptions ro;
  ro.pile_cache = (dir.path / "piles").string();
  JobRunner runner(store, ro);
  SweepService sweeps(store, runner, SweepOptions{});
  ApiOptions options;
  options.token = "s3cret";
  ApiHandlers api(store, runner, sweeps, options);
  EXPECT_EQ(api.handle(request("GET", "/health", {{"host", "anything.example"}})).status, 200);
  const ApiResponse none = api.handle(request("GET", "/jobs"));
  expectProblem(none, 401, "unauthorized");
  EXPECT_EQ(header(none, "WWW-Authenticate"), "Bearer realm=\"sandpile\"");
  const ApiResponse wrong = api.handle(request("GET", "/jobs", {{"authorization", "Bearer s3creT"}}));
  expectProblem(wrong, 401, "unauthorized");
  EXPECT_NE(header(wrong, "WWW-Authenticate").find("invalid_token"), std::string::npos);
  expectProblem(api.handle(request("GET", "/jobs", {{"authorization", "Bearer s3cret2"}})), 401, "unauthorized");
  EXPECT_EQ(api.handle(request("GET", "/jobs", {{"authorization", "bearer s3cret"}, {"host", "lan-name:1"}})).status, 200);
  // Refused before the body: an unauthorized POST's body stays unread.
  const auto post = api.admit(request("POST", "/jobs", {{"content-length", "10"}}));
  ASSERT_TRUE(post);
  expectProblem(*post, 401, "unauthorized");
  EXPECT_TRUE(post->close);
}

TEST(ApiRange, OneRangeIsTheClosedFormSliceAndSeveralAreIgnored) {
  ApiResponse whole;
  for (int i = 0; i < 100; ++i) whole.body += static_cast<char>('0' + i % 10);
  const auto ranged = [&](const std::string& range) { return applyRange(whole, range); };
  const auto contentRange = [](const ApiResponse& r) {
    for (const auto& [k, v] : r.headers)
      if (k == "Content-Range") return v;
    return std::string();
  };
  struct Case {
    std::string range;
    std::size_t from, to;  // inclusive
  };
  for (const Case& c : std::vector<Case>{{"bytes=0-9", 0, 9},
                                         {"bytes=10-", 10, 99},
                                         {"bytes=-5", 95, 99},
                                         {"bytes=-500", 0, 99},
                                         {"bytes=95-200", 95, 99},
                                         {"bytes=42-42", 42, 42}}) {
    const ApiResponse r = ranged(c.range);
    EXPECT_EQ(r.status, 206) << c.range;
    EXPECT_EQ(r.body, whole.body.substr(c.from, c.to - c.from + 1)) << c.range;
    EXPECT_EQ(contentRange(r), "bytes " + std::to_string(c.from) + "-" + std::to_string(c.to) + "/100");
  }
  const ApiResponse past = ranged("bytes=100-");
  expectProblem(past, 416, "range-not-satisfiable");
  EXPECT_EQ(contentRange(past), "bytes */100");
  // Several ranges (finding 5: 2700 of them made 18.7 MB of a 6.8 kB document), other units
  // and malformed values: the whole document once.
  std::string many = "bytes=0-";
  for (int i = 0; i < 2700; ++i) many += ",0-";
  for (const std::string& range : {many, std::string("bytes=0-1,5-6"), std::string("items=0-1"),
                                   std::string("bytes=9-3"), std::string("bytes=x-"), std::string("bytes=-0")}) {
    const ApiResponse r = ranged(range);
    EXPECT_EQ(r.status, 200) << range.substr(0, 40);
    EXPECT_EQ(r.body, whole.body);
  }
  ApiResponse refused = whole;
  refused.status = 404;
  EXPECT_EQ(applyRange(refused, "bytes=0-1").body, whole.body);  // only a 200 is sliced
}

TEST_F(ApiHandlersTest, ChannelsAreDeduplicatedAndBounded) {
  const std::string id = finishedJob(10);
  ApiRequest r = request("GET", "/jobs/" + id + "/series");
  r.query.emplace("channels", "x_top,t,x_top,x_top");
  const ApiResponse csv = api_.handle(r);
  ASSERT_EQ(csv.status, 200) << csv.body;
  const std::string text = bodyOf(csv);
  // The header row names each channel once, in the order first given; row i is i / 2, i / 4.
  EXPECT_NE(text.find("\nx_top,t\n"), std::string::npos) << text.substr(0, 200);
  EXPECT_NE(text.find("\n4.5,2.25\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("x_top,t,x_top"), std::string::npos);
  ApiRequest j = request("GET", "/jobs/" + id + "/series");
  j.query.emplace("channels", "t,t");
  j.query.emplace("format", "json");
  const json doc = json::parse(api_.handle(j).body);
  EXPECT_EQ(doc["columns"].size(), 1u);
  EXPECT_EQ(doc["rows"], 10);
  ApiRequest many = request("GET", "/jobs/" + id + "/series");
  many.query.emplace("channels", "t,t,t,t,t");  // five names, limit four
  const ApiResponse refused = api_.handle(many);
  expectProblem(refused, 400, "invalid-parameter");
  EXPECT_EQ(json::parse(refused.body).value("limit", 0), 4);
  // A range on a streamed body is ignored: the whole CSV.
  EXPECT_EQ(applyRange(csv, "bytes=0-1").status, 200);
}

TEST_F(ApiHandlersTest, AJobIsCreatedListedAndDismissedThroughTheHandlers) {
  ApiRequest post = request("POST", "/jobs", {{"content-type", "application/json"},
                                              {"content-length", std::to_string(kQuickSpec.size())}});
  post.body = kQuickSpec;
  const ApiResponse created = api_.handle(post);
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string id = json::parse(created.body).value("jobID", "");
  EXPECT_EQ(header(created, "Location"), "/jobs/" + id);
  EXPECT_TRUE(store_.job(id));
  EXPECT_EQ(json::parse(api_.handle(request("GET", "/jobs")).body)["jobs"].size(), 1u);
  const ApiResponse dismissed = api_.handle(request("DELETE", "/jobs/" + id));
  EXPECT_EQ(dismissed.status, 200) << dismissed.body;
  EXPECT_EQ(json::parse(dismissed.body).value("status", ""), "dismissed");
  post.body = "{not json";
  expectProblem(api_.handle(post), 400, "malformed-json");
  expectProblem(api_.handle(request("GET", "/jobs/" + id + "/results")), 409, "job-dismissed");
}

TEST_F(ApiHandlersTest, SweepOutputsAreComputedOnceForEachStateOfTheChildren) {
  const json sweep_request = {{"base", json::object()},
                        {"grid", {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}},
                        {"replicas", 1}};
  const std::vector<SweepChildSpec> children = {{kQuickSpec, 0, 0}, {kQuickSpec, 1, 0}};
  const SweepRecord sweep = store_.createSweep(sweep_request.dump(), R"({"points":2})", "external", children, "");
  // Eight request threads at once, one computation.
  std::atomic<int> answered{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&] {
      const auto outputs = sweeps_.outputs(sweep, 60);
      if (outputs && outputs->results.at("rows").size() == 2) ++answered;
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(answered.load(), 8);
  EXPECT_EQ(sweeps_.outputsComputed(), 1u);
  // The routes serve the stored outputs: no new computation while nothing changed.
  for (const char* leaf : {"/results", "/alpha.svg", "/alpha-vs-ratio.svg"}) {
    const ApiResponse r = api_.handle(request("GET", "/sweeps/" + sweep.id + leaf));
    EXPECT_EQ(r.status, 200) << leaf << ": " << r.body.substr(0, 300);
  }
  EXPECT_EQ(sweeps_.outputsComputed(), 1u);
  // A child reaches a final state: a new state, computed once more, and served.
  const std::vector<JobRecord> jobs = store_.sweepJobs(sweep.id);
  ASSERT_EQ(jobs.size(), 2u);
  ASSERT_TRUE(store_.setStatus(jobs[0].id, JobStatus::Dismissed, "test"));
  const auto outputs = sweeps_.outputs(sweep, 60);
  ASSERT_TRUE(outputs);
  EXPECT_EQ(outputs->generation, std::make_pair(0, 1));
  EXPECT_EQ(outputs->results.at("rows").at(0).value("replicas_dismissed", -1), 1);
  EXPECT_EQ(sweeps_.outputsComputed(), 2u);
  sweeps_.outputs(sweep, 60);
  EXPECT_EQ(sweeps_.outputsComputed(), 2u);
}

// The kinetic-energy profile of a real small job: the CSV has the bin centres in its header and
// the stored bins in its rows, the heat map answers on both scales, /series leaves the bins out,
// and every refusal is a problem of its own type (unknown job, no profile, not finished, bad
// parameter).
TEST_F(ApiHandlersTest, KineticEnergyProfileAsCsvAndHeatMap) {
  const StoredRun job = runAndStore(
      R"({"scene": {"table_width": 8, "feed": {"interval": 0.5}, "pile": {"settle_time": 2}},
          "run": {"duration": 3, "transient": 0, "sample_interval": 0.05, "seed": 5},
          "observables": {"kinetic_energy_profile": true, "kinetic_energy_bin": 3},
          "analysis": {"enabled": false}})",
      false);
  const Series& series = job.series;
  ASSERT_EQ(series.rows(), 60u);

  const ApiResponse csv = api_.handle(request("GET", "/jobs/" + job.id + "/kinetic-energy"));
  ASSERT_EQ(csv.status, 200) << csv.body;
  EXPECT_EQ(csv.content_type, "text/csv; charset=utf-8");
  const std::string text = bodyOf(csv);
  std::vector<std::string> lines;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = text.find('\n', at);
    lines.push_back(text.substr(at, end - at));
    at = end + 1;
  }
  ASSERT_EQ(lines.size(), 3u + 60u);  // the units line, a note, the header, the rows
  EXPECT_EQ(lines[0], "# units: t=sqrt(d/g) -2.5=m g d 0.5=m g d 3=m g d");
  EXPECT_EQ(lines[1].rfind("# kinetic-energy profile:", 0), 0u) << lines[1];
  EXPECT_NE(lines[1].find("bins of width 3 over the table [-4, 4], the last ending at 4"), std::string::npos) << lines[1];
  EXPECT_EQ(lines[2], "t,-2.5,0.5,3");  // 8 d in bins of 3 d: [-4, -1), [-1, 2), [2, 4]
  for (std::size_t row = 0; row < 60; ++row) {
    std::string expected;
    appendCsvNumber(expected, series.find("t")->values[row]);
    for (int b = 0; b < 3; ++b) {
      expected += ',';
      appendCsvNumber(expected, series.find("ke_bin_" + std::to_string(b))->values[row]);
    }
    EXPECT_EQ(lines[3 + row], expected) << row;
  }
  // ?units=false: the header row and the rows alone; another value is refused by name.
  ApiRequest bare = request("GET", "/jobs/" + job.id + "/kinetic-energy");
  bare.query = {{"units", "false"}};
  const std::string bareText = bodyOf(api_.handle(bare));
  EXPECT_EQ(bareText, text.substr(text.find("\nt,") + 1));
  bare.query = {{"units", "no"}};
  expectProblem(api_.handle(bare), 400, "invalid-parameter");
  EXPECT_NE(api_.handle(bare).body.find("units must be true"), std::string::npos);

  const ApiResponse svg = api_.handle(request("GET", "/jobs/" + job.id + "/kinetic-energy.svg"));
  ASSERT_EQ(svg.status, 200) << svg.body;
  EXPECT_EQ(svg.content_type, "image/svg+xml");
  EXPECT_NE(svg.body.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(svg.body.find("fill=\"#000000\""), std::string::npos);  // the most energetic cell
  ApiRequest log = request("GET", "/jobs/" + job.id + "/kinetic-energy.svg");
  log.query = {{"scale", "log"}, {"decades", "6"}};
  const ApiResponse logSvg = api_.handle(log);
  ASSERT_EQ(logSvg.status, 200) << logSvg.body;
  EXPECT_NE(logSvg.body.find("log scale"), std::string::npos);
  EXPECT_NE(logSvg.body, svg.body);

  // /series serves the other columns only, and says where the bins are.
  const ApiResponse plain = api_.handle(request("GET", "/jobs/" + job.id + "/series"));
  ASSERT_EQ(plain.status, 200);
  EXPECT_EQ(bodyOf(plain).find("ke_bin_"), std::string::npos);
  ApiRequest bin = request("GET", "/jobs/" + job.id + "/series");
  bin.query = {{"channels", "t,ke_bin_0"}};
  const ApiResponse refused = api_.handle(bin);
  expectProblem(refused, 400, "invalid-parameter");
  EXPECT_NE(refused.body.find("/kinetic-energy"), std::string::npos) << refused.body;

  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"scale", "cubic"}, {"decades", "0"}, {"decades", "13"}, {"decades", "two"}}) {
    ApiRequest bad = request("GET", "/jobs/" + job.id + "/kinetic-energy.svg");
    bad.query = {{key, value}};
    const ApiResponse r = api_.handle(bad);
    expectProblem(r, 400, "invalid-parameter");
    EXPECT_NE(r.body.find(key), std::string::npos) << r.body;
  }
  const std::string none = finishedJob(10);  // its spec has no profile
  for (const char* leaf : {"/kinetic-energy", "/kinetic-energy.svg"}) {
    SCOPED_TRACE(leaf);
    const ApiResponse r = api_.handle(request("GET", "/jobs/" + none + leaf));
    expectProblem(r, 404, "not-found");
    EXPECT_NE(r.body.find("observables.kinetic_energy_profile"), std::string::npos) << r.body;
    expectProblem(api_.handle(request("GET", std::string("/jobs/0123456789abcdef0123456789abcdef") + leaf)), 404,
                  "not-found");
    expectProblem(api_.handle(request("GET", std::string("/jobs/nope") + leaf)), 404, "not-found");
    const JobRecord queued = store_.createJob(canonicalJson(job.config), "");
    expectProblem(api_.handle(request("GET", "/jobs/" + queued.id + leaf)), 409, "job-not-ready");
    expectProblem(api_.handle(request("POST", "/jobs/" + job.id + leaf)), 405, "method-not-allowed");
  }
}

// The mode-memory tables and cycles of a real small paused job, from its results.json: the CSV
// rows are results.json's numbers; a job without pauses is a 404 naming the field.
TEST_F(ApiHandlersTest, ModeMemoryTablesAndCyclesAsCsv) {
  const StoredRun job = runAndStore(
      R"({"scene": {"table_width": 8, "pile": {"settle_time": 2},
                    "feed": {"interval": 0.5, "pauses": {"enabled": true, "cycles": 2, "k_star": 1e-3,
                                                         "feed_time_min": 4, "feed_time_max": 8}}},
          "run": {"duration": 20, "transient": 1, "sample_interval": 0.05, "seed": 5},
          "analysis": {"spectrum": {"segment_length": 10}, "fit": {"f_lo": 0.2, "f_hi": 5},
                       "avalanche": {"mode_window_T": 4}}})",
      true);
  const nlohmann::json& m = job.results.at("mode_memory");
  ASSERT_TRUE(m.is_object());
  ASSERT_EQ(m.at("cycles").size(), 2u);

  const ApiResponse tables = api_.handle(request("GET", "/jobs/" + job.id + "/mode-memory"));
  ASSERT_EQ(tables.status, 200) << tables.body;
  EXPECT_EQ(tables.content_type, "text/csv; charset=utf-8");
  EXPECT_EQ(bodyOf(tables), modeMemoryTablesCsv(m));
  const std::size_t lr = m.at("before_LR").at("total"), c = m.at("before_C").at("total");
  EXPECT_EQ(lr + c, m.at("counted").get<std::size_t>());
  EXPECT_NE(bodyOf(tables).find("SM2,C,C," + std::to_string(m["before_C"]["C"]["count"].get<std::size_t>()) + "," +
                                std::to_string(c) + ","),
            std::string::npos)
      << bodyOf(tables);
  const ApiResponse cycles = api_.handle(request("GET", "/jobs/" + job.id + "/mode-memory-cycles"));
  ASSERT_EQ(cycles.status, 200) << cycles.body;
  const std::string rows = bodyOf(cycles);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 2 + 2);
  EXPECT_NE(rows.find("\n0,"), std::string::npos);

  const std::string none = finishedJob(10);
  for (const char* leaf : {"/mode-memory", "/mode-memory-cycles"}) {
    SCOPED_TRACE(leaf);
    const ApiResponse r = api_.handle(request("GET", "/jobs/" + none + leaf));
    expectProblem(r, 404, "not-found");
    EXPECT_NE(r.body.find("scene.feed.pauses.enabled"), std::string::npos) << r.body;
    const JobRecord queued = store_.createJob(canonicalJson(job.config), "");
    expectProblem(api_.handle(request("GET", "/jobs/" + queued.id + leaf)), 409, "job-not-ready");
    expectProblem(api_.handle(request("POST", "/jobs/" + job.id + leaf)), 405, "method-not-allowed");
  }
}

TEST(ApiProblems, TheOverloadedAnswerIsACompleteHttpResponseWithRetryAfter) {
  const std::string text = rawHttpResponse(overloadedProblem(3));
  EXPECT_EQ(text.rfind("HTTP/1.1 503 Service Unavailable\r\n", 0), 0u) << text;
  EXPECT_NE(text.find("\r\nRetry-After: 3\r\n"), std::string::npos);
  EXPECT_NE(text.find("\r\nConnection: close\r\n"), std::string::npos);
  const std::size_t end = text.find("\r\n\r\n");
  ASSERT_NE(end, std::string::npos);
  const std::string body = text.substr(end + 4);
  EXPECT_NE(text.find("Content-Length: " + std::to_string(body.size()) + "\r\n"), std::string::npos);
  EXPECT_EQ(json::parse(body).value("type", ""), "https://sandpile.example/problems/overloaded");
}

}  // namespace
