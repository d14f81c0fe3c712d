// The unit of each job-spec field, as api/job-spec.schema.json ends its description ("[d]",
// "[sqrt(d/g)]", ...; tests/field_units_test.cpp checks that the two agree): for the units line
// of a sweep's results table, whose first columns are its grid axes.
#pragma once

#include <map>
#include <string>

namespace sandpile {

// The unit of the field at path (e.g. "scene.feed.interval": "sqrt(d/g)"); "-" for a field
// that is not a physical quantity (a name, a switch, a seed) or is not a field.
inline std::string specFieldUnit(const std::string& path) {
  static const std::map<std::string, std::string> kUnits = {
      {"scene.table_width", "d"},
      {"scene.radius_min", "d"},
      {"scene.radius_max", "d"},
      {"scene.contact.k_n", "m g / d"},
      {"scene.contact.eta_n", "m sqrt(g/d)"},
      {"scene.contact.k_t", "m g / d"},
      {"scene.contact.eta_t", "m sqrt(g/d)"},
      {"scene.contact.mu", "1"},
      {"scene.freezing.speed", "sqrt(g d)"},
      {"scene.freezing.rest_time", "sqrt(d/g)"},
      {"scene.freezing.check_interval", "sqrt(d/g)"},
      {"scene.sleeping.speed", "sqrt(g d)"},
      {"scene.sleeping.rest_time", "sqrt(d/g)"},
      {"scene.sleeping.check_interval", "sqrt(d/g)"},
      {"scene.sleeping.wake_force", "m g"},
      {"scene.sleeping.wake_hops", "contacts"},
      {"scene.sleeping.force_steps", "steps"},
      {"scene.sleeping.margin", "d"},
      {"scene.feed.interval", "sqrt(d/g)"},
      {"scene.feed.height", "d"},
      {"scene.feed.exclusion", "d"},
      {"scene.feed.pauses.cycles", "1"},
      {"scene.feed.pauses.k_star", "m g d"},
      {"scene.feed.pauses.feed_time_min", "T"},
      {"scene.feed.pauses.feed_time_max", "T"},
      {"scene.feed.pauses.max_pause", "T"},
      {"scene.pile.slope", "1"},
      {"scene.pile.lattice_spacing", "d"},
      {"scene.pile.settle_time", "sqrt(d/g)"},
      {"scene.pile.seed", "1"},
      {"scene.pile.feed_interval", "sqrt(d/g)"},
      {"scene.pile.drift_window", "sqrt(d/g)"},
      {"scene.pile.drift_windows", "1"},
      {"scene.pile.count_tolerance", "1"},
      {"scene.pile.slope_tolerance", "1"},
      {"scene.pile.feed_max_time", "sqrt(d/g)"},
      {"scene.removal_depth", "d"},
      {"scene.removal_interval", "sqrt(d/g)"},
      {"run.dt", "sqrt(d/g)"},
      {"run.duration", "sqrt(d/g)"},
      {"run.transient", "sqrt(d/g)"},
      {"run.sample_interval", "sqrt(d/g)"},
      {"run.skin", "d"},
      {"run.max_overlap", "1"},
      {"run.max_kinetic_energy", "m g d"},
      {"run.watchdog_interval", "sqrt(d/g)"},
      {"observables.kinetic_energy_bin", "d"},
      {"analysis.spectrum.segment_length", "sqrt(d/g)"},
      {"analysis.fit.f_lo", "1/sqrt(d/g)"},
      {"analysis.fit.f_hi", "1/sqrt(d/g)"},
      {"analysis.fit.bins_per_decade", "1/decade"},
      {"analysis.avalanche.k_a", "m g d"},
      {"analysis.avalanche.k_eq", "m g d"},
      {"analysis.avalanche.mode_window_T", "T"},
      {"analysis.avalanche.gamma", "1"},
      {"analysis.avalanche.merge_gap", "sqrt(d/g)"},
      {"analysis.avalanche.hysteresis_factor", "1"},
  };
  const auto it = kUnits.find(path);
  return it == kUnits.end() ? "-" : it->second;
}

}  // namespace sandpile
