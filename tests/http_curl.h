// curl from the integration suites: requests to the real server and their parsed responses
// (status, lower-case headers, body), polling, and problem-document checks.
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_support.h"

namespace sandpile::test::http {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using sandpile::test::runCommand;

// ---- curl -------------------------------------------------------------------------------

struct HttpResult {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  std::string raw;
  json document() const { return json::parse(body, nullptr, false); }
  std::string header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

inline std::string shellQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

inline HttpResult parseResponse(const std::string& raw) {
  HttpResult result;
  result.raw = raw;
  std::size_t at = 0;
  // Skip interim responses (100 Continue) to the final one.
  while (true) {
    const std::size_t end = raw.find("\r\n\r\n", at);
    if (raw.compare(at, 5, "HTTP/") != 0 || end == std::string::npos) return result;
    const std::size_t space = raw.find(' ', at);
    result.status = std::stoi(raw.substr(space + 1, 3));
    if (result.status >= 200) {
      std::istringstream lines(raw.substr(at, end - at));
      std::string line;
      std::getline(lines, line);  // status line
      while (std::getline(lines, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        const std::size_t colon = line.find(':');
        if (colon == std::string::npos) continue;
        std::string name = line.substr(0, colon);
        for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        std::string value = line.substr(colon + 1);
        value.erase(0, value.find_first_not_of(' '));
        result.headers[name] = value;
      }
      result.body = raw.substr(end + 4);
      return result;
    }
    at = end + 4;
  }
}

// The longest curl() call since resetSlowestRequest() [s]: for a check that none of a series
// of requests waited for a server timeout (one that did takes at least that timeout).
inline std::atomic<double>& slowestRequest() {
  static std::atomic<double> seconds{0};
  return seconds;
}
inline void resetSlowestRequest() { slowestRequest() = 0; }
inline double slowestRequestSeconds() { return slowestRequest(); }

// curl -sS -i with the given arguments (each shell-quoted).
inline HttpResult curl(const std::vector<std::string>& args) {
  std::string command = "curl -sS -i --max-time 60";
  for (const std::string& a : args) {
    command += ' ';
    command += shellQuote(a);
  }
  std::string raw;
  const auto t0 = Clock::now();
  runCommand(command, &raw);
  const double took = std::chrono::duration<double>(Clock::now() - t0).count();
  for (double was = slowestRequest(); took > was && !slowestRequest().compare_exchange_weak(was, took);) {
  }
  return parseResponse(raw);
}

inline HttpResult get(const std::string& url, std::vector<std::string> extra = {}) {
  extra.push_back(url);
  return curl(extra);
}

// POST of a body from a file (so that no shell quoting touches it).
inline HttpResult postFileTo(const std::string& full_url, const fs::path& file,
                             const std::string& content_type = "application/json",
                             std::vector<std::string> extra = {}) {
  std::string data = "@";
  data += file.string();
  std::vector<std::string> args = {"-H", "Content-Type: " + content_type, "--data-binary", data};
  args.insert(args.end(), extra.begin(), extra.end());
  args.push_back(full_url);
  return curl(args);
}

// POST url/jobs.
inline HttpResult postFile(const std::string& url, const fs::path& file,
                           const std::string& content_type = "application/json",
                           std::vector<std::string> extra = {}) {
  return postFileTo(url + "/jobs", file, content_type, std::move(extra));
}

inline HttpResult postText(const std::string& url, const fs::path& dir, const std::string& body,
                    const std::string& content_type = "application/json",
                    std::vector<std::string> extra = {}) {
  static std::atomic<int> counter{0};
  const fs::path file = dir / ("body" + std::to_string(counter++) + ".json");
  std::ofstream(file, std::ios::binary) << body;
  return postFile(url, file, content_type, std::move(extra));
}

// Polls GET /jobs/{id} until pred(status document) or the deadline; the last document.
inline json pollJob(const std::string& url, const std::string& id, const std::function<bool(const json&)>& pred,
             std::chrono::milliseconds timeout, std::chrono::milliseconds every = 100ms) {
  const auto deadline = Clock::now() + timeout;
  json document;
  while (true) {
    const HttpResult r = get(url + "/jobs/" + id);
    document = r.document();
    if (r.status == 200 && document.is_object() && pred(document)) return document;
    if (Clock::now() > deadline) return document;
    std::this_thread::sleep_for(every);
  }
}

inline bool hasStatus(const json& d, const char* status) {
  return d.is_object() && d.value("status", "") == status;
}

// sandpile_busy_workers from GET url/metrics (-1 when unreadable).
inline int busyWorkers(const std::string& url) {
  const HttpResult r = get(url + "/metrics");
  const std::string key = "\nsandpile_busy_workers ";
  const std::size_t at = r.body.find(key);
  if (r.status != 200 || at == std::string::npos) return -1;
  return std::stoi(r.body.substr(at + key.size()));
}

// A problem document of the given status and type slug.
inline void expectProblem(const HttpResult& r, int status, const std::string& slug,
                   const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(r.status, status) << r.raw.substr(0, 2000);
  EXPECT_EQ(r.header("content-type"), "application/problem+json") << r.raw.substr(0, 2000);
  const json d = r.document();
  ASSERT_TRUE(d.is_object()) << r.raw.substr(0, 2000);
  EXPECT_EQ(d.value("type", ""), "https://sandpile.example/problems/" + slug) << r.body;
  EXPECT_FALSE(d.value("title", "").empty()) << r.body;
  EXPECT_EQ(d.value("status", 0), status) << r.body;
  EXPECT_FALSE(d.value("detail", "").empty()) << r.body;
}

inline std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

inline std::size_t fields(const std::string& line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}


}  // namespace sandpile::test::http
