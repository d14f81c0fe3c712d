// sandpile-client's parts (client_main.cpp: the usage and the command line; client_commands.cpp:
// the commands; client_wait.cpp: following a job or a sweep until it is final;
// client_output.cpp: messages, exit codes and what is printed or saved). Internal to the
// program.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "http_client.h"
#include "job_document.h"

namespace sandpile::client::cli {

using json = nlohmann::json;

// Exit codes (printed by --help).
constexpr int kOk = 0;
constexpr int kJobFailed = 1;     // the job failed or was dismissed
constexpr int kUsage = 2;         // bad command line, unreadable spec file, unwritable output
constexpr int kUnreachable = 3;   // no answer from the server (or a 5xx one)
constexpr int kRejected = 4;      // the server rejected the request (4xx)
constexpr int kInterrupted = 5;   // Ctrl-C while waiting (the job goes on)

// The command line, parsed.
struct Options {
  std::string server, token, command;
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // --channels, --status, -o, --series, --format
  bool wait = false;
  bool dry_run = false, ratio = false;        // sweep submit --dry-run, sweep plot --ratio
  bool raw_json = false;                      // sweep submit --dry-run --json: the plan as the server sent it
};

// ---- Commands (client_commands.cpp)

// Runs the command of o against its server; returns the exit code.
int run(const Options& o);

// ---- Waiting (client_wait.cpp)

// Polls the job until it is final. A bar on a terminal, plain lines otherwise.
int waitFor(HttpClient& http, const std::string& server, const std::string& id);
// Polls a sweep until every child is final.
int waitForSweep(HttpClient& http, const std::string& server, const std::string& id);

// ---- Messages and output (client_output.cpp)

// "sandpile-client: message" on stderr.
void fail(const std::string& message);
// fail(message) and the hint to --help; returns kUsage.
int usageError(const std::string& message);
// The exit code for a response that is not a 2xx; prints why.
int reportFailure(const HttpResponse& r, const std::string& server);
// A 2xx answer.
bool ok(const HttpResponse& r);
// Seconds as "1h02m", "3m04s", "5s"; "?" when unknown.
std::string formatSeconds(double s);
// A number in printf's format; "-" when absent.
std::string formatNumber(const std::optional<double>& x, const char* format = "%.4g");
// A job's status document, one field a line.
void printStatus(const JobDocument& d);
// The status document of a 2xx answer; nothing (and a message) when it is not one.
std::optional<JobDocument> parseDocument(const HttpResponse& r);
// Writes a body to -o FILE, or default_file, or stdout when neither.
int output(const Options& o, const std::string& body, const std::string& default_file = "");
// A sweep's status line: status, counts, progress, ETA.
std::string sweepLine(const json& d);

}  // namespace sandpile::client::cli
