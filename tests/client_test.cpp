// sandpile-client against the real sandpile-server on a free port (tests/server_harness.h):
// submit --wait, status, list, results, series, spectrum, both plots; the documented exit
// codes for an unreachable server (3), an invalid spec (4, its field paths printed), a
// dismissed job (1) and usage errors (2).
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server_harness.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using sandpile::test::ServerProcess;
using sandpile::test::slurp;
using sandpile::test::TempDir;
using sandpile::test::runCommand;

const std::string kClient = std::string(SANDPILE_BIN_DIR) + "/sandpile-client";

struct ClientRun {
  int rc = -1;
  std::string out, err;
};

std::string shellQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Runs the client (without SANDPILE_SERVER / SANDPILE_TOKEN from the test's environment).
ClientRun client(const fs::path& dir, const std::vector<std::string>& args) {
  static int counter = 0;
  const fs::path err = dir / ("client_err" + std::to_string(counter++) + ".txt");
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on `"literal" + std::string`.
  std::string command = "env -u SANDPILE_SERVER -u SANDPILE_TOKEN ";
  command += shellQuote(kClient);
  for (const std::string& a : args) {
    command += ' ';
    command += shellQuote(a);
  }
  command += " 2>";
  command += shellQuote(err.string());
  command += " </dev/null";
  ClientRun run;
  run.rc = runCommand(command, &run.out, /*with_stderr=*/false);
  run.err = slurp(err);
  return run;
}

// The quick spec of server_test: about a second of work.
json quickSpec(double duration) {
  return {{"scene", {{"table_width", 20}, {"feed", {{"interval", 5}}}}},
          {"run", {{"duration", duration}, {"transient", 5}, {"sample_interval", 0.1}, {"seed", 1}}},
          {"analysis", {{"spectrum", {{"segment_length", 10}}}, {"fit", {{"f_lo", 0.15}, {"f_hi", 2}}}}}};
}

fs::path writeJson(const fs::path& dir, const std::string& name, const json& j) {
  const fs::path file = dir / name;
  std::ofstream(file) << j.dump();
  return file;
}

class ClientTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<TempDir>();
    // The sweep cap is the server's measured rate times particle-steps: under a sanitizer on a
    // loaded machine the long sweep below (4 x 1e5 time units, to be cancelled) measured 139 CPU
    // hours against the default cap of 48, so the cap is lifted here (the cap: sweep_server_test).
    server_ = std::make_unique<ServerProcess>(dir_->path, std::vector<std::string>{"--max-sweep-cpu-hours", "1e6"});
  }
  static void TearDownTestSuite() {
    server_.reset();
    dir_.reset();
  }
  void SetUp() override {
    ASSERT_TRUE(server_->started()) << "sandpile-server did not start: " << server_->log();
  }
  static const fs::path& dir() { return dir_->path; }
  static ClientRun run(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_->url()});
    return client(dir(), args);
  }

  static std::unique_ptr<TempDir> dir_;
  static std::unique_ptr<ServerProcess> server_;
};
std::unique_ptr<TempDir> ClientTest::dir_;
std::unique_ptr<ServerProcess> ClientTest::server_;

