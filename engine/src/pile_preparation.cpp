// The fed preparation of the initial pile (pile_preparation.h; docs/model.md "The initial
// pile"), its survey of count and slope, its convergence test, and the bounds of its fields.
#include "sandpile/pile_preparation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "config_checker.h"
#include "sandpile/cost_model.h"
#include "sandpile/initial_pile.h"
#include "sandpile/number_text.h"
#include "sandpile/rng.h"

namespace sandpile {
namespace {

std::uint64_t stepsFor(double time, double dt) {
  return static_cast<std::uint64_t>(std::max(0.0, std::round(time / dt)));
}

// Sums of the surveys of one window.
struct WindowSums {
  double count = 0, slope = 0;
  std::uint64_t samples = 0;
  void add(const PileSurvey& s) {
    count += s.count;
    slope += s.slope;
    ++samples;
  }
};

// The relative change of the window mean count, |c_k - c_{k-1}| / c_{k-1} (0 when both are 0,
// infinite when only the earlier is).
double countChange(const PileWindow& before, const PileWindow& after) {
  const double d = std::abs(after.mean_count - before.mean_count);
  if (before.mean_count == 0) return d == 0 ? 0.0 : std::numeric_limits<double>::infinity();
  return d / before.mean_count;
}

// A window pair is quiet when both changes are below their tolerances.
bool quiet(const PileConfig& p, const PileWindow& before, const PileWindow& after) {
  return countChange(before, after) < p.count_tolerance &&
         std::abs(after.mean_slope - before.mean_slope) < p.slope_tolerance;
}

std::string percent(double fraction) { return numberText(std::round(fraction * 1e4) / 1e2) + " %"; }

std::string notConverged(const JobConfig& c, const std::vector<PileWindow>& windows, std::uint64_t streak) {
  const PileConfig& p = c.scene.pile;
  std::string text = "scene.pile.preparation \"fed\": the pile did not converge within scene.pile.feed_max_time = " +
                     numberText(p.feed_max_time) + " (" + std::to_string(windows.size()) +
                     " windows of scene.pile.drift_window = " + numberText(p.drift_window) + ")";
  if (windows.size() >= 2) {
    const PileWindow& a = windows[windows.size() - 2];
    const PileWindow& b = windows.back();
    text += ": over the last window pair the mean count went from " + numberText(a.mean_count) + " to " +
            numberText(b.mean_count) + " (" + percent(countChange(a, b)) + ", scene.pile.count_tolerance = " +
            numberText(p.count_tolerance) + ") and the mean slope from " + numberText(a.mean_slope) + " to " +
            numberText(b.mean_slope) + " (scene.pile.slope_tolerance = " + numberText(p.slope_tolerance) + "); " +
            std::to_string(streak) + " quiet pairs in a row at the end, scene.pile.drift_windows = " +
            std::to_string(p.drift_windows) + " needed";
  }
  return text + ". Raise scene.pile.feed_max_time, loosen the tolerances or lengthen scene.pile.drift_window "
                "(docs/model.md \"The initial pile\")";
}

}  // namespace

JobConfig preparationFeedingConfig(const JobConfig& config) {
  JobConfig c = config;
  c.scene.effects.feeding = true;
  c.scene.effects.removal = true;
  c.scene.effects.freezing = false;
  c.scene.effects.sleeping = false;
  c.scene.feed.interval = preparationFeedInterval(config.scene);
  c.scene.feed.pauses.enabled = false;
  c.observables = Observables{false, false, false, false, false, false};
  c.run.transient = 0;
  c.run.duration = config.scene.pile.feed_max_time;
  c.run.seed = preparationFeedSeed(pileSeed(config));
  return c;
}

std::uint64_t preparationFeedSeed(std::uint64_t pile_seed) {
  std::uint64_t s = pile_seed ^ 0x7072'6570'6665'6564ULL;  // "prepfeed"
  return splitmix64(s);
}

namespace {

// The least-squares slope, minus the gradient of h against a, over the bins whose centre a is
// in [w/8, 3w/8]; 0 with fewer than two.
double fittedSlope(const std::vector<double>& a, const std::vector<double>& h, double w) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t b = 0; b < a.size(); ++b) {
    if (a[b] < w / 8 || a[b] > 3 * w / 8) continue;
    n += 1;
    sx += a[b];
    sy += h[b];
    sxx += a[b] * a[b];
    sxy += a[b] * h[b];
  }
  const double det = n * sxx - sx * sx;
  return n >= 2 && det > 0 ? -(n * sxy - sx * sy) / det : 0.0;
}

