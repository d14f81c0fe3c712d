// sandpile-server: the HTTP job service (api/openapi.yaml) over an SQLite store; the options
// are listed by usage() below and in README.md. Prints "listening on http://HOST:PORT" once it
// serves (port 0: any free port). Jobs found running in the store (a killed server) resume
// from their last checkpoints.
//
// Exposure: without a bearer token it binds only a loopback address (another one needs
// --insecure) and answers only requests whose Host names that address (DNS rebinding). The
// token comes from --token-file or $SANDPILE_TOKEN (argv, which other users can read in ps,
// still works as --token).
//
// SIGTERM/SIGINT: stop taking requests and jobs, write a final checkpoint of each running job,
// exit (status 0) within 5 s; a second signal, or 4.5 s without having stopped, exits at once
// (status 1); the jobs then resume from their previous checkpoints.
//
// The caps (docs/reliability.md "Input limits") refuse a job from its spec alone: peak particles
// (default 1e6), particle-steps (2e12), peak memory per job (4096 MiB) and accepted jobs not
// yet started (20000).
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include <fcntl.h>
#include <pthread.h>
#include <sys/file.h>
#include <unistd.h>

#include "http_api.h"
#include "job_runner.h"
#include "job_store.h"

using namespace sandpile;

namespace {

int usage(const std::string& why) {
  std::cerr << "sandpile-server: " << why << "\n"
            << "usage: sandpile-server [--host H] [--port P] [--db PATH] [--workers N]\n"
               "         [--token-file FILE | --token T] [--insecure]     (else $SANDPILE_TOKEN)\n"
               "         [--pile-cache DIR] [--checkpoint-interval S] [--progress-interval S] [--max-particle-steps X]\n"
               "         [--max-particles N] [--max-job-memory MIB] [--max-queued-jobs N]\n"
               "         [--max-profile-values N]\n"
               "         [--max-sweep-cpu-hours H] [--sweep-rate R] [--max-process-ends N]\n"
               "         [--max-store-mib MIB] [--min-free-mib MIB]\n"
               "         [--http-threads N] [--http-queue N] [--max-connections N] [--retry-after S]\n"
               "         [--read-timeout-ms MS] [--write-timeout-ms MS] [--keep-alive-ms MS]\n"
               "         [--keep-alive-requests N] [--max-header-bytes B] [--max-body-bytes B]\n"
               "         [--max-list-items N]\n";
  return 2;
}

// An integer option within [lo, hi], or the usage error naming option, value and range.
bool intOption(const std::string& name, const std::string& text, long long lo, long long hi, long long* out,
               std::string* why) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || value < lo || value > hi) {
    *why = name + ": value '" + text + "'; allowed an integer in [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]";
    return false;
  }
  *out = value;
  return true;
}

// The token file's first line (without its line end); refused when missing or empty.
bool readTokenFile(const std::string& path, std::string* token, std::string* why) {
  std::ifstream in(path);
  if (!in) {
    *why = "--token-file: cannot read '" + path + "'";
    return false;
  }
  std::getline(in, *token);
  while (!token->empty() && (token->back() == '\r' || token->back() == ' ')) token->pop_back();
  if (token->empty()) {
    *why = "--token-file: '" + path + "' holds no token on its first line";
    return false;
  }
  return true;
}

// One server per store: a second one would resume the same jobs, and both would run them and
// write their rows (seen: "job store: job ... has 24630 series rows stored, more than the 24330
// given"). An exclusive flock on DB.lock, held until the process ends (the kernel drops it also
// on a crash or kill -9), refuses the second before it touches the store. Tools that open the
// store while the server runs (sandpile-sweep export and import) do not take it.
int lockStore(const std::string& db) {
  const std::string path = db + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open the store's lock file " + path + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK)
      throw std::runtime_error("another sandpile-server is using the store " + db + " (it holds " + path +
                               "): stop it first, or give this one another --db");
    throw std::runtime_error("cannot lock " + path + ": " + std::strerror(err));
  }
  return fd;
}

}  // namespace

