// sandpile-client's messages, exit codes and output (client_cli.h): what is printed on stderr
// when a request fails, how numbers and times are written, and where a downloaded body goes.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "client_cli.h"

namespace sandpile::client::cli {

void fail(const std::string& message) { std::cerr << "sandpile-client: " << message << "\n"; }

int usageError(const std::string& message) {
  fail(message);
  std::cerr << "run 'sandpile-client --help' for the usage\n";
  return kUsage;
}

// The exit code for a response that is not a 2xx; prints why.
int reportFailure(const HttpResponse& r, const std::string& server) {
  if (!r.reached) {
    // A URL that was not understood says so itself; else why the server was not reached.
    fail(r.error.rfind("the server URL", 0) == 0 ? r.error : "cannot reach the server at " + server + ": " + r.error);
    return kUnreachable;
  }
  const json body = json::parse(r.body, nullptr, false);
  const sandpile::ProblemDocument problem = sandpile::parseProblem(body);
  // Every error of sandpile-server is a problem document (application/problem+json): anything
  // else came from another program at that address.
  const bool ours = body.is_object() && (r.content_type.rfind("application/problem+json", 0) == 0 || body.contains("title"));
  std::string text = ours ? sandpile::describeProblem(problem)
                          : "HTTP " + std::to_string(r.status) + " from " + server + ", not a sandpile-server answer (" +
                                (r.content_type.empty() ? "no content type" : r.content_type) +
                                "): is --server (or $SANDPILE_SERVER) the job server's address? It began: " +
                                r.body.substr(0, 120);
  fail(text);
  if (r.status >= 500) return kUnreachable;
  const std::string slug = problem.type.substr(problem.type.rfind('/') + 1);
  if (slug == "job-failed" || slug == "job-dismissed") return kJobFailed;
  return kRejected;
}

bool ok(const HttpResponse& r) { return r.reached && r.status >= 200 && r.status < 300; }

std::string formatSeconds(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buffer[32];
  const long total = std::lround(s);
  if (total >= 3600)
    std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", total / 3600, total / 60 % 60);
  else if (total >= 60)
    std::snprintf(buffer, sizeof buffer, "%ldm%02lds", total / 60, total % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%lds", total);
  return buffer;
}

std::string formatNumber(const std::optional<double>& x, const char* format) {
  if (!x) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, *x);
  return buffer;
}

void printStatus(const JobDocument& d) {
  std::cout << "jobID:            " << d.jobID << "\n"
            << "status:           " << sandpile::toString(d.status) << "\n"
            << "progress:         " << d.progress << " %\n"
            << "created:          " << (d.created.empty() ? "-" : d.created) << "\n"
            << "started:          " << (d.started.empty() ? "-" : d.started) << "\n"
            << "finished:         " << (d.finished.empty() ? "-" : d.finished) << "\n"
            << "sim_time:         " << formatNumber(d.sim_time) << "\n"
            << "steps_per_second: " << formatNumber(d.steps_per_second) << "\n"
            << "eta:              " << (d.eta_seconds ? formatSeconds(*d.eta_seconds) : "-") << "\n";
  if (!d.message.empty()) std::cout << "message:          " << d.message << "\n";
}

std::optional<JobDocument> parseDocument(const HttpResponse& r) {
  try {
    return json::parse(r.body).get<JobDocument>();
  } catch (const std::exception& e) {
    fail(std::string("unexpected status document from the server: ") + e.what());
    return std::nullopt;
  }
}

// Writes a body to -o FILE, or stdout when none.
int output(const Options& o, const std::string& body, const std::string& default_file) {
  const auto it = o.values.find("-o");
  const std::string file = it != o.values.end() ? it->second : default_file;
  if (file.empty() || file == "-") {
    std::cout << body;
    return kOk;
  }
  std::ofstream out(file, std::ios::binary);
  out << body;
  out.close();
  if (!out) return usageError("cannot write '" + file + "'");
  std::cerr << "saved " << file << " (" << body.size() << " bytes)\n";
  return kOk;
}

// A sweep's status line: status, counts, progress, ETA.
std::string sweepLine(const json& d) {
  std::string counts;
  for (const char* k : {"accepted", "running", "successful", "failed", "dismissed"}) {
    const int n = d.at("counts").value(k, 0);
    if (n) counts += std::string(counts.empty() ? "" : " ") + k + " " + std::to_string(n);
  }
  const json eta = d.value("eta_seconds", json());
  return d.value("status", "?") + "  " + std::to_string(d.value("progress", 0)) + "%  " + counts +
         "  ETA " + (eta.is_number() ? formatSeconds(eta.get<double>()) : "?");
}

}  // namespace sandpile::client::cli
