// Range checks of the job configuration and the names of its enums. The paths in the errors
// are the job spec's (api/job-spec.schema.json); the bounds here and the schema's
// minimum/maximum are kept equal by tests/jobspec_test.cpp.
#include "sandpile/config.h"
#include "sandpile/calibration.h"
#include "sandpile/contact_law_table.h"
#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/number_text.h"
#include "config_checks.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace sandpile {
namespace {

using namespace checks;

// Table disks have diameter 1 = d, the largest diameter (physics notes §1).
constexpr double kMaxRadius = 0.5;

// ---- Upper bounds (docs/reliability.md "Input limits" gives each one's reason). They are physical
// limits far outside the paper's values, so that no value can overflow a step count, a
// position's rounding or an allocation; what a job may cost on a server is capped separately
// (cost_model.h, checkCaps).
// Times: 1e7 sqrt(d/g) is 1e10 steps at the paper's dt, 100 x the paper's longest runs.
constexpr double kMaxTime = 1e7;
// The smallest dt: 1e-3 / 1000; with kMaxTime, at most 1e13 steps (exact in a double).
constexpr double kMinDt = 1e-6;
// Contact stiffness and damping up to 1e4 x the paper's: still resolved at kMinDt.
constexpr double kMaxStiffness = 1e8, kMaxDamping = 1e6, kMaxFriction = 10.0;
// Lengths of the domain: drops, walls, removal depth [d]. A drop of 1000 d hits at 45
// sqrt(g d); far above it a disk's position no longer changes by its fall in one step
// (finding 4 of issue 13: H = 1e308 never lands and the spawn loop never ends).
constexpr double kMaxHeight = 1000.0, kMaxWallOffset = 1e4;
constexpr std::size_t kMaxWalls = 16;
// Samples per spectral segment: the FFT length is an int.
constexpr double kMaxSegmentSamples = 1e9;
// Frequencies: the Nyquist frequency at the smallest sample interval (kMinDt).
constexpr double kMaxFrequency = 0.5 / kMinDt;
// |n| - 1 tolerated for a wall normal: room for 16-digit decimal input, no more.
constexpr double kUnitNormalTolerance = 1e-9;

// The law table's constraints (contact_law_table.h): the dimension a law supports and what it
// asks of eta_t.
void checkLaws(const SceneConfig& s, bool etaOk, Checker& check) {
  const TangentialLawInfo& law = lawInfo(s.contact.tangential);
  if (s.dimension == 2 || s.dimension == 3) {
    if (!(s.dimension == 3 ? law.in_3d : law.in_2d)) {
      std::string names;
      for (const TangentialLawInfo& row : tangentialLaws())
        if (s.dimension == 3 ? row.in_3d : row.in_2d)
          names += std::string(names.empty() ? "" : ", ") + "\"" + row.name + "\"";
      check.fail("scene.contact.tangential", law.name,
                 "one of " + names + " with scene.dimension " + std::to_string(s.dimension));
    }
  }
  if (!etaOk) return;
  const std::string with = std::string(" with scene.contact.tangential \"") + law.name + "\"";
  if (law.eta_t == EtaTUse::Zero && s.contact.eta_t != 0)
    check.fail("scene.contact.eta_t", formatNumber(s.contact.eta_t),
               "0" + with + " (it has no tangential dashpot)");
  if (law.eta_t == EtaTUse::Positive && !(s.contact.eta_t > 0))
    check.fail("scene.contact.eta_t", formatNumber(s.contact.eta_t),
               "> 0" + with + " (without a dashpot it is \"clipped_spring\")");
}

// The mode-memory experiment's stops (scene.feed.pauses): their own bounds always (so that a
// spec is refused for a bad value whether or not it is switched on); what they need of the
// scene only when on. The checks that need the run and the analysis are checkFeedPausesRun.
constexpr double kMaxFeedPauseCycles = 1e5;  // 1e5 cycles: 300 x the paper's 350 data
void checkFeedPauses(const SceneConfig& s, Checker& check) {
  const FeedPauses& q = s.feed.pauses;
  check.check("scene.feed.pauses.cycles", static_cast<double>(q.cycles), closed(1.0, kMaxFeedPauseCycles));
  check.check("scene.feed.pauses.k_star", q.k_star, leftOpen(0.0, 1e6));
  const bool minOk = check.check("scene.feed.pauses.feed_time_min", q.feed_time_min, leftOpen(0.0, kMaxTime));
  if (minOk)
    check.check("scene.feed.pauses.feed_time_max", q.feed_time_max, closed(q.feed_time_min, kMaxTime),
                "(lower bound scene.feed.pauses.feed_time_min)");
  else
    check.check("scene.feed.pauses.feed_time_max", q.feed_time_max, leftOpen(0.0, kMaxTime));
  check.check("scene.feed.pauses.max_pause", q.max_pause, leftOpen(0.0, kMaxTime));
  if (!q.enabled) return;
  if (!s.effects.feeding)
    check.fail("scene.feed.pauses.enabled", "true", "false with scene.effects.feeding false (nothing to pause)");
  if (s.dimension == 3)
    check.fail("scene.feed.pauses.enabled", "true", "false with scene.dimension 3 (k_l, k_r are 2D only)");
}

void checkScene(const SceneConfig& s, Checker& check) {
  if (s.dimension != 2 && s.dimension != 3)
    check.fail("scene.dimension", std::to_string(s.dimension), "2 or 3");
  const bool widthOk = check.check("scene.table_width", s.table_width, closed(4.0, 2000.0));
  if (s.dimension == 3) {
    // The 3D scene has its plate, no walls, feeds above the origin and has no hazard law.
    if (!s.walls.empty())
      check.fail("scene.walls", std::to_string(s.walls.size()) + " walls", "none with scene.dimension 3");
    if (s.feed.position != FeedPosition::Centre)
      check.fail("scene.feed.position", toString(s.feed.position), "\"centre\" with scene.dimension 3");
  } else if (s.effects.freezing) {
    check.fail("scene.effects.freezing", "true", "false with scene.dimension 2 (freezing is 3D only)");
  }
  check.check("scene.freezing.speed", s.freezing.speed, leftOpen(0.0, 100.0));
  check.check("scene.freezing.rest_time", s.freezing.rest_time, leftOpen(0.0, kMaxTime));
  check.check("scene.sleeping.speed", s.sleeping.speed, leftOpen(0.0, 100.0));
  check.check("scene.sleeping.rest_time", s.sleeping.rest_time, leftOpen(0.0, kMaxTime));
  check.check("scene.sleeping.wake_force", s.sleeping.wake_force, leftOpen(0.0, 1.0e3));
  check.check("scene.sleeping.margin", s.sleeping.margin, closed(0.0, 1.0));

  const bool rminOk = check.check("scene.radius_min", s.radius_min, leftOpen(0.0, kMaxRadius));
  const bool rmaxOk = check.check("scene.radius_max", s.radius_max, leftOpen(0.0, kMaxRadius));
  if (rminOk && rmaxOk && s.radius_min > s.radius_max) {
    check.fail("scene.radius_min", formatNumber(s.radius_min),
               "<= scene.radius_max (" + formatNumber(s.radius_max) + ")");
  }

  const ContactParams& c = s.contact;
  check.check("scene.contact.k_n", c.k_n, leftOpen(0.0, kMaxStiffness));
  check.check("scene.contact.eta_n", c.eta_n, closed(0.0, kMaxDamping));
  // The Coulomb cap of the clipped spring is mu|F_n|/k_t: k_t = 0 is no spring at all (for no
  // friction, scene.contact.tangential is "none").
  check.check("scene.contact.k_t", c.k_t, leftOpen(0.0, kMaxStiffness));
  const bool etaOk = check.check("scene.contact.eta_t", c.eta_t, closed(0.0, kMaxDamping));
  check.check("scene.contact.mu", c.mu, closed(0.0, kMaxFriction));
  checkLaws(s, etaOk, check);

  const FeedConfig& f = s.feed;
  check.check("scene.feed.interval", f.interval, leftOpen(0.0, kMaxTime));
  check.check("scene.feed.height", f.height, closed(0.0, kMaxHeight));
  // w_e only matters for case (B); there the drop range w_e < |x_f| < w/2 must not be empty.
  if (f.position == FeedPosition::Excluded && widthOk) {
    check.check("scene.feed.exclusion", f.exclusion, {0.0, s.table_width / 2, false, true},
                "(scene.table_width / 2, with feed.position \"excluded\")");
  } else {
    check.check("scene.feed.exclusion", f.exclusion, closed(0.0, kMaxHeight));
  }

  checkFeedPauses(s, check);

  const PileConfig& p = s.pile;
  check.check("scene.pile.slope", p.slope, leftOpen(0.0, 2.0));
  // Neighbouring lattice sites must not overlap: spacing >= the largest diameter.
  if (rmaxOk) {
    check.check("scene.pile.lattice_spacing", p.lattice_spacing,
                closed(2 * s.radius_max, 2.0), "(lower bound 2 * scene.radius_max)");
  } else {
    check.check("scene.pile.lattice_spacing", p.lattice_spacing, leftOpen(0.0, 2.0));
  }
  check.check("scene.pile.settle_time", p.settle_time, closed(0.0, 1e4));

  if (s.walls.size() > kMaxWalls)
    check.fail("scene.walls", std::to_string(s.walls.size()) + " walls",
               "at most " + std::to_string(kMaxWalls) + " walls (each is a contact body of every particle)");
  for (std::size_t i = 0; i < s.walls.size() && i < kMaxWalls; ++i) {
    const Wall& w = s.walls[i];
    const std::string prefix = "scene.walls[" + std::to_string(i) + "]";
    check.check(prefix + ".px", w.px, closed(-kMaxWallOffset, kMaxWallOffset));
    check.check(prefix + ".py", w.py, closed(-kMaxWallOffset, kMaxWallOffset));
    const bool nxOk = check.check(prefix + ".nx", w.nx, closed(-1.0, 1.0));
    const bool nyOk = check.check(prefix + ".ny", w.ny, closed(-1.0, 1.0));
    const double norm = std::hypot(w.nx, w.ny);
    if (nxOk && nyOk && !(std::abs(norm - 1.0) < kUnitNormalTolerance)) {
      check.fail(prefix,
                 "(nx, ny) = (" + formatNumber(w.nx) + ", " + formatNumber(w.ny) +
                     "), |n| = " + formatNumber(norm),
                 "unit normal: |(nx, ny)| = 1 within 1e-9");
    }
  }

  check.check("scene.removal_depth", s.removal_depth, leftOpen(0.0, kMaxHeight));
}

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
int fitPointCount(const PowerLawFitConfig& fit, double samples, double dt_s) {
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

}  // namespace

// The dt guard (physics notes §3): refuse a dt above the integrator's stability limit on any
// damped linear contact mode of the scene (calibration.h). Modes unstable at every dt (an
// undamped one under AB2, as the paper's 2D tangential spring) cannot be refused, since the
// paper runs with one: the results warn about them instead.
void checkStability(const JobConfig& config, Checker& check) {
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
  if (config.scene.dimension == 3) {
    if (o.k_lr) check.fail("observables.k_lr", "true", "false with scene.dimension 3");
    if (o.n_lr) check.fail("observables.n_lr", "true", "false with scene.dimension 3");
  } else if (o.theta) {
    check.fail("observables.theta", "true", "false with scene.dimension 2");
  }
  if (config.scene.dimension == 3 && o.kinetic_energy_profile)
    check.fail("observables.kinetic_energy_profile", "true", "false with scene.dimension 3 (the profile is 2D only)");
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

JobConfig paperDefaults(int dimension) {
  JobConfig c;
  if (dimension != 3) return c;
  SceneConfig& s = c.scene;
  s.dimension = 3;
  s.table_width = 30.0;
  s.contact = {1.0e4, 1.4e2, 2.5e3, 72.0, 0.2, NormalLaw::SpringDashpot,
               TangentialLaw::ProjectedSpringDashpot};
  s.feed.height = 30.0;
  s.pile.slope = 1.2;  // the LAMMPS peer's cone (shared/peer/lammps/in.pile3d_build.lmp)
  c.observables.k_lr = false;
  c.observables.n_lr = false;
  c.observables.theta = true;
  // Not the paper's AB2: at dt = 1e-3 it is above AB2's limit for the 3D tangential dashpot
  // and a 3D pile never comes to rest under it (docs/model.md "dt guard in 3D"); velocity
  // Verlet at the same dt and cost settles it (and is what the LAMMPS peer integrates with).
  c.run.integrator = IntegratorKind::VelocityVerlet;
  c.run.accuracy = AccuracyPreset::Custom;
  return c;
}

std::vector<FieldError> validate(const JobConfig& config) {
  Checker check;
  checkScene(config.scene, check);
  checkPilePreparation(config, check);
  checkObservables(config, check);
  const bool sampleOk = checkRun(config.run, check);
  // The effects' own cadences (docs/architecture.md "Effects").
  const bool dtOk = leftOpen(0.0, 0.1).contains(config.run.dt);
  checkInterval("scene.removal_interval", config.scene.removal_interval, config.run, dtOk, check);
  checkInterval("scene.freezing.check_interval", config.scene.freezing.check_interval, config.run,
                dtOk, check);
  checkInterval("scene.sleeping.check_interval", config.scene.sleeping.check_interval, config.run,
                dtOk, check);
  checkAnalysis(config.analysis, config.run, sampleOk, check);
  checkFeedPausesRun(config, check);
  std::vector<FieldError> errors = check.take();
  if (errors.empty()) {  // the limits need valid parameters
    Checker stability;
    checkStability(config, stability);
    errors = stability.take();
  }
  return errors;
}

}  // namespace sandpile
