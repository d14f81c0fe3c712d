// sandpile-client's waiting (client_cli.h): polling a job or a sweep until it is final, with
// progress on stderr, and stopping (not the job) on Ctrl-C.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include "client_cli.h"

namespace sandpile::client::cli {
namespace {

volatile sig_atomic_t g_interrupted = 0;
extern "C" void onSigint(int) { g_interrupted = 1; }

// Sleeps up to `ms`, returning early on Ctrl-C.
void sleepInterruptibly(int ms) {
  for (int waited = 0; waited < ms && !g_interrupted; waited += 20)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

}  // namespace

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

}  // namespace sandpile::client::cli
