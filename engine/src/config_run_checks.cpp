// Range checks of the run, the analysis, the observables and the dt guard (validate(),
// config.cpp, calls them after the scene's). Paths are the job spec's.
#include "config_checker.h"
#include "sandpile/calibration.h"
#include "sandpile/contact_law_table.h"
#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/observable_table.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace sandpile::config_checks {

// An effect's cadence: at least one step, at most 1e4 time units (its effect runs at least
// once in a run that long).
void checkInterval(const std::string& path, double interval, const RunConfig& r, bool dtOk,
                   Checker& check) {
  if (dtOk)
    check.check(path, interval, closed(r.dt, 1.0e4), "(lower bound run.dt)");
  else
    check.check(path, interval, leftOpen(0.0, 1.0e4));
}

// Returns whether run.sample_interval is valid (the analysis bounds depend on it).
bool checkRun(const RunConfig& r, Checker& check) {
  const bool dtOk = check.check("run.dt", r.dt, closed(kMinDt, 0.1));
  const bool durationOk = check.check("run.duration", r.duration, closed(0.0, kMaxTime));
  check.check("run.transient", r.transient, closed(0.0, kMaxTime));
  // At least one step between samples; at least one sample in a non-empty run.
  Range sample = dtOk ? atLeast(r.dt) : greaterThan(0.0);
  sample.hi = kMaxTime;
  std::string note = dtOk ? "(lower bound run.dt" : "";
  if (durationOk && r.duration > 0) {
    sample.hi = r.duration;
    note += note.empty() ? "(upper bound run.duration" : ", upper bound run.duration";
  }
  if (!note.empty()) note += ")";
  const bool sampleOk = check.check("run.sample_interval", r.sample_interval, sample, note);
  check.check("run.skin", r.skin, leftOpen(0.0, 2.0));
  check.check("run.max_overlap", r.max_overlap, leftOpen(0.0, 1.0));
  check.check("run.max_kinetic_energy", r.max_kinetic_energy, leftOpen(0.0, 1e12));
  checkInterval("run.watchdog_interval", r.watchdog_interval, r, dtOk, check);
  return sampleOk;
}

// The fit points fitPowerLaw finds in the open range (f_lo, f_hi) of a spectrum with
// frequencies k / (L dt_s), k = 1 .. floor(L/2): periodogram points, or non-empty log10 bins
// (spectrum.h). Mirrors spectrum.cpp, including its relative 1e-9 margin at the bounds.
// Counting stops at fit.min_points, so it is cheap whatever L.
static int fitPointCount(const PowerLawFitConfig& fit, double samples, double dt_s) {
  const double df = 1.0 / (samples * dt_s);
  const double lo = fit.f_lo * (1.0 + 1e-9), hi = fit.f_hi * (1.0 - 1e-9);
  const double kMax = std::floor(samples / 2);
  auto binOf = [&](double k) {
    return std::floor(fit.bins_per_decade * std::log10(k * df / fit.f_lo));
  };
  double k = std::max(1.0, std::floor(lo / df));
  while (!(k * df > lo)) ++k;
  int points = 0;
  while (k <= kMax && k * df < hi && points < fit.min_points) {
    ++points;
    if (fit.binning == FitBinning::None) {
      k += 1;
      continue;
    }
    // Jump to the first frequency of a later bin (then correct the round-off of the jump).
    const double bin = binOf(k);
    double next = std::max(k + 1, std::ceil(fit.f_lo * std::pow(10.0, (bin + 1) / fit.bins_per_decade) / df));
    while (next > k + 1 && binOf(next - 1) > bin) --next;
    while (binOf(next) <= bin) ++next;
    k = next;
  }
  return points;
}

