// sandpile-server: the HTTP job service (api/openapi.yaml) over an SQLite store.
//   sandpile-server [--host H] [--port P] [--db PATH] [--workers N] [--token T]
//                   [--pile-cache DIR] [--checkpoint-interval S] [--max-particle-steps X]
//                   [--max-particles N] [--max-job-memory MIB] [--max-queued-jobs N]
// The caps (docs/reliability-limits.md) refuse a job from its spec alone: peak particles
// (default 1e6), particle-steps (2e12), peak memory per job (4096 MiB) and accepted jobs not
// yet started (20000).
// Prints "listening on http://HOST:PORT" once it serves (port 0: any free port). Jobs found
// running in the store (a killed server) resume from their last checkpoints.
#include <cmath>
#include <csignal>
#include <cstdio>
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
               "                       [--max-particles N] [--max-job-memory MIB] [--max-queued-jobs N]\n"
               "                       [--max-sweep-cpu-hours H] [--sweep-rate R]\n";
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
      else if (a == "--max-particles") server.max_particles = std::stod(v);
      else if (a == "--max-job-memory") server.max_job_memory_bytes = std::stod(v) * 1024 * 1024;
      else if (a == "--max-queued-jobs") server.max_queued_jobs = std::stoll(v);
      else if (a == "--max-sweep-cpu-hours") server.sweeps.max_cpu_hours = std::stod(v);
      else if (a == "--sweep-rate") server.sweeps.default_rate = std::stod(v);
      else return usage("unknown option " + a);
    } catch (const std::exception&) {
      return usage("bad value '" + v + "' for " + a);
    }
  }
  if (server.port < 0 || server.port > 65535) return usage("--port must be in [0, 65535]");
  if (runner.workers < 1) return usage("--workers must be at least 1");
  if (!(runner.checkpoint_interval > 0)) return usage("--checkpoint-interval must be > 0");
  if (!(server.sweeps.max_cpu_hours > 0)) return usage("--max-sweep-cpu-hours must be > 0");
  if (!(server.max_particle_steps > 0 && std::isfinite(server.max_particle_steps)))
    return usage("--max-particle-steps must be a finite number > 0");
  if (!(server.max_particles >= 1 && std::isfinite(server.max_particles)))
    return usage("--max-particles must be a finite number >= 1");
  if (!(server.max_job_memory_bytes >= 64.0 * 1024 * 1024 && std::isfinite(server.max_job_memory_bytes)))
    return usage("--max-job-memory must be a finite number of MiB >= 64");
  if (server.max_queued_jobs < 1) return usage("--max-queued-jobs must be at least 1");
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
    std::thread stopper([&] {
      int sig = 0;
      sigwait(&stopSignals, &sig);
      api.stop();
    });
    const bool ok = api.run([&](int port) {
      std::printf("listening on http://%s:%d\n", server.host.c_str(), port);
      std::fflush(stdout);
    });
    // Wake the stopper if no signal came (run() ended on its own), before api goes away.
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
