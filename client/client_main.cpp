// sandpile-client: submits job specs to a sandpile-server, follows them and downloads their
// outputs and plots (api/openapi.yaml). The status and problem documents are read with the
// server's own types (protocol/job_document.h).
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "http_client.h"
#include "job_document.h"

namespace {

using json = nlohmann::json;
using sandpile::JobDocument;
using sandpile::JobStatus;
using sandpile::client::HttpClient;
using sandpile::client::HttpResponse;

// Exit codes (printed by --help).
constexpr int kOk = 0;
constexpr int kJobFailed = 1;     // the job failed or was dismissed
constexpr int kUsage = 2;         // bad command line, unreadable spec file, unwritable output
constexpr int kUnreachable = 3;   // no answer from the server (or a 5xx one)
constexpr int kRejected = 4;      // the server rejected the request (4xx)
constexpr int kInterrupted = 5;   // Ctrl-C while waiting (the job goes on)

constexpr const char* kUsageText =
    "usage: sandpile-client [--server URL] [--token TOKEN] COMMAND [ARGS]\n"
    "\n"
    "commands:\n"
    "  submit SPEC.json [--wait]          submit a job spec; prints the job id\n"
    "  status ID                          the job's status document\n"
    "  list [--status S]                  jobs (S: accepted, running, successful, failed, dismissed)\n"
    "  wait ID                            wait until the job finishes (progress on stderr)\n"
    "  cancel ID                          dismiss an accepted or running job\n"
    "  results ID [-o FILE]               results.json\n"
    "  series ID [--channels a,b] [-o FILE]   the time series as CSV\n"
    "  spectrum ID [-o FILE]              the spectrum as CSV\n"
    "  plot ID [-o FILE.svg] [--series CHANNEL]\n"
    "                                     save the spectrum plot (or a time-series plot) as SVG;\n"
    "                                     default file ID-spectrum.svg or ID-CHANNEL.svg\n"
    "\n"
    "sweeps (docs/sweeps.md):\n"
    "  sweep submit REQUEST.json [--wait] [--dry-run]\n"
    "                                     submit a sweep; prints its id (--dry-run: its cost only)\n"
    "  sweep status ID                    counts by status, progress, ETA, estimate\n"
    "  sweep wait ID                      wait until every child has finished\n"
    "  sweep cancel ID                    dismiss every child not yet finished\n"
    "  sweep results ID [--format csv|json] [-o FILE]   one row per grid point\n"
    "  sweep plot ID [--ratio] [-o FILE.svg]\n"
    "                                     alpha against T (--ratio: against T_s/T_a); default\n"
    "                                     file ID-alpha.svg or ID-alpha-vs-ratio.svg\n"
    "\n"
    "options:\n"
    "  --server URL    the server (default: $SANDPILE_SERVER, else http://127.0.0.1:8080)\n"
    "  --token TOKEN   bearer token (default: $SANDPILE_TOKEN)\n"
    "  -h, --help      this text\n"
    "\n"
    "exit codes:\n"
    "  0  ok (for submit --wait and wait: the job succeeded; for a sweep: every child did)\n"
    "  1  the job failed or was dismissed (a sweep: a child failed, or it was dismissed)\n"
    "  2  usage error (bad arguments, unreadable spec file, unwritable output file)\n"
    "  3  server unreachable (or it answered with a server error, 5xx)\n"
    "  4  request rejected by the server (4xx: invalid spec, unknown job, ...)\n"
    "  5  interrupted (Ctrl-C) while waiting; the job itself goes on\n";

volatile sig_atomic_t g_interrupted = 0;
extern "C" void onSigint(int) { g_interrupted = 1; }

void fail(const std::string& message) { std::cerr << "sandpile-client: " << message << "\n"; }

int usageError(const std::string& message) {
  fail(message);
  std::cerr << "run 'sandpile-client --help' for the usage\n";
  return kUsage;
}

struct Options {
  std::string server, token, command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // --channels, --status, -o, --series, --format
  bool wait = false;
  bool dry_run = false, ratio = false;        // sweep submit --dry-run, sweep plot --ratio
};

// The exit code for a response that is not a 2xx; prints why.
int reportFailure(const HttpResponse& r, const std::string& server) {
  if (!r.reached) {
    fail("cannot reach the server at " + server + ": " + r.error);
    return kUnreachable;
  }
  const json body = json::parse(r.body, nullptr, false);
  const sandpile::ProblemDocument problem = sandpile::parseProblem(body);
  std::string text = body.is_object() ? sandpile::describeProblem(problem)
                                      : "HTTP " + std::to_string(r.status) + ": " + r.body.substr(0, 200);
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

std::string formatNumber(const std::optional<double>& x, const char* format = "%.4g") {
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

// Sleeps up to `ms`, returning early on Ctrl-C.
void sleepInterruptibly(int ms) {
  for (int waited = 0; waited < ms && !g_interrupted; waited += 20)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

// Polls the job until it is final. A bar on a terminal, plain lines otherwise.
int waitFor(HttpClient& http, const std::string& server, const std::string& id) {
  struct sigaction action {};
  action.sa_handler = onSigint;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  const bool tty = isatty(STDERR_FILENO) == 1;
  std::string last_line;
  int delay_ms = 200;
  while (true) {
    if (g_interrupted) break;
    const HttpResponse r = http.get("/jobs/" + id);
    if (g_interrupted) break;
    if (!ok(r)) {
      if (tty) std::cerr << "\n";
      return reportFailure(r, server);
    }
    const auto d = parseDocument(r);
    if (!d) return kUnreachable;
    const std::string status = sandpile::toString(d->status);
    const std::string details = "t=" + formatNumber(d->sim_time, "%.1f") +
                                "  " + formatNumber(d->steps_per_second, "%.3g") + " steps/s" +
                                "  ETA " + (d->eta_seconds ? formatSeconds(*d->eta_seconds) : "?");
    if (tty) {
      constexpr int kWidth = 30;
      const int filled = std::clamp(d->progress, 0, 100) * kWidth / 100;
      std::string bar = "\r[" + std::string(filled, '#') + std::string(kWidth - filled, '-') + "] ";
      char percent[8];
      std::snprintf(percent, sizeof percent, "%3d%%", d->progress);
      std::cerr << bar << percent << "  " << status << "  " << details << "\033[K" << std::flush;
    } else {
      const std::string line = id + " " + status + " " + std::to_string(d->progress) + "% " + details;
      // One line per change of status or progress.
      const std::string key = status + std::to_string(d->progress);
      if (key != last_line) std::cerr << line << "\n" << std::flush;
      last_line = key;
    }
    if (sandpile::isFinal(d->status)) {
      if (tty) std::cerr << "\n";
      if (d->status == JobStatus::Successful) return kOk;
      fail("job " + id + " " + status + (d->message.empty() ? "" : ": " + d->message));
      return kJobFailed;
    }
    sleepInterruptibly(delay_ms);
    delay_ms = std::min(delay_ms * 2, 1000);
  }
  if (tty) std::cerr << "\n";
  fail("interrupted: stopped waiting; job " + id + " goes on (sandpile-client cancel " + id +
       " stops it)");
  return kInterrupted;
}

// Writes a body to -o FILE, or stdout when none.
int output(const Options& o, const std::string& body, const std::string& default_file = "") {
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

// Polls a sweep until every child is final.
int waitForSweep(HttpClient& http, const std::string& server, const std::string& id) {
  struct sigaction action {};
  action.sa_handler = onSigint;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  std::string last;
  while (!g_interrupted) {
    const HttpResponse r = http.get("/sweeps/" + id);
    if (!ok(r)) return reportFailure(r, server);
    const json d = json::parse(r.body, nullptr, false);
    if (!d.is_object() || !d.contains("counts")) {
      fail("unexpected sweep document from the server");
      return kUnreachable;
    }
    const std::string line = sweepLine(d);
    if (line != last) std::cerr << id << " " << line << "\n" << std::flush;
    last = line;
    const std::string status = d.value("status", "");
    if (status == "successful") return kOk;
    if (status == "failed" || status == "dismissed") {
      fail("sweep " + id + " " + status);
      return kJobFailed;
    }
    sleepInterruptibly(1000);
  }
  fail("interrupted: stopped waiting; sweep " + id + " goes on (sandpile-client sweep cancel " + id +
       " stops it)");
  return kInterrupted;
}

int runSweep(const Options& o, HttpClient& http) {
  if (o.positional.size() != 2)
    return usageError("sweep needs a subcommand and one argument: submit REQUEST.json, or "
                      "status|wait|cancel|results|plot ID");
  const std::string& sub = o.positional[0];
  const std::string& arg = o.positional[1];
  if ((o.wait || o.dry_run) && sub != "submit") return usageError("--wait and --dry-run go with sweep submit");
  if (o.ratio && sub != "plot") return usageError("--ratio goes with sweep plot");
  if (o.values.count("--format") && sub != "results") return usageError("--format goes with sweep results");
  if (o.values.count("-o") && sub != "results" && sub != "plot") return usageError("-o goes with sweep results or plot");
  const auto fetch = [&](const std::string& path, auto&& onOk) -> int {
    const HttpResponse r = http.get(path);
    if (!ok(r)) return reportFailure(r, o.server);
    return onOk(r);
  };
  if (sub == "submit") {
    std::ifstream in(arg, std::ios::binary);
    if (!in) return usageError("cannot read '" + arg + "'");
    std::stringstream body;
    body << in.rdbuf();
    const HttpResponse r = http.post(std::string("/sweeps") + (o.dry_run ? "?dry_run=true" : ""), body.str(),
                                     "application/json");
    if (!ok(r)) return reportFailure(r, o.server);
    const json d = json::parse(r.body, nullptr, false);
    if (o.dry_run) {
      std::cout << d.dump(2) << "\n";
      return kOk;
    }
    const std::string id = d.value("sweepID", "");
    std::cout << id << "\n" << std::flush;
    if (d.contains("estimate"))
      std::cerr << "estimate: " << d["estimate"].value("children", 0) << " jobs, "
                << formatNumber(d["estimate"].value("cpu_hours", NAN), "%.3g") << " CPU hours, about "
                << formatSeconds(d["estimate"].value("wall_seconds", NAN)) << " on "
                << d["estimate"].value("workers", 1) << " workers\n";
    return o.wait ? waitForSweep(http, o.server, id) : kOk;
  }
  if (sub == "status")
    return fetch("/sweeps/" + arg, [&](const HttpResponse& r) {
      const json d = json::parse(r.body, nullptr, false);
      if (!d.is_object() || !d.contains("counts")) return kUnreachable;
      std::cout << "sweepID:   " << d.value("sweepID", "") << "\n"
                << "status:    " << sweepLine(d) << "\n"
                << "children:  " << d.value("children", 0) << " (" << d.value("points", 0) << " points x "
                << d.value("replicas", 0) << " replicas), executor " << d.value("executor", "") << "\n"
                << "estimate:  " << formatNumber(d["estimate"].value("cpu_hours", NAN), "%.3g")
                << " CPU hours at " << formatNumber(d["estimate"].value("rate", NAN), "%.3g")
                << " particle-steps/s (" << d["estimate"].value("rate_source", "") << ")\n";
      return kOk;
    });
  if (sub == "wait") return waitForSweep(http, o.server, arg);
  if (sub == "cancel") {
    const HttpResponse r = http.del("/sweeps/" + arg);
    if (!ok(r)) return reportFailure(r, o.server);
    const json d = json::parse(r.body, nullptr, false);
    std::cout << arg << " " << d.value("status", "?") << " (" << d.value("children_dismissed", 0)
              << " children dismissed)\n";
    return kOk;
  }
  if (sub == "results") {
    const std::string format = o.values.count("--format") ? o.values.at("--format") : "csv";
    return fetch("/sweeps/" + arg + "/results?format=" + sandpile::client::encodeQueryValue(format),
                 [&](const HttpResponse& r) { return output(o, r.body); });
  }
  if (sub == "plot") {
    const std::string name = o.ratio ? "alpha-vs-ratio" : "alpha";
    return fetch("/sweeps/" + arg + "/" + name + ".svg",
                 [&](const HttpResponse& r) { return output(o, r.body, arg + "-" + name + ".svg"); });
  }
  return usageError("unknown sweep subcommand '" + sub + "'");
}

int needId(const Options& o) {
  if (o.positional.size() != 1) return usageError(o.command + " needs one job ID");
  return -1;
}

int run(const Options& o) {
  HttpClient http(o.server, o.token);
  if (o.command == "sweep") return runSweep(o, http);
  const auto get = [&](const std::string& path, auto&& onOk) -> int {
    const HttpResponse r = http.get(path);
    if (!ok(r)) return reportFailure(r, o.server);
    return onOk(r);
  };

  if (o.command == "submit") {
    if (o.positional.size() != 1) return usageError("submit needs one SPEC.json");
    std::ifstream in(o.positional[0], std::ios::binary);
    if (!in) return usageError("cannot read '" + o.positional[0] + "'");
    std::stringstream spec;
    spec << in.rdbuf();
    const HttpResponse r = http.post("/jobs", spec.str(), "application/json");
    if (!ok(r)) return reportFailure(r, o.server);
    const auto d = parseDocument(r);
    if (!d) return kUnreachable;
    std::cout << d->jobID << "\n" << std::flush;
    if (!o.wait) return kOk;
    return waitFor(http, o.server, d->jobID);
  }
  if (o.command == "status") {
    if (int bad = needId(o); bad >= 0) return bad;
    return get("/jobs/" + o.positional[0], [&](const HttpResponse& r) {
      const auto d = parseDocument(r);
      if (!d) return kUnreachable;
      printStatus(*d);
      return kOk;
    });
  }
  if (o.command == "list") {
    if (!o.positional.empty()) return usageError("list takes no arguments but --status");
    std::string path = "/jobs?limit=100";
    if (o.values.count("--status")) path += "&status=" + sandpile::client::encodeQueryValue(o.values.at("--status"));
    bool header = false;
    while (!path.empty()) {
      const HttpResponse r = http.get(path);
      if (!ok(r)) return reportFailure(r, o.server);
      std::string next;
      if (!header) std::printf("%-32s  %-10s  %5s  %s\n", "JOB ID", "STATUS", "PROG", "CREATED");
      header = true;
      try {
        const json page = json::parse(r.body);
        for (const json& j : page.at("jobs")) {
          const JobDocument d = j.get<JobDocument>();
          std::printf("%-32s  %-10s  %4d%%  %s\n", d.jobID.c_str(), sandpile::toString(d.status),
                      d.progress, d.created.c_str());
        }
        for (const json& l : page.value("links", json::array()))
          if (l.value("rel", "") == "next") next = l.value("href", "");
      } catch (const std::exception& e) {
        fail(std::string("unexpected job list from the server: ") + e.what());
        return kUnreachable;
      }
      path = next;
    }
    return kOk;
  }
  if (o.command == "wait") {
    if (int bad = needId(o); bad >= 0) return bad;
    return waitFor(http, o.server, o.positional[0]);
  }
  if (o.command == "cancel") {
    if (int bad = needId(o); bad >= 0) return bad;
    const HttpResponse r = http.del("/jobs/" + o.positional[0]);
    if (!ok(r)) return reportFailure(r, o.server);
    const auto d = parseDocument(r);
    if (!d) return kUnreachable;
    std::cout << d->jobID << " " << sandpile::toString(d->status) << "\n";
    return kOk;
  }
  if (o.command == "results") {
    if (int bad = needId(o); bad >= 0) return bad;
    return get("/jobs/" + o.positional[0] + "/results", [&](const HttpResponse& r) {
      const json j = json::parse(r.body, nullptr, false);
      return output(o, j.is_discarded() ? r.body : j.dump(2) + "\n");
    });
  }
  if (o.command == "series") {
    if (int bad = needId(o); bad >= 0) return bad;
    std::string path = "/jobs/" + o.positional[0] + "/series";
    if (o.values.count("--channels"))
      path += "?channels=" + sandpile::client::encodeQueryValue(o.values.at("--channels"));
    return get(path, [&](const HttpResponse& r) { return output(o, r.body); });
  }
  if (o.command == "spectrum") {
    if (int bad = needId(o); bad >= 0) return bad;
    return get("/jobs/" + o.positional[0] + "/spectrum",
               [&](const HttpResponse& r) { return output(o, r.body); });
  }
  if (o.command == "plot") {
    if (int bad = needId(o); bad >= 0) return bad;
    const std::string& id = o.positional[0];
    std::string path = "/jobs/" + id + "/spectrum.svg", file = id + "-spectrum.svg";
    if (o.values.count("--series")) {
      const std::string& channel = o.values.at("--series");
      path = "/jobs/" + id + "/series.svg?channel=" + sandpile::client::encodeQueryValue(channel);
      file = id + "-" + channel + ".svg";
    }
    return get(path, [&](const HttpResponse& r) { return output(o, r.body, file); });
  }
  return usageError("unknown command '" + o.command + "'");
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const char* server = std::getenv("SANDPILE_SERVER");
  const char* token = std::getenv("SANDPILE_TOKEN");
  o.server = server && *server ? server : "http://127.0.0.1:8080";
  o.token = token ? token : "";
  const std::vector<std::string> valued = {"--server", "--token", "--channels", "--status",
                                           "-o",       "--series", "--format"};
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::cout << kUsageText;
      return kOk;
    }
    if (a == "--wait" || a == "--dry-run" || a == "--ratio") {
      (a == "--wait" ? o.wait : a == "--dry-run" ? o.dry_run : o.ratio) = true;
      continue;
    }
    std::string name = a, value;
    bool has_value = false;
    if (a.rfind("--", 0) == 0 && a.find('=') != std::string::npos) {
      name = a.substr(0, a.find('='));
      value = a.substr(a.find('=') + 1);
      has_value = true;
    }
    if (std::find(valued.begin(), valued.end(), name) != valued.end()) {
      if (!has_value) {
        if (i + 1 >= argc) return usageError(name + " needs a value");
        value = argv[++i];
      }
      if (name == "--server") o.server = value;
      else if (name == "--token") o.token = value;
      else o.values[name] = value;
      continue;
    }
    if (a.size() > 1 && a[0] == '-') return usageError("unknown option '" + a + "'");
    if (o.command.empty()) o.command = a;
    else o.positional.push_back(a);
  }
  if (o.command.empty()) {
    std::cerr << kUsageText;
    return kUsage;
  }
  if (o.wait && o.command != "submit" && o.command != "sweep")
    return usageError("--wait goes with submit (or use wait ID)");
  if ((o.dry_run || o.ratio) && o.command != "sweep") return usageError("--dry-run and --ratio go with sweep");
  const std::map<std::string, std::vector<std::string>> allowed = {
      {"list", {"--status"}},      {"results", {"-o"}}, {"series", {"--channels", "-o"}},
      {"spectrum", {"-o"}},        {"plot", {"-o", "--series"}},
      {"sweep", {"-o", "--format"}}};
  for (const auto& [name, _] : o.values) {
    const auto it = allowed.find(o.command);
    if (it == allowed.end() || std::find(it->second.begin(), it->second.end(), name) == it->second.end())
      return usageError(name + " does not go with '" + o.command + "'");
  }
  return run(o);
}