// The analysis settings. Plain ranges always; the bounds that involve the run (sample interval,
// Nyquist frequency) only when the analysis is enabled (otherwise nothing uses them) and
// run.sample_interval is itself valid. A series shorter than one segment is not an error: a
// job may want only T_a, the modes and f(w), and the default spec (duration 100, segment 1e4)
// must stay valid; analyseSeries then skips the spectra with a note (docs/analysis.md).
void checkAnalysis(const AnalysisConfig& a, const RunConfig& r, bool sampleOk, Checker& check) {
  const bool runOk = a.enabled && sampleOk;
  const double dt_s = r.sample_interval;

  const SpectrumConfig& s = a.spectrum;
  bool segmentOk = false;
  if (runOk) {
    segmentOk = check.check("analysis.spectrum.segment_length", s.segment_length,
                            closed(2 * dt_s, std::min(kMaxTime, kMaxSegmentSamples * dt_s)),
                            "(lower bound 2 * run.sample_interval, upper bound 1e7 and 1e9 samples "
                            "of run.sample_interval)");
  } else {
    segmentOk = check.check("analysis.spectrum.segment_length", s.segment_length, leftOpen(0.0, kMaxTime));
  }

  const PowerLawFitConfig& f = a.fit;
  bool loOk = false;
  if (runOk && segmentOk) {
    // Below the lowest frequency 1 / segment_length the range holds no periodogram point.
    loOk = check.check("analysis.fit.f_lo", f.f_lo, closed(1.0 / s.segment_length, kMaxFrequency),
                       "(lower bound 1 / analysis.spectrum.segment_length)");
  } else {
    loOk = check.check("analysis.fit.f_lo", f.f_lo, leftOpen(0.0, kMaxFrequency));
  }
  Range hiRange = leftOpen(loOk ? f.f_lo : 0.0, kMaxFrequency);
  std::string hiNote = loOk ? "(lower bound analysis.fit.f_lo" : "";
  if (runOk) {
    hiRange.hi = 1.0 / (2 * dt_s);  // Nyquist
    hiNote += hiNote.empty() ? "(upper bound" : ", upper bound";
    hiNote += " the Nyquist frequency 1 / (2 run.sample_interval)";
  }
  if (!hiNote.empty()) hiNote += ")";
  const bool hiOk = check.check("analysis.fit.f_hi", f.f_hi, hiRange, hiNote);
  const bool binsOk = f.bins_per_decade >= 1 && f.bins_per_decade <= 1000;
  if (!binsOk) check.fail("analysis.fit.bins_per_decade", std::to_string(f.bins_per_decade), "[1, 1000]");
  if (runOk && segmentOk && loOk && hiOk && binsOk) {
    const double samples = std::round(s.segment_length / dt_s);
    const int points = fitPointCount(f, samples, dt_s);
    if (points < f.min_points) {
      check.fail("analysis.fit",
                 "(f_lo, f_hi) = (" + formatNumber(f.f_lo) + ", " + formatNumber(f.f_hi) + ") holds " +
                     std::to_string(points) + (f.binning == FitBinning::None ? " frequencies" : " bins"),
                 "at least " + std::to_string(f.min_points) +
                     " fit points; the frequencies are k / analysis.spectrum.segment_length");
    }
  }

  const AvalancheAnalysisConfig& v = a.avalanche;
  check.check("analysis.avalanche.k_a", v.k_a, leftOpen(0.0, 1e6));
  check.check("analysis.avalanche.k_eq", v.k_eq, closed(0.0, 1e6));
  check.check("analysis.avalanche.mode_window_T", v.mode_window_T, leftOpen(0.0, kMaxTime));
  check.check("analysis.avalanche.gamma", v.gamma, {0.5, 1.0, false, true});
  check.check("analysis.avalanche.merge_gap", v.merge_gap, closed(0.0, kMaxTime));
  check.check("analysis.avalanche.hysteresis_factor", v.hysteresis_factor, leftOpen(0.0, 1.0));
}

