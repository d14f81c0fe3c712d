// sandpile-server: the HTTP job service (api/openapi.yaml) over an SQLite store.
//   sandpile-server [--host H] [--port P] [--db PATH] [--workers N] [--token T]
//                   [--pile-cache DIR] [--checkpoint-interval S] [--max-particle-steps X]
//                   [--max-process-ends N]
// Prints "listening on http://HOST:PORT" once it serves (port 0: any free port). Jobs found
// running in the store (a killed server) resume from their last checkpoints.
// SIGTERM/SIGINT: stop taking requests and jobs, write a final checkpoint of each running job,
// exit (status 0) within 5 s; a second signal, or 4.5 s without having stopped, exits at once
// (status 1); the jobs then resume from their previous checkpoints.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>

#include <pthread.h>

#include "http_api.h"
#include "job_runner.h"
#include "job_store.h"

using namespace sandpile;

namespace {

int usage(const std::string& why) {
  std::cerr << "sandpile-server: " << why << "\n"
            << "usage: sandpile-server [--host H] [--port P] [--db PATH] [--workers N] [--token T]\n"
               "                       [--pile-cache DIR] [--checkpoint-interval S] [--max-particle-steps X]\n"
               "                       [--max-sweep-cpu-hours H] [--sweep-rate R] [--max-process-ends N]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  ServerOptions server;
  RunnerOptions runner;
  runner.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string db = "var/sandpile.db";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage("missing value after " + a);
    const std::string v = argv[++i];
    try {
      if (a == "--host") server.host = v;
      else if (a == "--port") server.port = std::stoi(v);
      else if (a == "--db") db = v;
      else if (a == "--workers") runner.workers = std::stoi(v);
      else if (a == "--token") server.token = v;
      else if (a == "--pile-cache") runner.pile_cache = v;
      else if (a == "--checkpoint-interval") runner.checkpoint_interval = std::stod(v);
      else if (a == "--max-particle-steps") server.max_particle_steps = std::stod(v);
      else if (a == "--max-sweep-cpu-hours") server.sweeps.max_cpu_hours = std::stod(v);
      else if (a == "--sweep-rate") server.sweeps.default_rate = std::stod(v);
      else if (a == "--max-process-ends") runner.max_process_ends = std::stoi(v);
      else return usage("unknown option " + a);
    } catch (const std::exception&) {
      return usage("bad value '" + v + "' for " + a);
    }
  }
  if (server.port < 0 || server.port > 65535) return usage("--port must be in [0, 65535]");
  if (runner.workers < 1) return usage("--workers must be at least 1");
  if (runner.max_process_ends < 1) return usage("--max-process-ends must be at least 1");
  if (!(runner.checkpoint_interval > 0)) return usage("--checkpoint-interval must be > 0");
  if (!(server.sweeps.max_cpu_hours > 0)) return usage("--max-sweep-cpu-hours must be > 0");
  if (!(server.sweeps.default_rate > 0)) return usage("--sweep-rate must be > 0 (particle-steps per second)");

  // SIGINT/SIGTERM end the server in an orderly way, handled by one thread with sigwait.
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGINT);
  sigaddset(&stopSignals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  std::error_code ec;
  const auto folder = std::filesystem::path(db).parent_path();
  if (!folder.empty()) std::filesystem::create_directories(folder, ec);
  try {
    JobStore store(db);
    JobRunner jobs(store, runner);
    jobs.resumeFromStore();
    HttpApi api(store, jobs, server);
    std::atomic<bool> done{false};
    std::thread stopper([&] {
      int sig = 0;
      sigwait(&stopSignals, &sig);
      if (done) return;  // main's own wake-up: run() ended by itself
      std::fprintf(stderr, "sandpile-server: signal %d: stopping (a second signal exits at once)\n", sig);
      jobs.requestStop();  // running jobs checkpoint and stop; main joins them below
      api.stop();
      const timespec limit{4, 500'000'000};
      sigtimedwait(&stopSignals, nullptr, &limit);  // a second signal, or the time is up
      if (done) return;
      std::fputs("sandpile-server: exiting now, without waiting for the jobs\n", stderr);
      std::_Exit(1);
    });
    const bool ok = api.run([&](int port) {
      std::printf("listening on http://%s:%d\n", server.host.c_str(), port);
      std::fflush(stdout);
    });
    jobs.stop();  // final checkpoints written, workers joined
    // Wake the stopper (waiting for a first or a second signal) before api goes away.
    done = true;
    pthread_kill(stopper.native_handle(), SIGTERM);
    stopper.join();
    if (!ok) {
      std::cerr << "sandpile-server: cannot listen on " << server.host << ":" << server.port << "\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "sandpile-server: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
