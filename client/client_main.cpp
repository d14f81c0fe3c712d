// sandpile-client: submits job specs to a sandpile-server, follows them and downloads their
// outputs and plots (api/openapi.yaml). The status and problem documents are read with the
// server's own types (protocol/job_document.h).
// This file: the usage and the command line; the commands are in client_commands.cpp
// (client_cli.h lists the parts).
#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "client_cli.h"

namespace {

using namespace sandpile::client::cli;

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
    "  sweep submit REQUEST.json [--wait] [--dry-run [--json]]\n"
    "                                     submit a sweep; prints its id (--dry-run: one line of\n"
    "                                     its jobs and cost, nothing queued; --json: the whole plan)\n"
    "  sweep status ID                    counts by status, progress, ETA, estimate\n"
    "  sweep wait ID                      wait until every child has finished\n"
    "  sweep cancel ID                    dismiss every child not yet finished\n"
    "  sweep results ID [--format csv|json] [-o FILE]   one row per grid point\n"
    "  sweep plot ID [--ratio] [-o FILE.svg]\n"
    "                                     alpha against T (--ratio: against T/T*, the paper's\n"
    "                                     T* = T_a/f(w) at T = 80 of each width); default file\n"
    "                                     ID-alpha.svg or ID-alpha-vs-ratio.svg\n"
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

}  // namespace

int main(int argc, char** argv) {
  // A write to a connection the server closed (OpenSSL's, which does not ask for MSG_NOSIGNAL,
  // on https to this plain-HTTP server) is an error to report, not a signal that kills us.
  std::signal(SIGPIPE, SIG_IGN);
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
    if (a == "--wait" || a == "--dry-run" || a == "--ratio" || a == "--json") {
      (a == "--wait" ? o.wait : a == "--dry-run" ? o.dry_run : a == "--ratio" ? o.ratio : o.raw_json) = true;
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
  if ((o.dry_run || o.ratio || o.raw_json) && o.command != "sweep")
    return usageError("--dry-run, --json and --ratio go with sweep");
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
