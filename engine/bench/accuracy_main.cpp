// sandpile-accuracy: what accuracy costs in time (issue 7). For each integrator x dt it
// measures the error of the restitution, the energy drift of an elastic frictionless scene,
// the deviation of a short fed pile run from a dt = 1e-5 reference, the change of x_top's
// statistics and alpha against the finest dt, and the cost per particle-step on the paper's
// w = 80, T = 2 pile; then alpha's standard error against the number of segments; in 3D the
// restitution, a cone left at rest and the cost on the w = 30 pile. Writes
// OUT/accuracy-cost.md and OUT/accuracy-cost-*.svg (docs/accuracy-cost.md says how to read them).
//
//   sandpile-accuracy [--out DIR] [--pile-cache DIR] [--quick]
//
// --quick: two dt values, short runs and a w = 20 cost scene (seconds; the smoke test's mode).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "sandpile/calibration.h"
#include "sandpile/initial_pile.h"
#include "sandpile/reference_cases.h"
#include "sandpile/simulation.h"
#include "sandpile/spectrum.h"
#include "svg_plot.h"

using namespace sandpile;

namespace {

const IntegratorKind kIntegrators[] = {IntegratorKind::AdamsBashforth2, IntegratorKind::VelocityVerlet,
                                       IntegratorKind::SymplecticEuler, IntegratorKind::AdamsBashforth3};

// What a run of the program measures, and for how long.
struct Plan {
  std::vector<double> dts;
  double reference_dt = 1e-5;     // the pile run's reference
  double deviation_time = 50;     // x_top compared with the reference over this [sqrt(d/g)]
  double stats_time = 600;        // the short run for x_top statistics and alpha [sqrt(d/g)]
  double segment = 150;           // alpha's segment length [sqrt(d/g)]
  double f_lo = 0.01, f_hi = 0.5; // alpha's fit range [1/sqrt(d/g)]
  std::vector<int> segment_counts = {1, 2, 4, 8};
  double energy_time = 100;       // the elastic scene [sqrt(d/g)]
  double cost_width = 80;         // the cost scene: the paper's w = 80, T = 2
  double cost_time = 5;           // simulated time per cost measurement [sqrt(d/g)]
  int cost_repeats = 3;
  double paper_set_time = 1e5;    // a paper parameter set: more than 1e8 steps at dt = 1e-3
};

Plan fullPlan() {
  Plan p;
  p.dts = {2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4};
  return p;
}

Plan quickPlan() {
  Plan p;
  p.dts = {2e-3, 1e-3};
  p.reference_dt = 1e-4;
  p.deviation_time = 5;
  p.stats_time = 40;
  p.segment = 10;
  p.f_lo = 0.2;
  p.f_hi = 2;
  p.segment_counts = {1, 2, 4};
  p.energy_time = 5;
  p.cost_width = 20;
  p.cost_time = 0.5;
  p.cost_repeats = 1;
  return p;
}

double cpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// ---- Restitution: each integrator's mean over 16 contact onsets against its own converged
// value (dt = 1e-5), table and pair; and the worst onset.
struct RestitutionError {
  double table_mean = 0, table_worst = 0, pair_mean = 0, pair_worst = 0;  // relative [1]
};

RestitutionError restitutionError(const JobConfig& c) {
  const ContactCalibration cal = calibrateContacts(c);
  auto rel = [](double v, double ref) { return std::abs(v - ref) / ref; };
  const auto& t = cal.restitution_table_at_dt;
  const auto& p = cal.restitution_pair_at_dt;
  return {rel(t.mean, cal.restitution_table),
          std::max(rel(t.min, cal.restitution_table), rel(t.max, cal.restitution_table)),
          rel(p.mean, cal.restitution_pair),
          std::max(rel(p.min, cal.restitution_pair), rel(p.max, cal.restitution_pair))};
}

// ---- Energy: six frictionless disks bouncing without damping (k_n spring only) in a box of
// three walls under gravity. The largest |E(t) - E(0)| / E(0) over the run, E the kinetic,
// gravitational (from the floor) and elastic energy, sampled every 0.1.
double energyDrift(IntegratorKind kind, double dt, double duration) {
  JobConfig c;
  c.scene.table = false;
  c.scene.initial_pile = false;
  c.scene.effects = Effects{true, false, false, false, false};  // gravity only
  c.scene.contact.normal = NormalLaw::Spring;
  c.scene.contact.tangential = TangentialLaw::None;
  c.scene.walls = {Wall{0, 0, 0, 1}, Wall{-3, 0, 1, 0}, Wall{3, 0, -1, 0}};
  c.run.integrator = kind;
  c.run.dt = dt;
  c.run.duration = duration;
  c.observables = Observables{false, false, false, false, false};
  SimulationState s;
  const double start[6][4] = {{-2, 1.5, 0.7, 0},   {0, 2.6, -0.4, 0.3}, {2, 1.2, 0.2, -0.5},
                              {-1, 4.0, 0.9, 0.1}, {1, 5.5, -1.0, 0},   {0, 7.0, 0.3, -0.2}};
  for (const auto& d : start) {
    const std::size_t i = s.particles.addDisk(d[0], d[1], 0.45, false);
    s.particles.vx[i] = d[2];
    s.particles.vy[i] = d[3];
  }
  Simulation sim(c, std::move(s));
  sim.setTiming(false);
  const double k = c.scene.contact.k_n;
  auto energy = [&] {
    const Particles& p = sim.particles();
    double e = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      e += p.kineticEnergy(i) + p.mass[i] * p.y[i];
      for (const Wall& w : c.scene.walls) {
        const double X = p.radius[i] - ((p.x[i] - w.px) * w.nx + (p.y[i] - w.py) * w.ny);
        if (X > 0) e += 0.5 * k * X * X;
      }
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const double X = p.radius[i] + p.radius[j] - std::hypot(p.x[j] - p.x[i], p.y[j] - p.y[i]);
        if (X > 0) e += 0.5 * k * X * X;
      }
    }
    return e;
  };
  const double e0 = energy();
  const auto every = static_cast<std::uint64_t>(std::llround(0.1 / dt));
  double drift = 0;
  while (!sim.finished()) {
    sim.run(every);
    drift = std::max(drift, std::abs(energy() - e0) / e0);
  }
  return sim.failure().empty() ? drift : INFINITY;
}