// 3D (issue 29 item 5): the same survey over the plate in cylindrical coordinates: the count
// of pile particles with rho <= w/2; h in annuli of 1 d from the axis (floor(w/2) of them) is
// the top z + r of the highest, 0 (the plate) where there is none; the slope is fitted against
// rho over the annuli whose centre is in w/8 <= rho <= 3w/8, the middle half of the radius.
PileSurvey surveyPile3D(const Simulation& sim) {
  const Particles& p = sim.particles();
  const double w = sim.config().scene.table_width, half = 0.5 * w;
  const std::vector<std::uint8_t> inPile = sim.contactFlags();
  const std::size_t bins = std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(half + 1e-9)));
  std::vector<double> top(bins, 0.0), rho(bins);
  for (std::size_t b = 0; b < bins; ++b) rho[b] = static_cast<double>(b) + 0.5;
  PileSurvey out;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    const double r = std::hypot(p.x[i], p.y[i]);
    if (!inPile[i] || r > half) continue;
    out.count += 1;
    const auto b = std::min(bins - 1, static_cast<std::size_t>(std::floor(r)));
    top[b] = std::max(top[b], p.z[i] + p.radius[i]);
  }
  out.slope = fittedSlope(rho, top, w);
  return out;
}

}  // namespace

PileSurvey surveyPile(const Simulation& sim) {
  if (sim.config().scene.dimension == 3) return surveyPile3D(sim);
  const Particles& p = sim.particles();
  const double w = sim.config().scene.table_width, half = 0.5 * w;
  const std::vector<std::uint8_t> inPile = sim.contactFlags();
  const std::size_t bins = std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(w + 1e-9)));
  std::vector<double> top(bins, 0.5);  // the table disks' top
  PileSurvey out;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    if (!inPile[i] || std::abs(p.x[i]) > half) continue;
    out.count += 1;
    const auto b = std::min(bins - 1, static_cast<std::size_t>(std::max(0.0, std::floor(p.x[i] + half))));
    top[b] = std::max(top[b], p.y[i] + p.radius[i]);
  }
  // Least squares of h against |x| over w/8 <= |x| <= 3w/8.
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t b = 0; b < bins; ++b) {
    const double ax = std::abs(-half + static_cast<double>(b) + 0.5);
    if (ax < w / 8 || ax > 3 * w / 8) continue;
    n += 1;
    sx += ax;
    sy += top[b];
    sxx += ax * ax;
    sxy += ax * top[b];
  }
  const double det = n * sxx - sx * sx;
  out.slope = n >= 2 && det > 0 ? -(n * sxy - sx * sy) / det : 0.0;
  return out;
}

PreparedPile preparePile(const JobConfig& config, const CancelToken* cancel) {
  PreparedPile out;
  out.state = buildLatticePile(config, cancel);
  const PileConfig& pile = config.scene.pile;
  if (pile.preparation != PilePreparation::Fed || !config.scene.initial_pile) return out;

  const JobConfig feeding = preparationFeedingConfig(config);
  Simulation sim(feeding, std::move(out.state));
  sim.setTiming(false);
  PilePreparationRecord record;
  record.seed = pileSeed(config);
  record.lattice = surveyPile(sim);
  const double dt = config.run.dt;
  const std::uint64_t surveyEvery = std::max<std::uint64_t>(1, stepsFor(kPileSurveyInterval, dt));
  const std::uint64_t window = std::max<std::uint64_t>(1, stepsFor(pile.drift_window, dt));
  WindowSums sums;
  std::uint64_t streak = 0;
  bool converged = false;
  // Step by step, so that a cancellation is seen within one step (as the settle).
  while (!sim.finished() && !converged) {
    throwIfCancelled(cancel);
    sim.step();
    const std::uint64_t step = sim.stepCount();
    if (step % surveyEvery == 0) sums.add(surveyPile(sim));
    if (step % window != 0) continue;
    const double n = static_cast<double>(std::max<std::uint64_t>(1, sums.samples));
    record.windows.push_back({sim.time(), sums.count / n, sums.slope / n});
    sums = {};
    const std::size_t k = record.windows.size();
    if (k >= 2) streak = quiet(pile, record.windows[k - 2], record.windows[k - 1]) ? streak + 1 : 0;
    converged = streak >= pile.drift_windows;
  }
  if (!sim.failure().empty())
    throw PilePreparationFailed("scene.pile.preparation \"fed\": the feeding was stopped by the watchdog: " +
                                sim.failure());
  if (!converged) throw PilePreparationFailed(notConverged(config, record.windows, streak));
  record.converged_at = record.windows.back().end_time;
  record.fed = sim.fedCount();

  // Feeding stops; what is in flight lands and the pile settles.
  JobConfig settle = feeding;
  settle.scene.effects.feeding = false;
  settle.run.duration = pile.settle_time;
  Simulation rest(settle, sim.state());
  rest.setTiming(false);
  while (!rest.finished()) {
    throwIfCancelled(cancel);
    rest.step();
  }
  if (!rest.failure().empty())
    throw PilePreparationFailed("scene.pile.preparation \"fed\": the settle after feeding was stopped by the watchdog: " +
                                rest.failure());
  record.removed = sim.removedCount() + rest.removedCount();
  record.prepared = surveyPile(rest);
  out.state = rest.state();
  out.record = std::move(record);
  return out;
}

