// The admission limits of the job service (docs/reliability.md "Input limits"): the per-job resource
// caps of the cost model (sandpile/cost_model.h) turned into the members of a 422 problem, and
// the bound on queued jobs. Pure: no HTTP, no store; the handlers call these.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "sandpile/config.h"
#include "sandpile/cost_model.h"

namespace sandpile {

// Why a job (or a sweep's child) is refused: the problem's detail and its extra members.
struct CapRefusal {
  std::string detail;
  nlohmann::json extra;  // "errors": [{path, value, allowed}] (one per cap exceeded), "cost":
                         // the whole estimate, "caps": the three caps, and, as before, "estimate"
                         // (particle-steps), "cap" (its cap), "particles", "steps"
};

// nullopt when the job is within every cap. `where` prefixes the detail (e.g. a sweep's grid
// point) and the error paths ("grid point {...}: ").
std::optional<CapRefusal> capRefusal(const JobConfig& config, const ResourceCaps& caps,
                                     const std::string& where = "");

// nullopt when `adding` more jobs keep the queued (accepted, not started) ones within
// max_queued; otherwise the 503's detail and members ("queued", "adding", "max_queued_jobs").
std::optional<CapRefusal> queueRefusal(std::int64_t queued, std::int64_t adding, std::int64_t max_queued);

// The estimate as JSON: every member of CostEstimate, by its name (fed_capacity only when finite).
nlohmann::json toJson(const CostEstimate& estimate);

}  // namespace sandpile