// ---- The fed pile: w = 20, T = 2, H = 20, from one settled pile (built once, at the paper's
// dt), the same seed for every run.
JobConfig pileConfig(IntegratorKind kind, double dt, double duration) {
  JobConfig c;
  c.scene.table_width = 20;
  c.scene.feed.interval = 2;
  c.run.integrator = kind;
  c.run.dt = dt;
  c.run.duration = duration;
  c.observables = Observables{true, false, false, false, false};
  return c;
}

struct PileRun {
  std::vector<double> x_top;
  double cpu_seconds = 0;
};

PileRun runPile(const SimulationState& pile, IntegratorKind kind, double dt, double duration) {
  Simulation sim(pileConfig(kind, dt, duration), pile);
  sim.setTiming(false);
  const double t0 = cpuSeconds();
  sim.run(sim.totalSteps());
  PileRun r;
  r.cpu_seconds = cpuSeconds() - t0;
  r.x_top = sim.series().find("x_top")->values;
  return r;
}

double rmsDeviation(const std::vector<double>& a, const std::vector<double>& b, std::size_t n) {
  double s = 0;
  std::size_t used = 0;
  for (std::size_t k = 0; k < std::min({n, a.size(), b.size()}); ++k)
    if (std::isfinite(a[k]) && std::isfinite(b[k])) {
      s += (a[k] - b[k]) * (a[k] - b[k]);
      ++used;
    }
  return used ? std::sqrt(s / static_cast<double>(used)) : NAN;
}

struct Stats {
  double mean = NAN, std = NAN, alpha = NAN, alpha_stderr = NAN;
};