TEST_F(ClientTest, SubmitWaitAndDownloadEveryOutput) {
  const fs::path spec = writeJson(dir(), "quick.json", quickSpec(30));
  const ClientRun submit = run({"submit", spec.string(), "--wait"});
  ASSERT_EQ(submit.rc, 0) << submit.err;
  const std::string id = submit.out.substr(0, submit.out.find('\n'));
  ASSERT_EQ(id.size(), 32u) << submit.out;
  // Not a terminal: plain progress lines, the last one the final status.
  EXPECT_NE(submit.err.find(id + " successful 100%"), std::string::npos) << submit.err;
  EXPECT_EQ(submit.err.find('\r'), std::string::npos);

  const ClientRun status = run({"status", id});
  EXPECT_EQ(status.rc, 0) << status.err;
  EXPECT_NE(status.out.find("status:           successful"), std::string::npos) << status.out;

  const ClientRun list = run({"list", "--status", "successful"});
  EXPECT_EQ(list.rc, 0) << list.err;
  EXPECT_NE(list.out.find(id + "  successful"), std::string::npos) << list.out;

  EXPECT_EQ(run({"wait", id}).rc, 0);

  const fs::path results = dir() / "results.json";
  ASSERT_EQ(run({"results", id, "-o", results.string()}).rc, 0);
  const json r = json::parse(slurp(results), nullptr, false);
  ASSERT_TRUE(r.is_object());
  EXPECT_TRUE(r.contains("alpha"));

  const fs::path series = dir() / "series.csv";
  ASSERT_EQ(run({"series", id, "--channels", "t,x_top", "-o", series.string()}).rc, 0);
  const std::string csv = slurp(series);
  EXPECT_EQ(csv.rfind("# units: t=sqrt(d/g) x_top=d\nt,x_top\n", 0), 0u) << csv.substr(0, 100);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 200);

  const ClientRun spectrum = run({"spectrum", id});  // to stdout
  EXPECT_EQ(spectrum.rc, 0) << spectrum.err;
  EXPECT_EQ(spectrum.out.rfind("# units:", 0), 0u);
  EXPECT_NE(spectrum.out.find("f,S_x_top,S_x_top_stderr,S_x_top_fit"), std::string::npos);

  const fs::path spectrumSvg = dir() / "spectrum.svg", seriesSvg = dir() / "series.svg";
  ASSERT_EQ(run({"plot", id, "-o", spectrumSvg.string()}).rc, 0);
  ASSERT_EQ(run({"plot", id, "--series", "x_top", "-o", seriesSvg.string()}).rc, 0);
  for (const fs::path& svg : {spectrumSvg, seriesSvg}) {
    const std::string text = slurp(svg);
    EXPECT_EQ(text.rfind("<?xml", 0), 0u) << svg;
    EXPECT_NE(text.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos) << svg;
    EXPECT_NE(text.find("</svg>"), std::string::npos) << svg;
  }
  EXPECT_NE(slurp(spectrumSvg).find("\xCE\xB1 = "), std::string::npos);  // alpha in the legend

  const ClientRun badChannel = run({"plot", id, "--series", "nope", "-o", (dir() / "x.svg").string()});
  EXPECT_EQ(badChannel.rc, 4);
  EXPECT_NE(badChannel.err.find("unknown channel 'nope'"), std::string::npos) << badChannel.err;
}

TEST_F(ClientTest, InvalidSpecPrintsFieldPathsAndExits4) {
  json spec = quickSpec(30);
  spec["scene"]["contact"] = {{"k_n", -5}};
  const ClientRun r = run({"submit", writeJson(dir(), "bad.json", spec).string()});
  EXPECT_EQ(r.rc, 4);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("scene.contact.k_n: value -5; allowed (0, 1e+08]"), std::string::npos) << r.err;
  // An unknown job is a rejected request too.
  EXPECT_EQ(run({"status", std::string(32, 'a')}).rc, 4);
}

TEST_F(ClientTest, DismissedJobExits1) {
  const ClientRun submit = run({"submit", writeJson(dir(), "long.json", quickSpec(100000)).string()});
  ASSERT_EQ(submit.rc, 0) << submit.err;
  const std::string id = submit.out.substr(0, 32);
  const ClientRun cancel = run({"cancel", id});
  EXPECT_EQ(cancel.rc, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("dismissed"), std::string::npos);
  const ClientRun wait = run({"wait", id});
  EXPECT_EQ(wait.rc, 1) << wait.err;
  EXPECT_EQ(run({"results", id}).rc, 1);  // job-dismissed
  EXPECT_EQ(run({"cancel", id}).rc, 4);   // already final
}

