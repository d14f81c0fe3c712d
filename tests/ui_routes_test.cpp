// The browser view's routes in-process (server/ui, server/api/api_ui.cpp; docs/ui.md): its pages
// and files need no token but nothing else does, each answer carries the security headers,
// unknown paths under /ui/ are 404, only GET is allowed, and the embedded files keep the
// rules the Content-Security-Policy relies on (no inline script or style, no eval, no
// innerHTML, nothing from another host). GET /jobs/{id}/spec serves the stored spec.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "api_handlers.h"
#include "job_runner.h"
#include "job_store.h"
#include "jobspec.h"
#include "sweep_service.h"
#include "test_support.h"
#include "ui_assets.h"

namespace {

using json = nlohmann::json;
using namespace sandpile;

ApiRequest request(const std::string& method, const std::string& path, const std::string& token = "") {
  ApiRequest r;
  r.method = method;
  r.path = path;
  r.headers["host"] = "127.0.0.1:8080";
  if (!token.empty()) r.headers["authorization"] = "Bearer " + token;
  return r;
}

std::string header(const ApiResponse& response, const std::string& name) {
  for (const auto& [key, value] : response.headers)
    if (key == name) return value;
  return "";
}

// The handlers over a store and a runner of their own, with a token.
class UiRoutes : public ::testing::Test {
 protected:
  static RunnerOptions oneWorker(const test::TempDir& dir) {
    RunnerOptions options;
    options.workers = 1;
    options.pile_cache = (dir.path / "piles").string();
    return options;
  }
  test::TempDir dir_;
  JobStore store_{(dir_.path / "sandpile.db").string()};
  JobRunner runner_{store_, oneWorker(dir_)};
  SweepService sweeps_{store_, runner_, SweepOptions{}};
  ApiHandlers api_{store_, runner_, sweeps_, ApiOptions{.token = "s3cret"}};
};

TEST_F(UiRoutes, PagesAndFilesNeedNoTokenCarryThePolicyAndNothingElseIsOpened) {
  const std::string id(32, 'a');
  for (const std::string& path : std::vector<std::string>{"/", "/ui", "/ui/", "/ui/submit", "/ui/jobs/" + id, "/ui/sweeps/" + id,
                                 "/ui/app.js", "/ui/app.css", "/ui/favicon.svg", "/ui/examples.json"}) {
    const ApiResponse r = api_.handle(request("GET", path));
    EXPECT_EQ(r.status, 200) << path << ": " << r.body;
    EXPECT_FALSE(r.body.empty()) << path;
    const std::string policy = header(r, "Content-Security-Policy");
    EXPECT_NE(policy.find("default-src 'none'"), std::string::npos) << path;
    EXPECT_NE(policy.find("script-src 'self';"), std::string::npos) << path;
    EXPECT_EQ(policy.find("unsafe"), std::string::npos) << path;
    EXPECT_EQ(header(r, "X-Content-Type-Options"), "nosniff") << path;
  }
  EXPECT_EQ(api_.handle(request("GET", "/ui/")).content_type, "text/html; charset=utf-8");
  EXPECT_EQ(api_.handle(request("GET", "/ui/app.js")).content_type, "text/javascript; charset=utf-8");
  // Not a page: an id that is not hexadecimal, a file that is not there, a path beside /ui.
  for (const std::string& path : std::vector<std::string>{"/ui/jobs/" + id + "/x", "/ui/jobs/<script>", "/ui/jobs/", "/ui/secret.txt",
                                 "/ui/../jobs", "/ui/jobs/" + std::string(65, 'a')})
    EXPECT_EQ(api_.handle(request("GET", path)).status, 404) << path;
  EXPECT_EQ(api_.handle(request("GET", "/uix")).status, 401) << "only / and /ui... are open";
  // Only GET (and HEAD); the API itself still needs the token.
  const ApiResponse post = api_.handle(request("POST", "/ui/"));
  EXPECT_EQ(post.status, 405);
  EXPECT_EQ(header(post, "Allow"), "GET");
  EXPECT_EQ(api_.handle(request("HEAD", "/ui/")).status, 200);
  EXPECT_EQ(api_.handle(request("GET", "/jobs")).status, 401);
  EXPECT_EQ(api_.handle(request("GET", "/jobs", "s3cret")).status, 200);
}

TEST_F(UiRoutes, TheEmbeddedFilesKeepTheRulesThePolicyReliesOn) {
  const std::string page = ui::asset("/ui/")->body;
  const std::string script = ui::asset("/ui/app.js")->body;
  // Every script is a file of the server's: no inline script, no handler attributes, no style attributes.
  for (const std::string& html : {page, ui::asset("/")->body}) {
    const std::regex tag("<script\\b[^>]*>", std::regex::icase);
    for (auto it = std::sregex_iterator(html.begin(), html.end(), tag); it != std::sregex_iterator(); ++it)
      EXPECT_NE(it->str().find("src=\"/ui/"), std::string::npos) << it->str();
    EXPECT_FALSE(std::regex_search(html, std::regex("\\son[a-z]+\\s*=", std::regex::icase))) << "an inline handler";
    EXPECT_FALSE(std::regex_search(html, std::regex("\\sstyle\\s*=", std::regex::icase))) << "an inline style";
    EXPECT_FALSE(std::regex_search(html, std::regex("(src|href)=\"(https?:)?//", std::regex::icase))) << "another host";
  }
  for (const char* banned : {"innerHTML", "outerHTML", "insertAdjacentHTML", "document.write", "eval(",
                             "new Function", "localStorage", "document.cookie", "http://", "https://"})
    EXPECT_EQ(script.find(banned), std::string::npos) << "app.js uses " << banned;
  EXPECT_NE(script.find("sessionStorage"), std::string::npos);
  // The examples are those of api/examples/, parsed.
  const json examples = json::parse(ui::asset("/ui/examples.json")->body);
  for (const auto& entry : std::filesystem::directory_iterator(std::string(SANDPILE_SOURCE_DIR) + "/api/examples"))
    if (entry.path().extension() == ".json")
      EXPECT_TRUE(examples.contains(entry.path().filename().string())) << entry.path();
}

TEST_F(UiRoutes, TheSpecRouteServesTheStoredSpecWithTheToken) {
  const SpecResult spec = parseJobSpec(R"({"scene": {"table_width": 12}, "run": {"duration": 5}})");
  ASSERT_TRUE(spec.ok());
  const JobRecord job = store_.createJob(canonicalJson(spec.config), "");
  EXPECT_EQ(api_.handle(request("GET", "/jobs/" + job.id + "/spec")).status, 401);
  const ApiResponse r = api_.handle(request("GET", "/jobs/" + job.id + "/spec", "s3cret"));
  ASSERT_EQ(r.status, 200) << r.body;
  const json served = json::parse(r.body);
  EXPECT_EQ(served, json::parse(job.spec_json));
  EXPECT_EQ(served["scene"]["table_width"], 12);
  EXPECT_EQ(served["run"]["duration"], 5);
  EXPECT_EQ(api_.handle(request("GET", "/jobs/" + std::string(32, 'f') + "/spec", "s3cret")).status, 404);
  EXPECT_EQ(api_.handle(request("DELETE", "/jobs/" + job.id + "/spec", "s3cret")).status, 405);
}

}  // namespace