Stats statistics(const std::vector<double>& x_top, std::size_t samples, const Plan& plan) {
  std::vector<double> x;
  for (std::size_t k = 0; k < std::min(samples, x_top.size()); ++k)
    if (std::isfinite(x_top[k])) x.push_back(x_top[k]);
  Stats s;
  if (x.empty()) return s;
  double sum = 0, sq = 0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(x.size());
  for (double v : x) sq += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sq / static_cast<double>(x.size()));
  SpectrumConfig sc;
  sc.segment_length = plan.segment;
  PowerLawFitConfig fc;
  fc.f_lo = plan.f_lo;
  fc.f_hi = plan.f_hi;
  const PowerLawFit fit = fitPowerLaw(averagedPeriodogram(x, 0.1, sc), fc);
  s.alpha = fit.value;
  s.alpha_stderr = fit.std_error;
  return s;
}

// ---- Cost: CPU ns per particle-step of the scene c (its integrator, dt and duration) from
// the pile, median over repeats.
double nsPerParticleStep(const SimulationState& pile, const JobConfig& c, int repeats) {
  std::vector<double> ns;
  for (int r = 0; r < repeats; ++r) {
    Simulation sim(c, pile);
    sim.setTiming(false);
    const double t0 = cpuSeconds();
    sim.run(sim.totalSteps());
    ns.push_back(1e9 * (cpuSeconds() - t0) / static_cast<double>(sim.particleSteps()));
  }
  return median(ns);
}

// ---- 3D (paper §6): per integrator x dt, the restitution of a sphere d = 1 on the plate and
// of a free pair (as in 2D), the small cone left at rest (reference_cases.h coneAtRest), and
// the cost on the fed w = 30 pile.
struct Plan3 {
  std::vector<double> dts = {2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4};
  double cost_width = 30;
  double cost_time = 2;
  int cost_repeats = 3;
  double rest_time = 60, rest_from = 40;
};

Plan3 quickPlan3() {
  Plan3 p;
  p.dts = {2e-3, 1e-3};
  p.cost_width = 10;
  p.cost_time = 0.2;
  p.cost_repeats = 1;
  p.rest_time = 6;
  p.rest_from = 3;
  return p;
}

JobConfig pile3Config(IntegratorKind kind, double dt, double duration, double width) {
  JobConfig c = paperDefaults(3);
  c.scene.table_width = width;
  c.scene.feed.interval = 2;
  c.run.integrator = kind;
  c.run.dt = dt;
  c.run.duration = duration;
  return c;
}

struct Row3 {
  IntegratorKind kind;
  double dt;
  std::string refused;  // the dt guard's message, when refused
  std::string warning;  // the guard's warning, if any: "within 20 %" or "several contacts"
  RestitutionError restitution;
  RestingEnergy rest;
  double ns_per_particle_step = 0;
  double paper_set_hours = 0;
};

struct Row {
  IntegratorKind kind;
  double dt;
  std::string refused;  // the dt guard's message, when refused
  RestitutionError restitution;
  double energy_drift = 0;
  double x_top_rms = 0;  // against the reference over deviation_time [d]
  Stats stats;
  double stats_cpu = 0;  // CPU seconds of the statistics run
  double ns_per_particle_step = 0;
  double paper_set_hours = 0;
};

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

