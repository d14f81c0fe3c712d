// The storage part of /health and /metrics (api_storage.cpp; docs/reliability.md "Storage
// faults"). Internal to the handlers.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "storage_health.h"

namespace sandpile::api_storage {

// /health's document: {"status": "ok"}, or "degraded" with each place's episode (place,
// reason, since, seconds, failed_writes).
nlohmann::json healthDocument(const StorageHealth& storage);
// The storage gauges and counters of /metrics, in the Prometheus text format.
std::string metricsText(const StorageHealth& storage, std::uint64_t store_bytes, std::uint64_t used_bytes,
                        double max_store_bytes);

}  // namespace sandpile::api_storage