// The dt guard (physics notes §3): refuse a dt above the integrator's stability limit on any
// damped linear contact mode of the scene (calibration.h). Modes unstable at every dt (an
// undamped one under AB2, as the paper's 2D tangential spring) cannot be refused, since the
// paper runs with one: the results warn about them instead.
void checkStability(const JobConfig& config, Checker& check) {
  // A law whose history is AB2 reads the previous step's velocities, which only AB2 keeps.
  const TangentialLawInfo& law = lawInfo(config.scene.contact.tangential);
  if (law.previous_slip && config.run.integrator != IntegratorKind::AdamsBashforth2)
    check.fail("scene.contact.tangential", law.name,
               std::string("a law other than \"") + law.name + "\" with run.integrator " +
                   toString(config.run.integrator) + " (its history u_t is integrated by AB2 from the "
                   "previous step's velocities, which only run.integrator ab2 keeps)");
  const StabilityLimit* tightest = nullptr;
  const std::vector<StabilityLimit> limits = stabilityLimits(config);
  for (const StabilityLimit& l : limits)
    if (!l.unstable_at_every_dt && (!tightest || l.dt_limit < tightest->dt_limit)) tightest = &l;
  if (tightest && config.run.dt > tightest->dt_limit)
    check.fail("run.dt", formatNumber(config.run.dt),
               "<= " + formatNumber(tightest->dt_limit) + ", the stability limit of " +
                   toString(config.run.integrator) + " for the " + tightest->mode +
                   " (k/m = " + formatNumber(tightest->k_over_m) +
                   ", c/m = " + formatNumber(tightest->c_over_m) + ")");
}

// The observables of the other dimension are refused rather than silently not computed.
void checkObservables(const JobConfig& config, Checker& check) {
  const Observables& o = config.observables;
  const int dim = config.scene.dimension;
  for (const ObservableInfo& row : observableTable()) {
    if (!row.flag || !(o.*row.flag) || (dim == 3 ? row.in_3d : row.in_2d)) continue;
    check.fail(std::string("observables.") + row.name, "true",
               "false with scene.dimension " + std::to_string(dim) + " (it exists in " +
                   (row.in_2d ? "2D" : "3D") + " only)");
  }
  // The profile's bins: at most kMaxKineticEnergyBins over the table (an upper bound on the
  // series' width; the cost model bounds samples x bins, checkCaps).
  const double w = config.scene.table_width;
  const bool widthOk = closed(4.0, 2000.0).contains(w);
  const double maxBins = static_cast<double>(kMaxKineticEnergyBins);
  if (widthOk)
    check.check("observables.kinetic_energy_bin", o.kinetic_energy_bin, closed(std::max(0.01, w / maxBins), 2000.0),
                "(lower bound scene.table_width / " + formatNumber(maxBins) + ": at most " + formatNumber(maxBins) +
                    " bins over the table)");
  else
    check.check("observables.kinetic_energy_bin", o.kinetic_energy_bin, closed(0.01, 2000.0));
}

// What the feed pauses need of the observables, the run and the analysis (when on): k_l and
// k_r, which end a pause and give the modes, and a feeding time of at least the mode window
// Δt, so that the last Δt before a stop and the first after a restart are fed.
void checkFeedPausesRun(const JobConfig& config, Checker& check) {
  const FeedPauses& q = config.scene.feed.pauses;
  if (!q.enabled || !config.scene.effects.feeding || config.scene.dimension != 2) return;
  if (!config.observables.k_lr)
    check.fail("observables.k_lr", "false", "true with scene.feed.pauses.enabled (a pause ends on k_l, k_r)");
  const double window = config.analysis.avalanche.mode_window_T;
  if (leftOpen(0.0, kMaxTime).contains(window) && leftOpen(0.0, kMaxTime).contains(q.feed_time_min))
    check.check("scene.feed.pauses.feed_time_min", q.feed_time_min, closed(window, kMaxTime),
                "(lower bound analysis.avalanche.mode_window_T with scene.feed.pauses.enabled: a mode window "
                "of feeding before each stop and after each restart)");
}

}  // namespace sandpile::config_checks
