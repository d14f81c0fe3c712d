// The API's side of storage faults (docs/reliability.md "Storage faults"): the 507 answers of
// POST /jobs and POST /sweeps while new work must wait for storage, and the storage part of
// /health and /metrics. The episodes themselves are the runner's (storage_health.h).
#include <cstdio>
#include <string>

#include "api_handlers.h"
#include "api_support.h"
#include "api_storage.h"
#include "job_document.h"

namespace sandpile {

using namespace api_detail;

namespace {

// Seconds a client waits before trying again: the runner probes a full store every
// storage_probe_seconds and an episode ends 2 s after its last failed write.
constexpr int kStorageRetryAfterSeconds = 5;

ApiResponse insufficientStorage(const std::string& detail) {
  ApiResponse response = problem(problems::kInsufficientStorage, detail,
                                 {{"retry_after_seconds", kStorageRetryAfterSeconds}});
  response.headers.emplace_back("Retry-After", std::to_string(kStorageRetryAfterSeconds));
  return response;
}

}  // namespace

std::optional<ApiResponse> ApiHandlers::storageFull() const {
  const auto why = runner_.storageRefusal();
  if (!why) return std::nullopt;
  return insufficientStorage("no new work is accepted now: " + *why + "; nothing was stored");
}

ApiResponse ApiHandlers::storageProblem(const StoreError& error) {
  runner_.storage().failed(StoragePlace::Store, error.what());
  return insufficientStorage(std::string("the store cannot write (") + error.what() +
                             "); nothing was stored, jobs already accepted wait and go on once it can");
}

// DELETE /jobs/{id}/outputs: a finished job's data deleted, the job kept.
ApiResponse ApiHandlers::deleteOutputs(const ApiRequest& request) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  if (!store_.deleteOutputs(request.id))
    return problem(problems::kJobNotReady,
                   std::string("job is ") + toString(job->status) +
                       "; only a finished job's outputs can be deleted (DELETE /jobs/" + request.id +
                       " dismisses it first)",
                   {{"job_status", toString(job->status)}});
  runner_.storage().succeeded(StoragePlace::Store);
  const auto now = store_.job(request.id);
  if (!now) return problem(problems::kNotFound, "no job " + request.id);
  return jsonResponse(200, {{"jobID", now->id},
                            {"status", toString(now->status)},
                            {"message", now->message},
                            {"store_used_bytes", store_.usedBytes()}});
}

namespace api_storage {

json healthDocument(const StorageHealth& storage) {
  json episodes = json::array();
  for (StoragePlace place : kStoragePlaces)
    if (const auto episode = storage.episode(place))
      episodes.push_back({{"place", toString(place)},
                          {"reason", episode->reason},
                          {"since", episode->since},
                          {"seconds", episode->seconds},
                          {"failed_writes", episode->errors}});
  if (episodes.empty()) return {{"status", "ok"}};
  return {{"status", "degraded"}, {"storage", episodes}};
}

std::string metricsText(const StorageHealth& storage, std::uint64_t store_bytes, std::uint64_t used_bytes,
                        double max_store_bytes) {
  std::string text =
      "# HELP sandpile_storage_degraded 1 while writes to the place fail (an episode), else 0.\n"
      "# TYPE sandpile_storage_degraded gauge\n";
  for (StoragePlace place : kStoragePlaces)
    text += std::string("sandpile_storage_degraded{place=\"") + toString(place) + "\"} " +
            (storage.episode(place) ? "1" : "0") + "\n";
  text +=
      "# HELP sandpile_storage_errors_total Writes that failed for want of storage (full, I/O error, "
      "read-only, no permission).\n"
      "# TYPE sandpile_storage_errors_total counter\n";
  for (StoragePlace place : kStoragePlaces)
    text += std::string("sandpile_storage_errors_total{place=\"") + toString(place) + "\"} " +
            std::to_string(storage.errorsTotal(place)) + "\n";
  char limit[64];
  std::snprintf(limit, sizeof limit, "%.0f", max_store_bytes);
  text +=
      "# HELP sandpile_store_bytes Bytes the store takes on its disk (database and write-ahead log).\n"
      "# TYPE sandpile_store_bytes gauge\n"
      "sandpile_store_bytes " +
      std::to_string(store_bytes) +
      "\n"
      "# HELP sandpile_store_used_bytes Bytes of the store's pages in use (what deleting a job's outputs "
      "brings down).\n"
      "# TYPE sandpile_store_used_bytes gauge\n"
      "sandpile_store_used_bytes " +
      std::to_string(used_bytes) +
      "\n"
      "# HELP sandpile_store_limit_bytes New work is refused (507) from this sandpile_store_used_bytes on "
      "(--max-store-mib).\n"
      "# TYPE sandpile_store_limit_bytes gauge\n"
      "sandpile_store_limit_bytes " +
      limit + "\n";
  return text;
}

}  // namespace api_storage
}  // namespace sandpile
