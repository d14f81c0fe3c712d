// sandpile-load-bench: keep-alive clients against a running sandpile-server, printing what
// they got (a bench program: figures, never pass/fail). scripts/load-bench.sh starts the server,
// the jobs and this program, and adds the server's memory.
//   sandpile-load-bench --server URL --job ID [--clients N] [--seconds S] [--interval-ms MS]
//                       [--csv-every K] [--token T]
// Each of N clients (default 50) keeps one connection and, every MS milliseconds (default
// 1000), asks GET /jobs/ID (a status poll), or, every K-th request (default 5), downloads
// GET /jobs/ID/series as CSV; for S seconds (default 60). Prints the requests served, the
// errors (no answer, or a status other than 200), and the latency of each kind (p50, p99, max).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "http_client.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Latencies {
  std::vector<double> status_ms, csv_ms;
  long errors = 0;
  long csv_bytes = 0;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto at = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(at, v.size() - 1)];
}

int usage(const std::string& why) {
  std::cerr << "sandpile-load-bench: " << why << "\n"
            << "usage: sandpile-load-bench --server URL --job ID [--clients N] [--seconds S]\n"
               "                           [--interval-ms MS] [--csv-every K] [--token T]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string server, job, token;
  int clients = 50, csv_every = 5;
  double seconds = 60, interval_ms = 1000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage("missing value after " + a);
    const std::string v = argv[++i];
    try {
      if (a == "--server") server = v;
      else if (a == "--job") job = v;
      else if (a == "--token") token = v;
      else if (a == "--clients") clients = std::stoi(v);
      else if (a == "--csv-every") csv_every = std::stoi(v);
      else if (a == "--seconds") seconds = std::stod(v);
      else if (a == "--interval-ms") interval_ms = std::stod(v);
      else return usage("unknown option " + a);
    } catch (const std::exception&) {
      return usage("bad value '" + v + "' for " + a);
    }
  }
  if (server.empty() || job.empty()) return usage("--server and --job are needed");
  if (clients < 1 || clients > 1000) return usage("--clients: allowed 1 to 1000");
  if (csv_every < 1) return usage("--csv-every: allowed >= 1");
  if (!(seconds > 0) || !(interval_ms >= 0)) return usage("--seconds > 0 and --interval-ms >= 0");

  std::mutex mutex;
  Latencies all;
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      sandpile::client::HttpClient http(server, token);
      Latencies mine;
      // Spread the clients over the first interval so that they do not fire together.
      auto next = start + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double, std::milli>(interval_ms * c / clients));
      for (long i = c; Clock::now() < end; ++i) {
        std::this_thread::sleep_until(next);
        next += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(interval_ms));
        const bool csv = i % csv_every == csv_every - 1;
        const auto t0 = Clock::now();
        const auto r = http.get(csv ? "/jobs/" + job + "/series" : "/jobs/" + job);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        if (!r.reached || r.status != 200) {
          ++mine.errors;
          continue;
        }
        (csv ? mine.csv_ms : mine.status_ms).push_back(ms);
        if (csv) mine.csv_bytes += static_cast<long>(r.body.size());
      }
      std::lock_guard<std::mutex> lock(mutex);
      all.status_ms.insert(all.status_ms.end(), mine.status_ms.begin(), mine.status_ms.end());
      all.csv_ms.insert(all.csv_ms.end(), mine.csv_ms.begin(), mine.csv_ms.end());
      all.errors += mine.errors;
      all.csv_bytes += mine.csv_bytes;
    });
  }
  for (std::thread& t : threads) t.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const std::size_t served = all.status_ms.size() + all.csv_ms.size();
  std::printf("clients %d, %.1f s, one request every %.0f ms per client, every %d-th a CSV\n", clients, elapsed,
              interval_ms, csv_every);
  std::printf("requests served %zu (%.1f /s), errors %ld\n", served, static_cast<double>(served) / elapsed,
              all.errors);
  std::printf("status poll: %zu, p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", all.status_ms.size(),
              percentile(all.status_ms, 0.5), percentile(all.status_ms, 0.99), percentile(all.status_ms, 1.0));
  std::printf("series CSV:  %zu, p50 %.2f ms, p99 %.2f ms, max %.2f ms, %.1f MB in all\n", all.csv_ms.size(),
              percentile(all.csv_ms, 0.5), percentile(all.csv_ms, 0.99), percentile(all.csv_ms, 1.0),
              static_cast<double>(all.csv_bytes) / 1e6);
  return all.errors == 0 ? 0 : 1;
}