std::string recordProblem(const JobConfig& config, const PilePreparationRecord& r, std::size_t particles) {
  const PileConfig& p = config.scene.pile;
  if (r.seed != pileSeed(config)) return "its seed is not the pile seed";
  const std::uint64_t window = std::max<std::uint64_t>(1, stepsFor(p.drift_window, config.run.dt));
  const std::uint64_t most = stepsFor(p.feed_max_time, config.run.dt) / window;
  if (r.windows.empty() || r.windows.size() > most) return "it has " + std::to_string(r.windows.size()) + " windows";
  // A count is at most every particle there is; a slope is that of a heap over the table.
  const double maxCount = static_cast<double>(initialPileSites(config) + r.fed);
  auto bad = [&](const PileSurvey& s) {
    return !(s.count >= 0 && s.count <= maxCount) || !std::isfinite(s.slope) || std::abs(s.slope) > 1e3;
  };
  if (bad(r.lattice) || bad(r.prepared)) return "a survey is out of range";
  for (std::size_t k = 0; k < r.windows.size(); ++k) {
    const PileWindow& win = r.windows[k];
    const double end = static_cast<double>((k + 1) * window) * config.run.dt;
    if (!(std::abs(win.end_time - end) <= 1e-9 * end) || bad({win.mean_count, win.mean_slope}))
      return "window " + std::to_string(k) + " is out of range";
  }
  if (r.converged_at != r.windows.back().end_time) return "it did not converge at its last window";
  if (static_cast<double>(r.fed) > r.converged_at / preparationFeedInterval(config.scene) + 1) return "it fed more than its time allows";
  if (r.removed > initialPileSites(config) + r.fed) return "it removed more than there was";
  if (static_cast<double>(particles) > maxCount + static_cast<double>(tableParticles(config.scene)))
    return "its pile holds more particles than the lattice and the drops";
  return "";
}

namespace config_checks {

void checkPilePreparation(const JobConfig& c, Checker& check) {
  const PileConfig& p = c.scene.pile;
  // The bounds of every field, whatever the preparation (as for the feed pauses).
  const bool dtOk = closed(1e-6, 0.1).contains(c.run.dt);
  const bool intervalOk =
      dtOk ? check.check("scene.pile.feed_interval", p.feed_interval, closed(c.run.dt, 1e4), "(lower bound run.dt)")
           : check.check("scene.pile.feed_interval", p.feed_interval, leftOpen(0.0, 1e4));
  const bool windowOk = check.check("scene.pile.drift_window", p.drift_window, closed(10.0, 1e6));
  const bool windowsOk =
      check.check("scene.pile.drift_windows", static_cast<double>(p.drift_windows), closed(1.0, 100.0));
  check.check("scene.pile.count_tolerance", p.count_tolerance, leftOpen(0.0, 1.0));
  check.check("scene.pile.slope_tolerance", p.slope_tolerance, leftOpen(0.0, 10.0));
  const bool maxOk = check.check("scene.pile.feed_max_time", p.feed_max_time, leftOpen(0.0, 1e6));
  if (p.preparation != PilePreparation::Fed) return;
  if (!c.scene.initial_pile)
    check.fail("scene.pile.preparation", "\"fed\"",
               "\"lattice\" with scene.initial_pile false (the preparation feeds the lattice heap)");
  if (!c.scene.table)
    check.fail("scene.pile.preparation", "\"fed\"",
               "\"lattice\" with scene.table false (the count and the slope are those over the table)");
  // With feed_at_run_interval the preparation drops every scene.feed.interval (checked with
  // scene.feed), and feed_interval is not read.
  if (windowOk && p.feed_at_run_interval && c.scene.feed.interval > 0)
    check.check("scene.pile.drift_window", p.drift_window, closed(std::max(10.0, c.scene.feed.interval), 1e6),
                "(lower bound scene.feed.interval with scene.pile.preparation \"fed\" and "
                "scene.pile.feed_at_run_interval: a drop per window)");
  else if (windowOk && intervalOk && !p.feed_at_run_interval)
    check.check("scene.pile.drift_window", p.drift_window, closed(std::max(10.0, p.feed_interval), 1e6),
                "(lower bound scene.pile.feed_interval with scene.pile.preparation \"fed\": a drop per window)");
  if (windowOk && windowsOk && maxOk)
    check.check("scene.pile.feed_max_time", p.feed_max_time,
                closed(static_cast<double>(p.drift_windows + 1) * p.drift_window, 1e6),
                "(lower bound (scene.pile.drift_windows + 1) x scene.pile.drift_window with "
                "scene.pile.preparation \"fed\": the windows a convergence needs)");
}

}  // namespace config_checks
}  // namespace sandpile
