// sandpile-client's commands (client_cli.h): each one a request or a few, its answer printed
// or saved; the sweep commands under "sweep".
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "client_cli.h"

namespace sandpile::client::cli {
namespace {

int runSweep(const Options& o, HttpClient& http) {
  if (o.positional.size() != 2)
    return usageError("sweep needs a subcommand and one argument: submit REQUEST.json, or "
                      "status|wait|cancel|results|plot ID");
  const std::string& sub = o.positional[0];
  const std::string& arg = o.positional[1];
  if ((o.wait || o.dry_run) && sub != "submit") return usageError("--wait and --dry-run go with sweep submit");
  if (o.raw_json && !o.dry_run) return usageError("--json goes with sweep submit --dry-run");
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
      if (o.raw_json) {
        std::cout << d.dump(2) << "\n";
        return kOk;
      }
      // One summary, as --wait's: what it would run and cost; the plan itself with --json.
      const json& e = d.contains("estimate") && d["estimate"].is_object() ? d["estimate"] : json::object();
      std::cout << "dry run, nothing queued: " << d.value("children", 0) << " jobs ("
                << e.value("points", 0) << " points x " << d.value("/request/replicas"_json_pointer, 1)
                << " replicas), " << formatNumber(e.value("cpu_hours", NAN), "%.3g") << " CPU hours, about "
                << formatSeconds(e.value("wall_seconds", NAN)) << " on " << e.value("workers", 1) << " workers at "
                << formatNumber(e.value("rate", NAN), "%.3g") << " particle-steps/s ("
                << e.value("rate_source", "?") << "); --json prints the whole plan\n";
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

}  // namespace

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

}  // namespace sandpile::client::cli