// A two-point, two-replica sweep: submit --wait, status, results as CSV and JSON, both plots;
// a dry run prints the estimate and stores nothing; a long sweep cancelled exits 1 on wait.
TEST_F(ClientTest, SweepSubmitWaitResultsPlotsAndCancel) {
  const json request = {{"base", quickSpec(20)},
                        {"grid", {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}},
                        {"replicas", 2}};
  const fs::path file = writeJson(dir(), "sweep.json", request);
  // A dry run: one summary line (as --wait's), the whole plan with --json.
  const ClientRun dry = run({"sweep", "submit", file.string(), "--dry-run"});
  ASSERT_EQ(dry.rc, 0) << dry.err;
  EXPECT_EQ(dry.out.rfind("dry run, nothing queued: 4 jobs (2 points x 2 replicas), ", 0), 0u) << dry.out;
  EXPECT_NE(dry.out.find(" CPU hours, about "), std::string::npos) << dry.out;
  EXPECT_EQ(std::count(dry.out.begin(), dry.out.end(), '\n'), 1) << dry.out;
  const ClientRun plan = run({"sweep", "submit", file.string(), "--dry-run", "--json"});
  ASSERT_EQ(plan.rc, 0) << plan.err;
  EXPECT_EQ(json::parse(plan.out)["children"], 4) << plan.out;
  EXPECT_EQ(run({"sweep", "submit", file.string(), "--json"}).rc, 2);  // --json only with --dry-run

  const ClientRun submit = run({"sweep", "submit", file.string(), "--wait"});
  ASSERT_EQ(submit.rc, 0) << submit.err;
  const std::string id = submit.out.substr(0, 32);
  EXPECT_NE(submit.err.find("estimate: 4 jobs"), std::string::npos) << submit.err;
  EXPECT_NE(submit.err.find("successful"), std::string::npos) << submit.err;
  const ClientRun status = run({"sweep", "status", id});
  EXPECT_EQ(status.rc, 0) << status.err;
  EXPECT_NE(status.out.find("successful  100%  successful 4"), std::string::npos) << status.out;
  const ClientRun csv = run({"sweep", "results", id});
  EXPECT_EQ(csv.rc, 0) << csv.err;
  EXPECT_NE(csv.out.find("scene.feed.interval,replicas,replicas_successful,complete,alpha"), std::string::npos);
  const ClientRun js = run({"sweep", "results", id, "--format", "json"});
  EXPECT_EQ(json::parse(js.out)["rows"].size(), 2u) << js.out;
  const fs::path svg = dir() / "alpha.svg";
  EXPECT_EQ(run({"sweep", "plot", id, "-o", svg.string()}).rc, 0);
  EXPECT_NE(slurp(svg).find("</svg>"), std::string::npos);
  EXPECT_EQ(run({"sweep", "plot", id, "--ratio", "-o", (dir() / "ratio.svg").string()}).rc, 0);
  // No T = 80 in this grid: the ratio plot says why, not an empty frame.
  const std::string ratio = slurp(dir() / "ratio.svg");
  EXPECT_NE(ratio.find("Nothing to draw: no line has T* = T_a / f(w) from a point at T = 80."), std::string::npos) << ratio;
  EXPECT_NE(ratio.find("Add T = 80 to the scene.feed.interval axis"), std::string::npos) << ratio;
  EXPECT_EQ(run({"sweep", "cancel", id}).rc, 4);  // already successful

  json longer = request;
  longer["base"] = quickSpec(100000);
  const ClientRun started = run({"sweep", "submit", writeJson(dir(), "long-sweep.json", longer).string()});
  ASSERT_EQ(started.rc, 0) << started.err;
  const std::string longId = started.out.substr(0, 32);
  const ClientRun cancel = run({"sweep", "cancel", longId});
  EXPECT_EQ(cancel.rc, 0) << cancel.err;
  EXPECT_NE(cancel.out.find("4 children dismissed"), std::string::npos) << cancel.out;
  EXPECT_EQ(run({"sweep", "wait", longId}).rc, 1);
  EXPECT_EQ(run({"sweep", "status", id, "--ratio"}).rc, 2);
  EXPECT_EQ(run({"sweep", "frobnicate", id}).rc, 2);
}