int main(int argc, char** argv) {
  ServerOptions server;
  RunnerOptions runner;
  runner.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string db = "var/sandpile.db";
  std::string token_file;
  bool token_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--insecure") {
      server.insecure = true;
      continue;
    }
    if (i + 1 >= argc) return usage("missing value after " + a);
    const std::string v = argv[++i];
    long long n = 0;
    std::string why;
    const auto integer = [&](long long lo, long long hi) {
      if (!intOption(a, v, lo, hi, &n, &why)) throw std::invalid_argument(why);
      return n;
    };
    try {
      if (a == "--host") server.host = v;
      else if (a == "--port") server.port = std::stoi(v);
      else if (a == "--db") db = v;
      else if (a == "--workers") runner.workers = std::stoi(v);
      else if (a == "--token") server.token = v, token_given = true;
      else if (a == "--token-file") token_file = v;
      else if (a == "--pile-cache") runner.pile_cache = v;
      else if (a == "--checkpoint-interval") runner.checkpoint_interval = std::stod(v);
      else if (a == "--progress-interval") runner.progress_interval = std::stod(v);
      else if (a == "--max-particle-steps") server.max_particle_steps = std::stod(v);
      else if (a == "--max-particles") server.max_particles = std::stod(v);
      else if (a == "--max-job-memory") server.max_job_memory_bytes = std::stod(v) * 1024 * 1024;
      else if (a == "--max-queued-jobs") server.max_queued_jobs = std::stoll(v);
      else if (a == "--max-profile-values") server.max_profile_values = std::stod(v);
      else if (a == "--max-sweep-cpu-hours") server.sweeps.max_cpu_hours = std::stod(v);
      else if (a == "--sweep-rate") server.sweeps.default_rate = std::stod(v);
      else if (a == "--max-process-ends") runner.max_process_ends = std::stoi(v);
      else if (a == "--max-store-mib") runner.max_store_bytes = static_cast<double>(integer(1, 1LL << 30)) * 1024 * 1024;
      else if (a == "--min-free-mib") runner.min_free_bytes = static_cast<double>(integer(0, 1LL << 30)) * 1024 * 1024;
      else if (a == "--http-threads") server.http_threads = static_cast<int>(integer(1, 256));
      else if (a == "--http-queue") server.http_queue = static_cast<int>(integer(0, 4096));
      else if (a == "--retry-after") server.retry_after_seconds = static_cast<int>(integer(1, 3600));
      else if (a == "--max-connections") server.max_connections = static_cast<int>(integer(1, 10000));
      else if (a == "--read-timeout-ms") server.read_timeout_ms = static_cast<int>(integer(100, 600000));
      else if (a == "--write-timeout-ms") server.write_timeout_ms = static_cast<int>(integer(100, 600000));
      else if (a == "--keep-alive-ms") server.keep_alive_ms = static_cast<int>(integer(0, 600000));
      else if (a == "--keep-alive-requests") server.keep_alive_requests = static_cast<int>(integer(1, 100000));
      else if (a == "--max-header-bytes") server.max_header_bytes = static_cast<std::size_t>(integer(1024, 8192));
      else if (a == "--max-body-bytes") server.max_body_bytes = static_cast<std::size_t>(integer(1024, 64 << 20));
      else if (a == "--max-list-items") server.max_list_items = static_cast<std::size_t>(integer(1, 1024));
      else return usage("unknown option " + a);
    } catch (const std::invalid_argument& e) {
      return usage(why.empty() ? "bad value '" + v + "' for " + a : why);
    } catch (const std::exception&) {
      return usage("bad value '" + v + "' for " + a);
    }
  }
  if (!token_file.empty()) {
    if (token_given) return usage("--token and --token-file: give one of them");
    std::string why;
    if (!readTokenFile(token_file, &server.token, &why)) return usage(why);
  } else if (!token_given) {
    if (const char* env = std::getenv("SANDPILE_TOKEN")) server.token = env;
  }
  if (server.port < 0 || server.port > 65535) return usage("--port must be in [0, 65535]");
  if (runner.workers < 1) return usage("--workers must be at least 1");
  if (runner.max_process_ends < 1) return usage("--max-process-ends must be at least 1");
  if (!(runner.checkpoint_interval > 0)) return usage("--checkpoint-interval must be > 0");
  if (!(runner.progress_interval >= 0.01 && runner.progress_interval <= 3600))
    return usage("--progress-interval must be in [0.01, 3600] seconds");
  if (!(server.sweeps.max_cpu_hours > 0)) return usage("--max-sweep-cpu-hours must be > 0");
  if (!(server.max_particle_steps > 0 && std::isfinite(server.max_particle_steps)))
    return usage("--max-particle-steps must be a finite number > 0");
  if (!(server.max_particles >= 1 && std::isfinite(server.max_particles)))
    return usage("--max-particles must be a finite number >= 1");
  if (!(server.max_job_memory_bytes >= 64.0 * 1024 * 1024 && std::isfinite(server.max_job_memory_bytes)))
    return usage("--max-job-memory must be a finite number of MiB >= 64");
  if (server.max_queued_jobs < 1) return usage("--max-queued-jobs must be at least 1");
  if (!(server.max_profile_values >= 0 && std::isfinite(server.max_profile_values)))
    return usage("--max-profile-values must be a finite number >= 0");
  runner.caps = server.caps();  // the runner checks them once more before each job
  if (!(server.sweeps.default_rate > 0)) return usage("--sweep-rate must be > 0 (particle-steps per second)");
  if (token_given && server.token.empty()) return usage("--token: the token is empty");
  if (server.token.empty() && !isLoopbackHost(server.host) && !server.insecure)
    return usage("--host " + server.host +
                 " is not a loopback address and no token is set: anyone who can reach it could run "
                 "jobs. Set a token (--token-file FILE or $SANDPILE_TOKEN), bind 127.0.0.1, or pass "
                 "--insecure to serve it without one");
  // SIGINT/SIGTERM end the server in an orderly way, handled by one thread with sigwait.
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGINT);
  sigaddset(&stopSignals, SIGTERM);
  sigaddset(&stopSignals, SIGUSR2);  // main's own wake-up of the stopper, never a user's stop
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  std::error_code ec;
  const auto folder = std::filesystem::path(db).parent_path();
  if (!folder.empty()) std::filesystem::create_directories(folder, ec);
  try {
    [[maybe_unused]] const int lock = lockStore(db);  // held until the process ends
    JobStore store(db);
    JobRunner jobs(store, runner);
    HttpApi api(store, jobs, server);
    std::atomic<bool> done{false};
    std::thread stopper([&] {
      int sig = 0;
      sigwait(&stopSignals, &sig);
      if (sig == SIGUSR2) return;  // main's own wake-up: run() ended by itself
      std::fprintf(stderr, "sandpile-server: signal %d: stopping (a second signal exits at once)\n", sig);
      jobs.requestStop();  // running jobs checkpoint and stop; main joins them below
      api.stop();
      const timespec limit{4, 500'000'000};
      // A second signal exits at once even when the orderly stop has finished meanwhile (it
      // was sent first); main's wake-up means the stop finished in time.
      const int second = sigtimedwait(&stopSignals, nullptr, &limit);
      if (second == SIGUSR2 || (second < 0 && done)) return;
      std::fputs("sandpile-server: exiting now, without waiting for the jobs\n", stderr);
      std::_Exit(1);
    });
    if (server.token.empty() && !isLoopbackHost(server.host))
      std::fprintf(stderr, "sandpile-server: warning: --insecure: %s serves without a token\n",
                   server.host.c_str());
    // The store's jobs are resumed once the port is bound: a server that cannot listen (its
    // port taken) exits without having run, and checkpointed, any of them.
    const bool ok = api.run([&](int port) {
      jobs.resumeFromStore();
      std::printf("listening on http://%s:%d\n", server.host.c_str(), port);
      std::fflush(stdout);
    });
    jobs.stop();  // final checkpoints written, workers joined
    // Wake the stopper (waiting for a first or a second signal) before api goes away.
    done = true;
    pthread_kill(stopper.native_handle(), SIGUSR2);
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
