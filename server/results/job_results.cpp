#include "job_results.h"

#include <cstdlib>
#include <stdexcept>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "analysis_output.h"
#include "jobspec.h"
#include "sandpile/number_text.h"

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

std::string kineticEnergyCsvHeader(const KineticEnergyBins& bins, const std::string& t_unit) {
  const std::string right = numberText(bins.right);
  // The units line (one pair per column, as every CSV of the service), then the description.
  std::string head = "# units: t=" + t_unit;
  for (std::size_t b = 0; b < bins.count; ++b) head += " " + numberText(bins.centre(b)) + "=m g d";
  head += "\n# kinetic-energy profile: t [" + t_unit +
          "], then per x bin the kinetic energy (translational + rotational) [m g d] of "
                     "the mobile particles in it; the header names each bin by its centre x [d]; "
                     "bins of width " + numberText(bins.width) + " over the table [" + numberText(bins.left) +
                     ", " + right + "], the last ending at " + right + "; particles with |x| > " + right +
                     " are in no bin\nt";
  for (std::size_t b = 0; b < bins.count; ++b) {
    head += ',';
    head += numberText(bins.centre(b));
  }
  head += '\n';
  return head;
}

void appendCsvNumber(std::string& out, double value) {
  char buffer[32];
  const int n = std::snprintf(buffer, sizeof buffer, "%.17g", value);
  out.append(buffer, static_cast<std::size_t>(std::max(n, 0)));
}

Series readSeriesCsv(std::istream& in) {
  std::string unitsLine, header, line;
  if (!std::getline(in, unitsLine) || unitsLine.rfind("# units:", 0) != 0)
    throw std::runtime_error("series CSV: line 1 is not the '# units:' line");
  if (!std::getline(in, header)) throw std::runtime_error("series CSV: no header row");
  std::vector<std::string> names;
  for (std::size_t start = 0;;) {
    const std::size_t comma = header.find(',', start);
    names.push_back(header.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  // Units may hold spaces ("m g d"): each runs from "name=" to the next " name=".
  Series series;
  std::size_t at = 8;  // after "# units:"
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string key = " " + names[c] + "=";
    const std::size_t found = unitsLine.find(key, at);
    if (found == std::string::npos)
      throw std::runtime_error("series CSV: no unit for column \"" + names[c] + "\"");
    const std::size_t begin = found + key.size();
    std::size_t end = std::string::npos;
    if (c + 1 < names.size()) end = unitsLine.find(" " + names[c + 1] + "=", begin);
    series.addColumn(names[c], unitsLine.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    at = end == std::string::npos ? unitsLine.size() : end;
  }
  std::size_t row = 2;
  while (std::getline(in, line)) {
    ++row;
    const char* p = line.c_str();
    for (std::size_t c = 0; c < names.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p || (*end != (c + 1 < names.size() ? ',' : '\0')))
        throw std::runtime_error("series CSV: line " + std::to_string(row) + ", column " +
                                 std::to_string(c + 1) + " is not a number");
      series.columns()[c].values.push_back(v);
      p = end + 1;
    }
  }
  return series;
}

std::string hexHash(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

nlohmann::json pilePreparationJson(const JobConfig& config, const PilePreparationRecord* record) {
  const PileConfig& p = config.scene.pile;
  nlohmann::json out = {{"preparation", toString(p.preparation)},
                        {"seed", pileSeed(config)},
                        {"seed_from", p.seed ? "scene.pile.seed" : "run.seed"}};
  if (p.preparation != PilePreparation::Fed) return out;
  out["feed_interval"] = p.feed_interval;
  out["drift_window"] = p.drift_window;
  out["survey_interval"] = kPileSurveyInterval;
  if (!record) {
    out["record"] = nullptr;
    out["note"] = "the job resumed from a checkpoint and the pile cache no longer holds the preparation's record";
    return out;
  }
  nlohmann::json windows = nlohmann::json::array();
  for (const PileWindow& w : record->windows)
    windows.push_back({{"end_time", w.end_time}, {"mean_count", w.mean_count}, {"mean_slope", w.mean_slope}});
  out["windows"] = std::move(windows);
  out["converged"] = true;
  out["converged_at"] = record->converged_at;
  out["fed"] = record->fed;
  out["removed"] = record->removed;
  out["lattice"] = {{"count", record->lattice.count}, {"slope", record->lattice.slope}};
  out["prepared"] = {{"count", record->prepared.count}, {"slope", record->prepared.slope}};
  return out;
}

nlohmann::json jobResults(const Simulation& sim, const ContactCalibration& contact,
                          const JobAnalysis& analysis, const RunTimings& t,
                          const PilePreparationRecord* pile_preparation) {
  const StageTimes& st = sim.stageTimes();
  nlohmann::json results = {
      {"spec", toJson(sim.config())},
      {"contact", toJson(contact)},
      {"stability_limits", toJson(stabilityLimits(sim.config()))},
      {"particles", sim.particles().mobileCount() + sim.sleepingCount()},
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
      {"resumed_from_step", t.resumed_from_step},
      {"pile", {{"built", t.pile_built}, {"seconds", t.pile_seconds}, {"particles", t.pile_particles}}},
      {"pile_preparation", pilePreparationJson(sim.config(), pile_preparation)},
      {"particle_steps_per_second",
       t.run_seconds > 0 ? static_cast<double>(t.particle_steps) / t.run_seconds : 0.0},
      {"stage_seconds",
       {{"neighbours", st.neighbours}, {"contacts", st.contacts}, {"integrate", st.integrate},
        {"observe", st.observe}, {"feed_remove", st.feed_remove}}},
      {"state_hash", hexHash(sim.stateHash())},
      {"warnings", stabilityWarnings(sim.config())},
  };
  if (!t.pile_cache_rejected.empty()) results["pile"]["cache_rejected"] = t.pile_cache_rejected;
  if (sim.config().scene.effects.sleeping) {
    const SleepStats& z = sim.sleepStats();
    results["sleeping"] = {
        {"asleep_now", sim.sleepingCount()},
        {"asleep_particle_time", static_cast<double>(z.asleep_particle_steps) * sim.config().run.dt},
        {"asleep_fraction", z.particle_steps > 0 ? static_cast<double>(z.asleep_particle_steps) /
                                                       static_cast<double>(z.particle_steps)
                                                 : 0.0},
        {"skipped_time", static_cast<double>(z.skipped_steps) * sim.config().run.dt},
        {"skipped_fraction", sim.stepCount() > 0 ? static_cast<double>(z.skipped_steps) /
                                                       static_cast<double>(sim.stepCount())
                                                 : 0.0},
        {"skips", z.skips},
        {"sleeps", z.sleeps},
        {"wakes", {{"approach", z.wakes_approach}, {"force", z.wakes_force}, {"neighbour", z.wakes_neighbour}}},
        {"energy_removed", z.energy_removed},
    };
  }
  results.update(analysisResults(analysis));
  return results;
}

nlohmann::json jobResults(const JobRun& run) {
  return jobResults(*run.simulation, run.contact, run.analysis, run.timings,
                    run.pile_preparation ? &*run.pile_preparation : nullptr);
}

SpectrumOutputs spectrumOutputs(const JobAnalysis& analysis) {
  SpectrumOutputs out;
  if (!hasSpectrum(analysis)) return out;
  std::ostringstream csv;
  writeSpectrumCsv(analysis, csv);
  out.csv = csv.str();
  out.json = spectrumJson(analysis).dump();
  return out;
}

}  // namespace sandpile