TEST_F(ClientTest, ATypoIsNamedWithTheNearestKeyAndMalformedJsonIsSaidOnce) {
  const fs::path typo = dir() / "typo.json";
  std::ofstream(typo) << R"({"scene": {"feed": {"intervall": 5}}})";
  const ClientRun r = run({"submit", typo.string()});
  EXPECT_EQ(r.rc, 4);
  EXPECT_NE(r.err.find("scene.feed.intervall: unknown field (value 5); did you mean \"interval\"? allowed keys: interval,"),
            std::string::npos) << r.err;
  const fs::path bad = dir() / "malformed.json";
  std::ofstream(bad) << R"({"scene": )";
  const ClientRun m = run({"submit", bad.string()});
  EXPECT_EQ(m.rc, 4);
  const std::string message = "malformed JSON at byte";
  const std::size_t first = m.err.find(message);
  ASSERT_NE(first, std::string::npos) << m.err;
  EXPECT_EQ(m.err.find(message, first + 1), std::string::npos) << "said twice:\n" << m.err;
  EXPECT_NE(m.err.find("allowed JSON text"), std::string::npos) << m.err;
}

// A server that cannot be reached is named with its cause: nothing listens on the port, the
// host is unknown, the URL has a path, or https to a plain-HTTP server.
TEST_F(ClientTest, UnreachableServerNamesTheCause) {
  TempDir alone;
  const auto errorFor = [&](const std::string& server) {
    const ClientRun r = client(alone.path, {"--server", server, "list"});
    EXPECT_EQ(r.rc, 3) << server << ": " << r.err;
    return r.err;
  };
  EXPECT_NE(errorFor("http://127.0.0.1:1").find("connection refused: nothing listens on port 1 of 127.0.0.1"),
            std::string::npos);
  EXPECT_NE(errorFor("http://no-such-host.invalid:8080").find("unknown host 'no-such-host.invalid'"), std::string::npos);
  EXPECT_NE(errorFor(server_->url() + "/api").find("has a path or query ('/api')"), std::string::npos);
  EXPECT_NE(errorFor("http://127.0.0.1:70000").find("has port '70000'; allowed an integer from 1 to 65535"),
            std::string::npos);
  const std::string https = "https" + server_->url().substr(4);
  EXPECT_NE(errorFor(https).find("sandpile-server speaks plain HTTP, not https (use " + server_->url()),
            std::string::npos) << https;
  // A trailing slash is the root.
  EXPECT_EQ(client(alone.path, {"--server", server_->url() + "/", "list"}).rc, 0);
}

TEST(ClientAlone, UnreachableServerExits3) {
  TempDir dir;
  const ClientRun r = client(dir.path, {"--server", "http://127.0.0.1:1", "status", std::string(32, 'a')});
  EXPECT_EQ(r.rc, 3);
  EXPECT_NE(r.err.find("cannot reach the server at http://127.0.0.1:1"), std::string::npos) << r.err;
}

TEST(ClientAlone, UsageErrorsExit2AndHelpListsExitCodes) {
  TempDir dir;
  EXPECT_EQ(client(dir.path, {}).rc, 2);
  EXPECT_EQ(client(dir.path, {"frobnicate"}).rc, 2);
  EXPECT_EQ(client(dir.path, {"status"}).rc, 2);
  EXPECT_EQ(client(dir.path, {"submit", (dir.path / "missing.json").string()}).rc, 2);
  EXPECT_EQ(client(dir.path, {"status", "x", "--channels", "a"}).rc, 2);
  const ClientRun help = client(dir.path, {"--help"});
  EXPECT_EQ(help.rc, 0);
  for (const char* line : {"0  ok", "1  the job failed", "2  usage error", "3  server unreachable",
                           "4  request rejected", "5  interrupted"})
    EXPECT_NE(help.out.find(line), std::string::npos) << line;
}

}  // namespace
