// The browser view (/ui/, docs/ui.md) in a real browser: Debian's chromium-headless-shell,
// driven over its DevTools protocol (headless_browser.h), loads the pages from a real
// sandpile-server and the tests assert what a user sees: the job list, a running job's
// progress, a finished job's results, plots and downloads, the cancel button, the sweep page,
// the submit page's field errors (escaped), and the token flow; and that the browser logged
// no script error and asked nothing of another host. Without the browser the tests fail:
// scripts/install-deps.sh installs it.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <set>
#include <string>
#include <vector>

#include "headless_browser.h"
#include "http_curl.h"
#include "server_harness.h"

namespace {

using namespace sandpile::test::http;
using sandpile::test::findHeadlessShell;
using sandpile::test::HeadlessBrowser;
using sandpile::test::ServerProcess;
using sandpile::test::TempDir;
using sandpile::test::waitUntil;

// A job of a fraction of a second with a spectrum (tests/sweep_server_test.cpp's base) and the
// kinetic-energy profile (its heat map).
const json kTinyJob = {{"scene", {{"table_width", 8}, {"pile", {{"settle_time", 20}}}, {"feed", {{"interval", 2}}}}},
                       {"run", {{"duration", 40}, {"transient", 10}, {"seed", 3}}},
                       {"observables", {{"kinetic_energy_profile", true}}},
                       {"analysis", {{"spectrum", {{"segment_length", 20}}}, {"fit", {{"f_lo", 0.1}, {"f_hi", 2}}}}}};
// A job of a minute or more, to watch and to cancel.
const std::string kLongJob =
    R"({"scene": {"table_width": 10, "feed": {"interval": 2}}, "run": {"duration": 40000, "seed": 4}})";

std::string js(const std::string& text) { return json(text).dump(); }  // a JavaScript string literal

std::string submit(const std::string& url, const TempDir& dir, const std::string& route, const json& body,
                   const std::vector<std::string>& extra = {}) {
  static int counter = 0;
  const fs::path file = dir.path / ("submit" + std::to_string(counter++) + ".json");
  std::ofstream(file) << body.dump();
  const HttpResult r = postFileTo(url + route, file, "application/json", extra);
  EXPECT_EQ(r.status, 201) << r.raw;
  return r.document().value(route == "/jobs" ? "jobID" : "sweepID", "");
}

// What the browser saw that a user must never: script exceptions, console errors, and log
// errors other than the network's (a 401 or a 404 of a plot is the page's business); and
// every request's URL that is not of the server's origin.
void expectNoScriptErrorAndNoOtherHost(HeadlessBrowser& browser, const std::string& url, std::size_t at_least) {
  for (const json& e : browser.eventsOf("Runtime.exceptionThrown")) ADD_FAILURE() << "script exception: " << e.dump();
  for (const json& e : browser.eventsOf("Runtime.consoleAPICalled"))
    if (e.value("type", "") == "error" || e.value("type", "") == "assert") ADD_FAILURE() << "console error: " << e.dump();
  for (const json& e : browser.eventsOf("Log.entryAdded"))
    if (e["entry"].value("level", "") == "error" && e["entry"].value("source", "") != "network")
      ADD_FAILURE() << "logged error: " << e.dump();
  const auto requests = browser.eventsOf("Network.requestWillBeSent");
  EXPECT_GE(requests.size(), at_least) << "the recorder saw too few requests to mean anything";
  for (const json& e : requests) {
    const std::string target = e["request"].value("url", "");
    const bool own = target.rfind(url + "/", 0) == 0 || target.rfind("blob:" + url + "/", 0) == 0;
    EXPECT_TRUE(own) << "a request to another host: " << target;
  }
}

TEST(UiBrowser, JobsSweepsSubmitAndCancelAsAUserSeesThem) {
  const std::string binary = findHeadlessShell();
  ASSERT_FALSE(binary.empty()) << "chromium-headless-shell is not installed (scripts/install-deps.sh installs it)";
  TempDir dir;
  ServerProcess server(dir.path, {"--progress-interval", "0.1"});
  ASSERT_TRUE(server.started()) << server.log();
  const std::string url = server.url();
  const std::string tiny = submit(url, dir, "/jobs", kTinyJob);
  const std::string sweep = submit(url, dir, "/sweeps",
                                   {{"base", kTinyJob}, {"grid", {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}},
                                    {"replicas", 2}});
  HeadlessBrowser browser(binary, dir.path);

  // The landing page links to the view.
  browser.navigate(url + "/");
  EXPECT_EQ(browser.evaluate("document.getElementById('to-ui').getAttribute('href')"), "/ui/");

  // The list shows the submitted job and the sweep, with their status.
  browser.navigate(url + "/ui/");
  const std::string tinyRow = "document.querySelector('#jobs-table tr[data-job=" + js(tiny) + "]')";
  ASSERT_TRUE(browser.waitFor(tinyRow + "?.textContent.includes('successful')", "the submitted job, successful, in the list"));
  ASSERT_TRUE(browser.waitFor("document.querySelector('#sweeps-table tr[data-sweep=" + js(sweep) + "] a')", "the sweep in the list"));
  EXPECT_EQ(browser.evaluate(tinyRow + ".querySelector('a').getAttribute('href')"), "/ui/jobs/" + tiny);

  // A finished job's page: its results, its plots drawn, a download link for each output.
  browser.navigate(url + "/ui/jobs/" + tiny);
  for (const char* plot : {"/spectrum.svg", "/series.svg?channel=x_top", "/series.svg?channel=k_l",
                           "/series.svg?channel=k_r", "/kinetic-energy.svg?scale=log"}) {
    const std::string path = "/jobs/" + tiny + plot;
    EXPECT_TRUE(browser.waitFor("document.querySelector('figure[data-plot=" + js(path) + "] img')?.naturalWidth > 0",
                                std::string("the plot ") + plot + " drawn"));
  }
  const std::string alphaShown =
      "fetch('/jobs/" + tiny + "/results').then(r => r.json()).then(r => document.querySelector("
      "'[data-result=\"α (x_top)\"]').textContent.includes(String(Number(r.alpha.value.toPrecision(4))) + ' ± '))";
  EXPECT_EQ(browser.evaluate(alphaShown), true) << "α ± its error as results.json has it";
  EXPECT_EQ(browser.evaluate("document.getElementById('job-spec').textContent.includes('\"table_width\": 8')"), true);
  const json links = browser.evaluate("[...document.querySelectorAll('#downloads a')].map(a => a.getAttribute('href'))");
  const std::set<std::string> hrefs(links.begin(), links.end());
  for (const char* output : {"/results", "/series", "/series?format=json", "/spectrum", "/spectrum?format=json",
                             "/kinetic-energy"}) {
    const std::string href = "/jobs/" + tiny + output;
    EXPECT_TRUE(hrefs.count(href)) << href << " is not among " << links.dump();
    EXPECT_EQ(get(url + href).status, 200) << href;
  }

  // The submit page: an embedded example, the server's field-by-field errors (as text), then
  // a new job whose page the browser goes to.
  browser.navigate(url + "/ui/submit");
  ASSERT_TRUE(browser.waitFor("[...document.querySelectorAll('#example option')].some(o => o.value === 'quick-2d.json')",
                              "the examples of api/examples/ in the picker"));
  browser.evaluate("(() => { const s = document.getElementById('example'); s.value = 'quick-2d.json';"
                   " s.dispatchEvent(new Event('change')); })()");
  EXPECT_EQ(browser.evaluate("document.getElementById('spec-text').value.includes('\"table_width\": 20')"), true);
  const std::string hostile = R"({"scene": {"table_width": "<img src=http://evil.example/x.png>"}, "run": {"dt": 5}})";
  browser.evaluate("document.getElementById('spec-text').value = " + js(hostile) + "; document.getElementById('submit').click()");
  ASSERT_TRUE(browser.waitFor("document.querySelectorAll('#field-errors tbody tr').length === 2", "two field errors"));
  const json errors = browser.evaluate("[...document.querySelectorAll('#field-errors tbody tr')].map(r => r.cells[0].textContent + ' ' + r.cells[1].textContent)");
  EXPECT_NE(errors.dump().find("scene.table_width"), std::string::npos) << errors.dump();
  EXPECT_NE(errors.dump().find("<img src=http://evil.example/x.png>"), std::string::npos) << "the value, as text: " << errors.dump();
  EXPECT_NE(errors.dump().find("run.dt"), std::string::npos) << errors.dump();
  EXPECT_EQ(browser.evaluate("document.querySelectorAll('#submit-answer img').length"), 0) << "a value became markup";
  EXPECT_EQ(browser.evaluate("document.getElementById('problem-title').textContent"), "Invalid job spec (422)");
  browser.evaluate("document.getElementById('spec-text').value = " + js(kLongJob) + "; document.getElementById('submit').click()");
  ASSERT_TRUE(browser.waitFor("/^\\/ui\\/jobs\\/[0-9a-f]+$/.test(location.pathname)", "the new job's page"));
  const std::string running = browser.evaluate("location.pathname.slice('/ui/jobs/'.length)");

  // Its progress moves while it runs, with an ETA; the cancel button stops it.
  ASSERT_TRUE(browser.waitFor("document.getElementById('job-status').textContent === 'running' && "
                              "document.getElementById('job-progress').value >= 1", "the job running, 1 % done"));
  const double first = browser.evaluate("document.getElementById('job-progress').value");
  EXPECT_TRUE(browser.waitFor("document.getElementById('job-progress').value > " + std::to_string(first),
                              "the progress bar to move"));
  EXPECT_TRUE(browser.waitFor("/\\d/.test(document.getElementById('job-eta').textContent)", "an ETA"));
  browser.evaluate("document.getElementById('cancel').click()");
  ASSERT_TRUE(browser.waitFor("document.getElementById('job-status').textContent === 'dismissed'", "the job dismissed"));
  EXPECT_EQ(get(url + "/jobs/" + running).document().value("status", ""), "dismissed");
  EXPECT_EQ(browser.evaluate("document.getElementById('cancel')"), nullptr) << "a final job offers no cancel";

  // The sweep's page: the grid with its pooled rows, the α(T) plot, the children.
  browser.navigate(url + "/ui/sweeps/" + sweep);
  ASSERT_TRUE(browser.waitFor("document.getElementById('sweep-status').textContent === 'successful' && "
                              "document.querySelectorAll('#grid-table tbody tr').length === 2", "the sweep's grid"));
  const json grid = browser.evaluate("[...document.querySelectorAll('#grid-table tbody tr')].map(r => [r.cells[0].textContent, r.cells[1].textContent, r.cells[2].textContent])");
  EXPECT_EQ(grid[0][0], "2") << grid.dump();
  EXPECT_EQ(grid[1][0], "5") << grid.dump();
  for (const json& point : grid) {
    EXPECT_EQ(point[1], "2 / 2") << grid.dump();
    EXPECT_NE(point[2].get<std::string>().find(" ± "), std::string::npos) << "α ± error: " << grid.dump();
  }
  EXPECT_TRUE(browser.waitFor("document.querySelector('figure[data-plot=" + js("/sweeps/" + sweep + "/alpha.svg") +
                              "] img')?.naturalWidth > 0", "the α(T) plot drawn"));
  EXPECT_TRUE(browser.waitFor("document.querySelectorAll('#children-table tbody tr').length === 4", "the four children"));

  // The filter by status.
  browser.navigate(url + "/ui/?status=dismissed");
  ASSERT_TRUE(browser.waitFor("document.querySelector('#jobs-table tr[data-job=" + js(running) + "]')", "the dismissed job"));
  EXPECT_EQ(browser.evaluate("document.querySelectorAll('#jobs-table tbody tr').length"), 1);

  // A sweep's cancel button dismisses it, children and all.
  const std::string longSweep = submit(url, dir, "/sweeps", {{"base", json::parse(kLongJob)}, {"replicas", 1},
                                                             {"grid", {{{"field", "scene.feed.interval"}, {"values", {2, 3}}}}}});
  browser.navigate(url + "/ui/sweeps/" + longSweep);
  ASSERT_TRUE(browser.waitFor("document.getElementById('cancel')", "the sweep's cancel button"));
  browser.evaluate("document.getElementById('cancel').click()");
  ASSERT_TRUE(browser.waitFor("document.getElementById('sweep-status').textContent === 'dismissed'", "the sweep dismissed"));
  const json afterCancel = get(url + "/sweeps/" + longSweep).document();
  EXPECT_EQ(afterCancel.value("status", ""), "dismissed");
  EXPECT_EQ(afterCancel["counts"].value("dismissed", 0), 2) << afterCancel.dump();

  expectNoScriptErrorAndNoOtherHost(browser, url, 40);

  // The policy holds: no inline script runs, no eval, and the refusal is logged where the
  // check above looks (so that it would have seen one).
  EXPECT_EQ(browser.evaluate("(() => { const s = document.createElement('script'); s.textContent = 'window.inlineRan = 1';"
                             " document.body.append(s); return window.inlineRan === undefined; })()"), true);
  EXPECT_TRUE(waitUntil([&] {
    for (const json& e : browser.eventsOf("Log.entryAdded"))
      if (e["entry"].value("level", "") == "error" && e["entry"].value("text", "").find("Content Security Policy") != std::string::npos)
        return true;
    return false;
  }, 10s, "the policy's refusal of the inline script logged"));
}

TEST(UiBrowser, TheTokenIsAskedOnceKeptForTheTabAndSentOnlyAsAHeader) {
  const std::string binary = findHeadlessShell();
  ASSERT_FALSE(binary.empty()) << "chromium-headless-shell is not installed (scripts/install-deps.sh installs it)";
  TempDir dir;
  const std::string token = "s3cret-token-for-the-ui";
  ServerProcess server(dir.path, {"--token", token});
  ASSERT_TRUE(server.started()) << server.log();
  const std::string url = server.url();
  const std::string job = submit(url, dir, "/jobs", kTinyJob, {"-H", "Authorization: Bearer " + token});
  HeadlessBrowser browser(binary, dir.path);

  // The page itself needs no token; its first API call is refused and the form comes.
  browser.navigate(url + "/ui/");
  ASSERT_TRUE(browser.waitFor("document.getElementById('token-form')", "the token form"));
  std::map<std::string, int> statuses;
  for (const json& e : browser.eventsOf("Network.responseReceived"))
    statuses[e["response"].value("url", "")] = e["response"].value("status", 0);
  EXPECT_EQ(statuses[url + "/ui/"], 200);
  EXPECT_EQ(statuses[url + "/ui/app.js"], 200);
  EXPECT_TRUE(statuses[url + "/jobs?limit=100"] == 401 || statuses[url + "/sweeps?limit=100"] == 401)
      << "the list's API calls were not refused";
  for (const auto& [target, status] : statuses)
    EXPECT_TRUE(target.rfind(url + "/ui/", 0) == 0 || status == 401) << target << ": " << status << " before the token";

  // A wrong token is refused, and the form asks again.
  browser.evaluate("document.getElementById('token-input').value = 'wrong'; document.getElementById('token-submit').click()");
  ASSERT_TRUE(browser.waitFor("document.getElementById('token-message')?.textContent.includes('not valid')", "the refusal"));

  // The right one opens the page; it is kept for the tab, also on the next page.
  browser.evaluate("document.getElementById('token-input').value = " + js(token) + "; document.getElementById('token-submit').click()");
  ASSERT_TRUE(browser.waitFor("document.querySelector('#jobs-table tr[data-job=" + js(job) + "]')", "the job list"));
  browser.navigate(url + "/ui/jobs/" + job);
  EXPECT_TRUE(browser.waitFor("document.querySelector('figure[data-plot=" + js("/jobs/" + job + "/spectrum.svg") +
                              "] img')?.naturalWidth > 0", "the spectrum, fetched with the token"));
  EXPECT_EQ(browser.evaluate("document.getElementById('token-form')"), nullptr) << "asked again";
  EXPECT_EQ(browser.evaluate("sessionStorage.getItem('sandpile-token')"), token);
  EXPECT_EQ(browser.evaluate("document.cookie"), "");

  // It travelled only in the Authorization header: in no URL, and with every API call after.
  int withHeader = 0;
  for (const json& e : browser.eventsOf("Network.requestWillBeSent")) {
    const std::string target = e["request"].value("url", "");
    EXPECT_EQ(target.find(token), std::string::npos) << target;
    const json headers = e["request"].value("headers", json::object());
    for (const auto& [name, value] : headers.items())
      if ((name == "Authorization" || name == "authorization") && value == "Bearer " + token) ++withHeader;
  }
  EXPECT_GE(withHeader, 5) << "the API calls with the token";

  // Forgotten, it is asked again when a submission needs it, and the pasted spec is kept.
  browser.navigate(url + "/ui/submit");
  browser.evaluate("document.getElementById('forget-token').click()");
  EXPECT_EQ(browser.evaluate("sessionStorage.getItem('sandpile-token')"), nullptr);
  ASSERT_TRUE(browser.waitFor("document.getElementById('spec-text')", "the submit page"));
  browser.evaluate("document.getElementById('spec-text').value = " + js(kTinyJob.dump()) + "; document.getElementById('submit').click()");
  ASSERT_TRUE(browser.waitFor("document.getElementById('token-form')", "the token form on submitting"));
  browser.evaluate("document.getElementById('token-input').value = " + js(token) + "; document.getElementById('token-submit').click()");
  ASSERT_TRUE(browser.waitFor("document.getElementById('spec-text')?.value === " + js(kTinyJob.dump()), "the spec kept"));
  browser.evaluate("document.getElementById('submit').click()");
  ASSERT_TRUE(browser.waitFor("/^\\/ui\\/jobs\\/[0-9a-f]+$/.test(location.pathname)", "the new job's page"));
  EXPECT_EQ(get(url + "/jobs?limit=100", {"-H", "Authorization: Bearer " + token}).document()["jobs"].size(), 2u);
  expectNoScriptErrorAndNoOtherHost(browser, url, 15);
}

}  // namespace