void write(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  std::fprintf(stderr, "wrote %s\n", path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "docs", cacheDir = "var/piles";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--pile-cache" && i + 1 < argc) cacheDir = argv[++i];
    else if (a == "--quick") quick = true;
    else {
      std::fprintf(stderr, "usage: sandpile-accuracy [--out DIR] [--pile-cache DIR] [--quick]\n");
      return 2;
    }
  }
  const Plan plan = quick ? quickPlan() : fullPlan();
  const Plan3 plan3 = quick ? quickPlan3() : Plan3{};
  const auto wallStart = std::chrono::steady_clock::now();
  const PileCache cache(cacheDir);
  const SimulationState pile = cache.get(pileConfig(IntegratorKind::AdamsBashforth2, 1e-3, 1));
  JobConfig costPileConfig = pileConfig(IntegratorKind::AdamsBashforth2, 1e-3, 1);
  costPileConfig.scene.table_width = plan.cost_width;
  const SimulationState costPile = cache.get(costPileConfig);
  double costParticles = static_cast<double>(costPile.particles.size());

  std::fprintf(stderr, "reference: dt = %g over %g\n", plan.reference_dt, plan.deviation_time);
  const PileRun reference =
      runPile(pile, IntegratorKind::AdamsBashforth2, plan.reference_dt, plan.deviation_time);
  const auto deviationSamples = static_cast<std::size_t>(std::llround(plan.deviation_time / 0.1));
  const auto statsSamples = static_cast<std::size_t>(std::llround(plan.stats_time / 0.1));

  std::vector<Row> rows;
  for (IntegratorKind kind : kIntegrators) {
    for (double dt : plan.dts) {
      std::fprintf(stderr, "%s dt = %g ...\n", toString(kind), dt);
      Row row{kind, dt, {}, {}, 0, 0, {}, 0, 0, 0};
      JobConfig c;
      c.run.integrator = kind;
      c.run.dt = dt;
      for (const FieldError& e : validate(c))
        if (e.path == "run.dt") row.refused = e.allowed;
      if (row.refused.empty()) {
        row.restitution = restitutionError(c);
        row.energy_drift = energyDrift(kind, dt, plan.energy_time);
        const PileRun run = runPile(pile, kind, dt, plan.stats_time);
        row.x_top_rms = rmsDeviation(run.x_top, reference.x_top, deviationSamples);
        row.stats = statistics(run.x_top, statsSamples, plan);
        row.stats_cpu = run.cpu_seconds;
        JobConfig cost = pileConfig(kind, dt, plan.cost_time);
        cost.scene.table_width = plan.cost_width;
        cost.observables = Observables{};  // the paper's observables, all on
        row.ns_per_particle_step = nsPerParticleStep(costPile, cost, plan.cost_repeats);
        row.paper_set_hours = row.ns_per_particle_step * 1e-9 * costParticles *
                              (plan.paper_set_time / dt) / 3600.0;
      }
      rows.push_back(row);
    }
  }

  // 3D.
  const SimulationState cone = buildInitialPile(coneAtRestConfig());
  const SimulationState pile3 =
      cache.get(pile3Config(IntegratorKind::VelocityVerlet, 1e-3, 1, plan3.cost_width));
  const double particles3 = static_cast<double>(pile3.particles.size());
  std::vector<Row3> rows3;
  for (IntegratorKind kind : kIntegrators) {
    for (double dt : plan3.dts) {
      std::fprintf(stderr, "3D %s dt = %g ...\n", toString(kind), dt);
      Row3 row{kind, dt, {}, {}, {}, {}, 0, 0};
      const JobConfig c = pile3Config(kind, dt, plan3.cost_time, plan3.cost_width);
      for (const FieldError& e : validate(c))
        if (e.path == "run.dt") row.refused = e.allowed;
      if (!row.refused.empty()) {
        rows3.push_back(row);
        continue;
      }
      for (const std::string& w : stabilityWarnings(c)) {
        if (w.find("within 20 %") != std::string::npos) row.warning = "warns: within 20 % of the limit";
        else if (w.find("several contacts") != std::string::npos) row.warning = "warns: several contacts";
      }
      row.restitution = restitutionError(c);
      row.rest = coneAtRest(cone, kind, dt, plan3.rest_time, plan3.rest_from);
      row.ns_per_particle_step = nsPerParticleStep(pile3, c, plan3.cost_repeats);
      row.paper_set_hours =
          row.ns_per_particle_step * 1e-9 * particles3 * (plan.paper_set_time / dt) / 3600.0;
      rows3.push_back(row);
    }
  }

  // Statistics: alpha's standard error against the number of segments, paper's AB2 at 1e-3.
  struct SegmentRow {
    int segments;
    Stats stats;
    double cpu;
  };
  std::vector<SegmentRow> segmentRows;
  {
    const int most = plan.segment_counts.back();
    std::fprintf(stderr, "segments: %d x %g ...\n", most, plan.segment);
    const PileRun run = runPile(pile, IntegratorKind::AdamsBashforth2, 1e-3, most * plan.segment);
    for (int n : plan.segment_counts) {
      const auto samples = static_cast<std::size_t>(std::llround(n * plan.segment / 0.1));
      segmentRows.push_back({n, statistics(run.x_top, samples, plan), run.cpu_seconds * n / most});
    }
  }

  // The finest accepted dt of each integrator is the statistics' comparison point.
  auto finest = [&](IntegratorKind kind) -> const Row* {
    const Row* best = nullptr;
    for (const Row& r : rows)
      if (r.kind == kind && r.refused.empty() && (!best || r.dt < best->dt)) best = &r;
    return best;
  };

  const double wallSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wallStart).count();
  std::string md;
  md += "# Accuracy against cost\n\n";
  md += "Generated by `sandpile-accuracy" + std::string(quick ? " --quick" : "") +
        " --out docs` (engine/bench/accuracy_main.cpp; " + fmt("%.0f", wallSeconds) +
        " s wall on one core). Regenerate with `build/bin/sandpile-accuracy --out docs`; the "
        "numbers below are this run's. Costs are CPU time (std::clock), medians over " +
        std::to_string(plan.cost_repeats) +
        " repeats, on a shared 2-core machine where another build was running at times: read "
        "them to about 20 %.\n\n";
  md += "## What is measured\n\n";
  md += "- **e table / e pair**: relative error of the restitution of a disk d = 1 on a fixed "
        "one / of two free disks, mean over 16 contact onsets spread across a step (and the "
        "worst onset), against the same integrator at dt = 1e-5 (calibrateContacts).\n";
  md += "- **energy**: largest |E(t) - E(0)| / E(0) over " + fmt("%g", plan.energy_time) +
        " time units of six frictionless disks bouncing without any damping (k_n spring only) "
        "in a box of three walls, E = kinetic + m g y + elastic.\n";
  md += "- **x_top RMS**: RMS over the first " + fmt("%g", plan.deviation_time) +
        " time units of x_top(t) - x_top_ref(t), where the reference is AB2 at dt = " +
        fmt("%g", plan.reference_dt) +
        "; the fed w = 20 pile (T = 2, H = 20, 53 disks on 20 table disks, same settled pile, "
        "same seed). The pile is chaotic: once a grain lands differently the trajectories part, "
        "so this saturates at the size of x_top's fluctuations.\n";
  md += "- **x_top mean, std, alpha**: the same pile over " + fmt("%g", plan.stats_time) +
        " time units sampled every 0.1; alpha fitted in " + fmt("%g", plan.f_lo) + " < f < " +
        fmt("%g", plan.f_hi) + " on segments of " + fmt("%g", plan.segment) +
        " (its standard error is the segments' spread). d alpha: against the finest dt of the "
        "same integrator.\n";
  md += "- **ns/p-step**: CPU ns per particle-step (table included, as LAMMPS counts) on the "
        "paper's parameter set, the fed w = " + fmt("%g", plan.cost_width) + " pile (" +
        fmt("%.0f", costParticles) + " particles, T = 2, H = 20, all observables), over " +
        fmt("%g", plan.cost_time) + " time units. **paper set**: the hours of one paper "
        "parameter set, " + fmt("%g", plan.paper_set_time) +
        " time units (1e8 steps at dt = 1e-3), at that rate.\n\n";
  md += "## Integrator x dt\n\n";
  md += "| integrator | dt | e table (worst) | e pair (worst) | energy | x_top RMS [d] | x_top mean | "
        "x_top std | alpha ± se | d alpha | ns/p-step | paper set [h] |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    md += std::string("| ") + toString(r.kind) + " | " + fmt("%g", r.dt) + " | ";
    if (!r.refused.empty()) {
      md += "refused by the dt guard: run.dt " + r.refused + " |||||||||||\n";
      continue;
    }
    const Row* f = finest(r.kind);
    md += fmt("%.2g", r.restitution.table_mean) + " (" + fmt("%.2g", r.restitution.table_worst) + ") | " +
          fmt("%.2g", r.restitution.pair_mean) + " (" + fmt("%.2g", r.restitution.pair_worst) + ") | " +
          fmt("%.2g", r.energy_drift) + " | " + fmt("%.3g", r.x_top_rms) + " | " +
          fmt("%.3f", r.stats.mean) + " | " + fmt("%.3f", r.stats.std) + " | " +
          fmt("%.2f", r.stats.alpha) + " ± " + fmt("%.2f", r.stats.alpha_stderr) + " | " +
          (f == &r ? std::string("(finest)") : fmt("%+.2f", r.stats.alpha - f->stats.alpha)) + " | " +
          fmt("%.1f", r.ns_per_particle_step) + " | " + fmt("%.2g", r.paper_set_hours) + " |\n";
  }
  // The summary figures the text quotes, from this run.
  double rmsLo = 1e300, rmsHi = 0, dAlphaMax = 0;
  std::vector<double> stderrs;
  for (const Row& r : rows) {
    if (!r.refused.empty()) continue;
    rmsLo = std::min(rmsLo, r.x_top_rms);
    rmsHi = std::max(rmsHi, r.x_top_rms);
    dAlphaMax = std::max(dAlphaMax, std::abs(r.stats.alpha - finest(r.kind)->stats.alpha));
    stderrs.push_back(r.stats.alpha_stderr);
  }
  md += "\nThe x_top RMS against the reference lies between " + fmt("%.3g", rmsLo) + " and " +
        fmt("%.3g", rmsHi) + " d for every integrator and dt" +
        (rmsLo > 0.1 ? ": over " + fmt("%g", plan.deviation_time) +
                           " time units the fed pile's trajectory is lost at any dt of the table "
                           "(chaos), so only statistics can be compared, not trajectories.\n"
                     : std::string(".\n"));
  md += "\n## Statistics against dt\n\n";
  md += "Changing dt moves alpha by at most " + fmt("%.2f", dAlphaMax) +
        " against the finest dt of the same integrator, while alpha's standard error on the same " +
        fmt("%g", plan.stats_time) + " time units is " + fmt("%.2f", median(stderrs)) +
        " (median of the table): at this length statistics, not dt, set alpha's error. Below: "
        "alpha of the same pile (AB2, dt = 1e-3) against the number of segments of " +
        fmt("%g", plan.segment) + " time units, with the CPU time the run costs.\n\n";
  md += "| segments | length | alpha | standard error | CPU [s] |\n|---|---|---|---|---|\n";
  for (const SegmentRow& s : segmentRows)
    md += "| " + std::to_string(s.segments) + " | " + fmt("%g", s.segments * plan.segment) + " | " +
          fmt("%.3f", s.stats.alpha) + " | " + fmt("%.3f", s.stats.alpha_stderr) + " | " +
          fmt("%.2f", s.cpu) + " |\n";
  md += "\n(One segment has no spread: its standard error is the regression's own.)\n";

  // The presets the job spec offers (run.accuracy), each with its row.
  md += "\n## Presets (run.accuracy)\n\n";
  md += "presetChoice() in engine/src/config.cpp; docs/model.md gives the rules. fast: velocity "
        "Verlet at twice the paper's dt, at 39 % of its dt-guard limit (AB3 at 2e-3 would be at "
        "63 %, AB2 conserves the elastic energy worst), with a restitution a few per cent off; "
        "paper: the paper's AB2 at 1e-3; accurate: AB3 at a quarter of the paper's dt, whose "
        "restitution is converged to about 1e-5 on average.\n\n";
  md += "| preset | integrator | dt | e table (worst) | e pair | energy | x_top RMS [d] | ns/p-step | "
        "paper set [h] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (AccuracyPreset preset : {AccuracyPreset::Fast, AccuracyPreset::Paper, AccuracyPreset::Accurate}) {
    const PresetChoice p = presetChoice(preset);
    md += std::string("| ") + toString(preset) + " | " + toString(p.integrator) + " | " + fmt("%g", p.dt) + " | ";
    const Row* row = nullptr;
    for (const Row& r : rows)
      if (r.kind == p.integrator && r.dt == p.dt && r.refused.empty()) row = &r;
    if (!row) {
      md += "not measured in this run ||||||\n";
      continue;
    }
    md += fmt("%.2g", row->restitution.table_mean) + " (" + fmt("%.2g", row->restitution.table_worst) +
          ") | " + fmt("%.2g", row->restitution.pair_mean) + " | " + fmt("%.2g", row->energy_drift) +
          " | " + fmt("%.3g", row->x_top_rms) + " | " + fmt("%.1f", row->ns_per_particle_step) + " | " +
          fmt("%.2g", row->paper_set_hours) + " |\n";
  }

  md += "\n## 3D (paper §6)\n\n";
  md += "The paper's 3D spheres (d in [0.8, 1], k_n 1e4, η_n 140, k_t 2500, η_t 72, μ 0.2). "
        "**e plate / e pair**: as in 2D, a sphere d = 1 on the plate / two free spheres. "
        "**at rest**: the small cone of docs/model.md \"dt guard in 3D\" (plate of diameter 10, " +
        std::to_string(cone.particles.mobileCount()) + " spheres) left at rest for " +
        fmt("%g", plan3.rest_time) + " time units; kinetic energy per sphere after t = " +
        fmt("%g", plan3.rest_from) + ", mean (max), and the rotational share at the end. A steady "
        "few 1e-6, almost all rotational, is spheres spinning about z on the plate (nothing "
        "resists it); a max well above the mean is integrator chatter. **ns/p-step**: the fed "
        "w = " + fmt("%g", plan3.cost_width) + " pile (" + fmt("%.0f", particles3) +
        " particles, T = 2, H' = 30, the 3D observables), over " + fmt("%g", plan3.cost_time) +
        " time units; **paper set**: " + fmt("%g", plan.paper_set_time) +
        " time units at that rate. **guard**: the dt guard's verdict (a refusal; a warning within "
        "20 % of a limit; or the warning that AB2 and AB3 above half the pair's tangential limit "
        "chatter in a pile). Symplectic Euler is velocity Verlet with the velocities read half a "
        "step apart (the same positions, forces evaluated with the same velocities), so its "
        "restitution is velocity Verlet's; its cone at rest is not, because the pile amplifies "
        "the rounding differences and the trajectory decides whether a sphere is left "
        "spinning.\n\n";
  md += "| integrator | dt | e plate (worst) | e pair (worst) | at rest: mean (max) | rotational | "
        "ns/p-step | paper set [h] | guard |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Row3& r : rows3) {
    md += std::string("| ") + toString(r.kind) + " | " + fmt("%g", r.dt) + " | ";
    if (!r.refused.empty()) {
      md += "|||||| refused: run.dt " + r.refused + " |\n";
      continue;
    }
    md += fmt("%.2g", r.restitution.table_mean) + " (" + fmt("%.2g", r.restitution.table_worst) +
          ") | " + fmt("%.2g", r.restitution.pair_mean) + " (" +
          fmt("%.2g", r.restitution.pair_worst) + ") | " +
          (r.rest.failure.empty() ? fmt("%.2g", r.rest.mean) + " (" + fmt("%.2g", r.rest.max) + ")"
                                  : "stopped: " + r.rest.failure) +
          " | " + fmt("%.0f %%", 100 * r.rest.rotational_share) + " | " +
          fmt("%.1f", r.ns_per_particle_step) + " | " + fmt("%.2g", r.paper_set_hours) + " | " +
          r.warning + " |\n";
  }
  md += "\nNot measured in 3D: α_φ against dt. Its standard error on a run this program could "
        "afford is larger than any change with dt seen in 2D; the one 3D α_φ comparison is "
        "freezing on and off (docs/model.md \"Freezing\").\n";

  // The plots: per integrator, the restitution error against the cost of a paper parameter
  // set, one point per accepted dt (sandpile_plot draws one series per plot).
  md += "\n## Plots\n\n";
  md += "Per integrator: log10 of the restitution error (table, mean over onsets) against log10 "
        "of the hours of a paper parameter set; each point is one dt of the table, the cheapest "
        "(largest dt) on the left.\n\n";
  std::filesystem::create_directories(out);
  for (IntegratorKind kind : kIntegrators) {
    SeriesPlot p;
    p.name = "log10 relative error of e (table)";
    p.t_unit = "log10 hours of a paper parameter set";
    p.title = std::string("Accuracy against cost: ") + toString(kind);
    for (const Row& r : rows) {
      if (r.kind != kind || !r.refused.empty()) continue;
      p.t.push_back(std::log10(r.paper_set_hours));
      p.y.push_back(std::log10(std::max(r.restitution.table_mean, 1e-17)));
    }
    const std::string name = std::string("accuracy-cost-") + toString(kind) + ".svg";
    write(std::filesystem::path(out) / name, seriesSvg(p));
    md += "![" + std::string(toString(kind)) + "](" + name + ")\n\n";
  }
  write(std::filesystem::path(out) / "accuracy-cost.md", md);
  return 0;
}
