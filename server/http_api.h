// The HTTP API of the job service (api/openapi.yaml is its contract): job specs in, status
// documents in OGC API - Processes vocabulary, series, spectra and results out, errors as
// RFC 9457 problem documents. The HTTP library (cpp-httplib) appears in http_api.cpp alone;
// the handlers there are plain request -> response functions that do not throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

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
  std::size_t max_body_bytes = 1 << 20;  // request bodies, chunked ones included [bytes]
  // The per-job resource caps (sandpile/cost_model.h, docs/reliability-limits.md), estimated
  // from the spec alone, and the bound on queued jobs. Defaults keep a 2-core, 23 GB machine
  // running two workers alive.
  double max_particle_steps = 2e12;   // particle-steps of one job [1]
  double max_particles = 1e6;         // peak particles of one job [1]
  double max_job_memory_bytes = 4.0 * 1024 * 1024 * 1024;  // peak memory of one job [bytes]
  std::int64_t max_queued_jobs = 20000;  // accepted jobs not yet started, sweeps' included [1]
  ResourceCaps caps() const { return {max_particles, max_particle_steps, max_job_memory_bytes}; }
  int http_threads = 8;               // bounded HTTP thread pool
  SweepOptions sweeps;                // the sweeps' cost cap and default engine rate
};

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
