#include "job_results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "analysis_output.h"
#include "jobspec.h"

namespace sandpile {

nlohmann::json toJson(const ContactCalibration& c) {
  auto atDt = [](const RestitutionAtDt& r) {
    return nlohmann::json{{"mean", r.mean}, {"min", r.min}, {"max", r.max}};
  };
  return {{"restitution_table", c.restitution_table},
          {"restitution_pair", c.restitution_pair},
          {"contact_time", c.contact_time},
          {"dt_converged", c.dt_converged},
          {"restitution_table_at_dt", atDt(c.restitution_table_at_dt)},
          {"restitution_pair_at_dt", atDt(c.restitution_pair_at_dt)},
          {"onsets", c.onsets},
          {"restitution_table_closed_form", c.restitution_table_closed_form},
          {"restitution_pair_closed_form", c.restitution_pair_closed_form},
          {"dt_stable", c.dt_stable},
          {"tangential_rate", c.tangential_rate}};
}

nlohmann::json toJson(const std::vector<StabilityLimit>& limits) {
  nlohmann::json out = nlohmann::json::array();
  for (const StabilityLimit& l : limits)
    out.push_back({{"mode", l.mode},
                   {"k_over_m", l.k_over_m},
                   {"c_over_m", l.c_over_m},
                   {"dt_limit", std::isfinite(l.dt_limit) && !l.unstable_at_every_dt
                                    ? nlohmann::json(l.dt_limit)
                                    : nlohmann::json(nullptr)},
                   {"unstable_at_every_dt", l.unstable_at_every_dt},
                   {"rate", l.rate}});
  return out;
}

std::string seriesCsvHeader(const std::vector<std::string>& names,
                            const std::vector<std::string>& units) {
  std::string head = "# units:";
  for (std::size_t c = 0; c < names.size(); ++c) head += " " + names[c] + "=" + units[c];
  head += "\n";
  for (std::size_t c = 0; c < names.size(); ++c) head += (c ? "," : "") + names[c];
  return head + "\n";
}

void appendCsvNumber(std::string& out, double value) {
  char buffer[32];
  const int n = std::snprintf(buffer, sizeof buffer, "%.17g", value);
  out.append(buffer, static_cast<std::size_t>(std::max(n, 0)));
}

std::string hexHash(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

nlohmann::json jobResults(const Simulation& sim, const ContactCalibration& contact,
                          const JobAnalysis& analysis, const RunTimings& t) {
  const StageTimes& st = sim.stageTimes();
  nlohmann::json results = {
      {"spec", toJson(sim.config())},
      {"contact", toJson(contact)},
      {"stability_limits", toJson(stabilityLimits(sim.config()))},
      {"particles", sim.particles().mobileCount()},
      {"particles_with_table", sim.particleCount()},
      {"initial_particles", t.pile_particles},
      {"removed", sim.removedCount()},
      {"fed", sim.fedCount()},
      {"steps", sim.stepCount()},
      {"sim_time", sim.time()},
      {"samples", sim.series().rows()},
      {"wall_seconds", t.wall_seconds},
      {"run_seconds", t.run_seconds},
      {"calibration_seconds", t.calibration_seconds},
      {"analysis_seconds", t.analysis_seconds},
      {"resumed", t.resumed},
      {"pile", {{"built", t.pile_built}, {"seconds", t.pile_seconds}, {"particles", t.pile_particles}}},
      {"particle_steps_per_second",
       t.run_seconds > 0 ? static_cast<double>(t.particle_steps) / t.run_seconds : 0.0},
      {"stage_seconds",
       {{"neighbours", st.neighbours}, {"contacts", st.contacts}, {"integrate", st.integrate},
        {"observe", st.observe}, {"feed_remove", st.feed_remove}}},
      {"state_hash", hexHash(sim.stateHash())},
      {"warnings", stabilityWarnings(sim.config())},
  };
  results.update(analysisResults(analysis));
  return results;
}

}  // namespace sandpile
