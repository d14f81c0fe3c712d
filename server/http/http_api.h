// The HTTP server of the job service (api/openapi.yaml is its contract): the cpp-httplib
// adapter over the handlers of api_handlers.h, with the connection handling that bounds what a
// client can hold (workers, queue, timeouts, header and body sizes; connection_pool.h).
// cpp-httplib appears in http_api.cpp and guarded_server.{h,cpp} alone (the latter: what the
// adapter needs below the library's public API).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "job_runner.h"
#include "job_store.h"
#include "sandpile/cost_model.h"
#include "sweep_service.h"

namespace sandpile {

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                    // 0: any free port (run() reports the one bound)
  std::string token;                  // when not empty, every route but /health needs
                                      // "Authorization: Bearer <token>"
  // Without a token the server binds only loopback addresses and checks Host against them;
  // insecure = true lets it bind another address without a token (then Host is checked
  // against that address, or not at all for a wildcard such as 0.0.0.0).
  bool insecure = false;
  std::size_t max_body_bytes = 1 << 20;  // request bodies, chunked ones included [bytes]
  // The per-job resource caps (sandpile/cost_model.h, docs/reliability.md "Input limits"), estimated
  // from the spec alone, and the bound on queued jobs. Defaults keep a 2-core, 23 GB machine
  // running two workers alive.
  double max_particle_steps = 2e12;   // particle-steps of one job [1]
  double max_particles = 1e6;         // peak particles of one job [1]
  double max_job_memory_bytes = 4.0 * 1024 * 1024 * 1024;  // peak memory of one job [bytes]
  std::int64_t max_queued_jobs = 20000;  // accepted jobs not yet started, sweeps' included [1]
  double max_profile_values = ResourceCaps{}.max_profile_values;  // kinetic-energy profile [1]
  ResourceCaps caps() const {
    return {max_particles, max_particle_steps, max_job_memory_bytes, max_profile_values};
  }
  std::size_t max_list_items = 16;    // names in a list parameter (channels)
  // HTTP workers and their queue: a connection whose request headers have arrived waits in
  // the queue for a worker; when the queue is full it is answered 503 with Retry-After.
  // Idle keep-alive connections and requests still arriving hold no worker.
  int http_threads = 8;               // HTTP worker threads
  int http_queue = 64;                // connections with a complete request waiting [count]
  int max_connections = 512;          // open connections; more are answered 503 [count]
  int retry_after_seconds = 1;        // Retry-After of a 503 [s]
  int read_timeout_ms = 5000;         // a request's headers and body must arrive within [ms]
  int write_timeout_ms = 5000;        // longest wait for the client to take response bytes [ms]
  int keep_alive_ms = 5000;           // an idle keep-alive connection is closed after [ms]
  int keep_alive_requests = 100;      // requests per connection before it is closed [count]
  std::size_t max_header_bytes = 8192;  // request line and headers together; more: 431 [bytes]
  SweepOptions sweeps;                // the sweeps' cost cap and default engine rate
};

// Whether a --host value is a loopback address (127.0.0.0/8, ::1, localhost).
bool isLoopbackHost(const std::string& host);
// The names a Host header may carry when no token is set (see ServerOptions::insecure); empty:
// Host is not checked.
std::vector<std::string> allowedHostNames(const std::string& host);

class HttpApi {
 public:
  HttpApi(JobStore& store, JobRunner& runner, ServerOptions options);
  ~HttpApi();
  HttpApi(const HttpApi&) = delete;
  HttpApi& operator=(const HttpApi&) = delete;

  // Binds, calls on_bound(actual_port) once listening, then serves until stop(); returns
  // false if it cannot bind. A stop() that comes before or while run() binds is not lost.
  bool run(const std::function<void(int)>& on_bound);
  // Stops serving (from any thread, e.g. a signal watcher); requests in flight finish.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sandpile
