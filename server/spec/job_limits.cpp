// Admission limits (job_limits.h).
#include "job_limits.h"

#include <cmath>

#include "jobspec.h"
#include "sandpile/number_text.h"

namespace sandpile {

using json = nlohmann::json;

json toJson(const CostEstimate& e) {
  json out = {{"pile_particles", e.pile_particles}, {"table_particles", e.table_particles},
          {"walls", e.walls},                   {"fed_particles", e.fed_particles},
          {"mean_fed_particles", e.mean_fed_particles},
          {"peak_particles", e.peak_particles}, {"settle_steps", e.settle_steps},
          {"preparation_steps", e.preparation_steps}, {"pile_particle_steps", e.pile_particle_steps},
          {"preparation_fed", e.preparation_fed},
          {"run_steps", e.run_steps},           {"steps", e.steps},
          {"particle_steps", e.particle_steps}, {"samples", e.samples},
          {"channels", e.channels},             {"fft_samples", e.fft_samples},
          {"profile_bins", e.profile_bins},     {"profile_values", e.profile_values},
          {"particle_bytes", e.particle_bytes}, {"series_bytes", e.series_bytes},
          {"analysis_bytes", e.analysis_bytes}, {"memory_bytes", e.memory_bytes}};
  // Absent when every fed particle may stay (no removal, no table, or walls).
  if (std::isfinite(e.fed_capacity)) out["fed_capacity"] = e.fed_capacity;
  return out;
}

std::optional<CapRefusal> capRefusal(const JobConfig& config, const ResourceCaps& caps, const std::string& where) {
  const CostEstimate e = estimateCost(config);
  const std::vector<FieldError> errors = checkCaps(config, e, caps);
  if (errors.empty()) return std::nullopt;
  CapRefusal r;
  json list = json::array();
  std::string detail = where;
  for (const FieldError& error : errors) {
    FieldError named = error;
    named.path = where + error.path;
    list.push_back(toJson(named));
    detail += (detail.size() > where.size() ? "; " : "") + error.path + " = " + error.value + ": " + error.allowed;
  }
  r.detail = "the job exceeds this server's resource caps (estimated from the spec alone, "
             "sandpile/cost_model.h): " + detail;
  r.extra = {{"errors", list},
             {"cost", toJson(e)},
             {"caps",
              {{"max_particles", caps.max_particles},
               {"max_particle_steps", caps.max_particle_steps},
               {"max_memory_bytes", caps.max_memory_bytes},
               {"max_profile_values", caps.max_profile_values}}},
             {"estimate", e.particle_steps},
             {"cap", caps.max_particle_steps},
             {"particles", e.peak_particles},
             {"steps", e.steps}};
  return r;
}

std::optional<CapRefusal> queueRefusal(std::int64_t queued, std::int64_t adding, std::int64_t max_queued) {
  if (queued + adding <= max_queued) return std::nullopt;
  CapRefusal r;
  r.detail = std::to_string(queued) + " jobs are queued and " + std::to_string(adding) +
             " more would pass this server's bound of " + std::to_string(max_queued) +
             " queued jobs (server option --max-queued-jobs); retry when some have run";
  r.extra = {{"queued", queued}, {"adding", adding}, {"max_queued_jobs", max_queued}};
  return r;
}

}  // namespace sandpile
