// The cost model (cost_model.h). The pile is counted with the lattice loops of
// initial_pile.cpp (same expressions, so the same sites), per row in 2D and per lattice line in
// 3D, so that counting a pile of 1e9 spheres takes milliseconds, not a build. The memory
// per particle is the engine's arrays, counted from particles.h and neighbour_list.h, times the
// growth slack of std::vector; docs/reliability.md "Input limits" compares it with measured peaks.
#include "sandpile/cost_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/observable_table.h"
#include "sandpile/number_text.h"

namespace sandpile {
namespace {

double stepsOf(double time, double dt) { return std::max(0.0, std::round(time / dt)); }

// 2D: the hex lattice inside the heap y - y0 <= slope (w/2 - 1 - |x|) (buildInitialPile).
std::uint64_t heapSites2D(const SceneConfig& s) {
  const double a = s.pile.lattice_spacing, rowHeight = a * std::sqrt(3.0) / 2;
  const double half = 0.5 * s.table_width - 1.0;
  const double y0 = 0.5 + 0.5 * a + 0.05;
  std::uint64_t n = 0;
  for (int row = 0;; ++row) {
    const double y = y0 + row * rowHeight;
    const double reach = half - (y - y0) / s.pile.slope;
    if (reach < 0) break;
    const double offset = (row % 2) * 0.5 * a;
    const int k = static_cast<int>(std::floor((reach + offset) / a));
    for (int i = -k; i <= k; ++i) n += !(std::abs(i * a - offset) > reach);
  }
  return n;
}

// 3D: the simple cubic lattice inside the cone z - z0 <= slope (R' - rho) (fillCone); per line
// iy of a layer, the sites ix with x^2 + y^2 <= reach^2, found from the square root and then
// corrected with the builder's own comparison.
std::uint64_t coneSites3D(const SceneConfig& s) {
  const double a = s.pile.lattice_spacing;
  const double half = 0.5 * s.table_width - 0.8 - s.radius_max - 0.05;
  const double z0 = 0.5 * a + 0.05;
  std::uint64_t n = 0;
  for (int layer = 0;; ++layer) {
    const double z = z0 + layer * a;
    const double reach = half - (z - z0) / s.pile.slope;
    if (reach < 0) break;
    const int k = static_cast<int>(std::floor(reach / a));
    const double r2 = reach * reach;
    auto inside = [&](int ix, double y) {
      const double x = ix * a;
      return !(x * x + y * y > r2);
    };
    for (int iy = -k; iy <= k; ++iy) {
      const double y = iy * a;
      if (!inside(0, y)) continue;
      int m = std::min(k, static_cast<int>(std::floor(std::sqrt(std::max(0.0, r2 - y * y)) / a)));
      while (m < k && inside(m + 1, y)) ++m;
      while (m > 0 && !inside(m, y)) --m;
      // The lattice line holds ix = -m .. m; the sign of ix does not change x * x.
      n += 2 * static_cast<std::uint64_t>(m) + 1;
    }
  }
  return n;
}

// Bytes per particle of the engine's state. Particles: 24 double arrays and the id in 2D,
// 19 more doubles in 3D (particles.h); the wall histories (body width 1 in 2D, 3 in 3D, per
// body). Neighbour list (neighbour_list.h): a pair is 8 bytes plus its history (1 double in
// 2D, 3 in 3D) and the list is built into a scratch copy and swapped, so counted twice; the
// reference positions (D doubles), the first index and the cell list (start, items, cell of).
// Pairs per particle within the skin: about 3 in a 2D hex packing, 7 in a 3D one (half of
// the 6 / 13 neighbours within r_i + r_j + skin). Every array grows by push_back (feeding),
// so its capacity is up to twice its size: a factor 2 on the particle arrays.
double bytesPerParticle(const SceneConfig& s) {
  const bool threeD = s.dimension == 3;
  const double arrays = (threeD ? 43.0 : 24.0) * 8 + 8;
  const double bodies = threeD ? (s.table ? 1.0 : 0.0) : static_cast<double>(s.walls.size());
  const double wallHistory = bodies * (threeD ? 3 : 1) * 8;
  const double pairs = threeD ? 7.0 : 3.0, history = threeD ? 3.0 : 1.0;
  const double neighbours = 2 * pairs * (8 + history * 8) + (threeD ? 3 : 2) * 8 + 4 + 3 * 4 + 4 * 4;
  return 2 * (arrays + wallHistory) + neighbours;
}

// The kinetic-energy profile's columns (2D only).
double profileBinsOf(const JobConfig& c) {
  if (!c.observables.kinetic_energy_profile || c.scene.dimension != 2) return 0;
  return static_cast<double>(kineticEnergyBins(c.scene, c.observables).count);
}

// The series' columns (the observable table's, as the simulation sets them up).
double channelsOf(const JobConfig& c) { return static_cast<double>(seriesWidth(c)); }

std::string num(double v) { return numberText(v); }

// The most fed particles that can stay: with removal on, a table and no walls to hold them,
// what lands beyond the heap the table can carry rolls off and is removed. That heap is taken
// generously: the lattice fill of the pile's geometry over a table 2 d wider, at slope 2
// (63 degrees, far steeper than the repose angle of these grains) or twice the pile's; and
// the drops still in flight, 1.5 x the fall time sqrt(2 (H + heap height + removal depth))
// over T. Without removal, a table, or with walls, every fed particle may stay. Measured: 74
// particles at the peak of a w = 8, T = 0.25 run where this gives 105 (cost_model_test).
double fedCapacity(const SceneConfig& s) {
  const bool held = s.effects.removal && s.table && (s.dimension == 3 || s.walls.empty());
  if (!held) return std::numeric_limits<double>::infinity();
  SceneConfig steep = s;
  steep.pile.slope = std::max(2.0, 2 * s.pile.slope);
  steep.table_width = s.table_width + 2;
  const double heap = static_cast<double>(s.dimension == 3 ? coneSites3D(steep) : heapSites2D(steep));
  const double height = steep.pile.slope * 0.5 * steep.table_width;
  const double fall = std::sqrt(2 * (s.feed.height + height + s.removal_depth));
  return heap + std::ceil(1.5 * fall / s.feed.interval) + 1;
}
}  // namespace

std::uint64_t initialPileSites(const JobConfig& config) {
  const SceneConfig& s = config.scene;
  if (!s.initial_pile) return 0;
  return s.dimension == 3 ? coneSites3D(s) : heapSites2D(s);
}

std::uint64_t tableParticles(const SceneConfig& s) {
  if (!s.table) return 0;
  if (s.dimension == 3) {
    const double ring = 0.5 * s.table_width - 0.4;
    return static_cast<std::uint64_t>(std::floor(2 * std::numbers::pi * ring / 0.8 + 1e-9));
  }
  return static_cast<std::uint64_t>(std::floor(s.table_width + 1e-9));
}

CostEstimate estimateCost(const JobConfig& c) {
  const SceneConfig& s = c.scene;
  const RunConfig& r = c.run;
  CostEstimate e;
  e.pile_particles = static_cast<double>(initialPileSites(c));
  e.table_particles = static_cast<double>(tableParticles(s));
  e.walls = s.dimension == 3 ? (s.table ? 1.0 : 0.0) : static_cast<double>(s.walls.size());
  // One drop every T from t = T on (Simulation::feed), over the transient and the run.
  e.fed_particles = s.effects.feeding ? std::floor((r.transient + r.duration) / s.feed.interval + 1e-9) : 0.0;
  e.fed_capacity = fedCapacity(s);
  const bool fed = s.initial_pile && s.pile.preparation == PilePreparation::Fed;
  e.preparation_fed = fed ? std::floor(s.pile.feed_max_time / preparationFeedInterval(s) + 1e-9) : 0.0;
  const double fedStaying = std::min(e.fed_particles + e.preparation_fed, e.fed_capacity);
  e.peak_particles = e.pile_particles + e.table_particles + fedStaying;

  e.settle_steps = s.initial_pile ? stepsOf(s.pile.settle_time, r.dt) : 0.0;
  e.preparation_steps = fed ? stepsOf(s.pile.feed_max_time, r.dt) + stepsOf(s.pile.settle_time, r.dt) : 0.0;
  e.run_steps = stepsOf(r.transient, r.dt) + stepsOf(r.duration, r.dt);
  e.steps = e.settle_steps + e.preparation_steps + e.run_steps;
  // Counted as Simulation::particleSteps() counts them (every particle present, the fixed
  // ones included), so that the runner's measured rate applies. The fed particles arrive
  // evenly over the run and stay until the capacity C is reached: on average F / 2 of F drops
  // while F <= C, then C - C^2 / (2 F) (an upper bound: the initial pile's spill is not
  // subtracted).
  const double standing = e.pile_particles + e.table_particles;
  const double F = e.fed_particles, C = e.fed_capacity;
  e.mean_fed_particles = F <= C ? 0.5 * F : C - C * C / (2 * F);
  e.pile_particle_steps = (e.settle_steps + e.preparation_steps) * standing;
  e.particle_steps = e.pile_particle_steps + e.run_steps * (standing + e.mean_fed_particles);

  e.channels = channelsOf(c);
  const double sampleEvery = std::max(1.0, stepsOf(r.sample_interval, r.dt));
  e.samples = e.channels > 0 ? std::floor(stepsOf(r.duration, r.dt) / sampleEvery) : 0.0;
  const double segment = std::round(c.analysis.spectrum.segment_length / r.sample_interval);
  e.fft_samples = c.analysis.enabled && e.channels > 0 && segment <= e.samples ? segment : 0.0;
  e.profile_bins = profileBinsOf(c);
  e.profile_values = e.samples * e.profile_bins;

  e.particle_bytes = e.peak_particles * bytesPerParticle(s);
  // The series grows by push_back: its capacity is up to twice its size, 2 x 8 bytes per value
  // (measured: 1.5 x 8 for 2e6 samples, docs/reliability.md "Input limits").
  e.series_bytes = 2 * 8 * e.samples * e.channels;
  // Per analysed column (the top, and k_l, k_r in 2D): the periodogram of every segment (half
  // a segment of doubles each, so half the series), the averaged spectrum and its error; the
  // FFT's real input, complex output and window (8 + 16 + 8 bytes per segment sample).
  const double spectra = s.dimension == 3 ? (c.observables.theta ? 2 : 1) : 3;
  e.analysis_bytes = e.fft_samples > 0
                         ? spectra * (8 * 0.5 * e.samples + 3 * 8 * 0.5 * e.fft_samples) + 32 * e.fft_samples
                         : 0.0;
  e.memory_bytes = kBaseBytes + e.particle_bytes + e.series_bytes + e.analysis_bytes;
  return e;
}

std::vector<FieldError> checkCaps(const JobConfig& config, const ResourceCaps& caps) {
  return checkCaps(config, estimateCost(config), caps);
}

std::vector<FieldError> checkCaps(const JobConfig& c, const CostEstimate& e, const ResourceCaps& caps) {
  std::vector<FieldError> errors;
  const std::string dim = c.scene.dimension == 3 ? "3D" : "2D";
  const std::string particles = num(e.pile_particles) + " pile + " + num(e.table_particles) +
                                " table + " + num(std::min(e.fed_particles, e.fed_capacity)) +
                                " fed particles that can stay";
  if (!(e.peak_particles <= caps.max_particles)) {
    errors.push_back({"scene.table_width",
                      num(c.scene.table_width) + " (" + dim + "): an estimated " + num(e.peak_particles) +
                          " particles (" + particles + ")",
                      "at most " + num(caps.max_particles) +
                          " particles per job (server option --max-particles): more would not fit "
                          "this server's memory and time per job; a smaller table_width, "
                          "a shorter run or a longer feed.interval bring it down"});
  }
  if (!(e.particle_steps <= caps.max_particle_steps)) {
    // The field that drives it: the preparation's longest feeding when that is the larger part.
    const bool preparation = e.pile_particle_steps > e.particle_steps - e.pile_particle_steps && e.preparation_steps > 0;
    errors.push_back({preparation ? "scene.pile.feed_max_time" : "run.duration",
                      num(preparation ? c.scene.pile.feed_max_time : c.run.duration) + ": an estimated " +
                          num(e.particle_steps) +
                          " particle-steps (" + num(e.settle_steps) + " settle steps" +
                          (e.preparation_steps > 0 ? " + " + num(e.preparation_steps) +
                                                         " steps of the fed pile preparation (scene.pile.feed_max_time "
                                                         "+ scene.pile.settle_time)"
                                                   : std::string()) +
                          " x " + num(e.pile_particles + e.table_particles) + " pile and table particles + " + num(e.run_steps) +
                          " steps of run.transient + run.duration at run.dt = " + num(c.run.dt) +
                          " x " + num(e.pile_particles + e.table_particles + e.mean_fed_particles) +
                          " particles on average)",
                      "at most " + num(caps.max_particle_steps) +
                          " particle-steps per job (server option --max-particle-steps): the "
                          "job's CPU time is particle-steps / rate"});
  }
  if (!(e.profile_values <= caps.max_profile_values)) {
    errors.push_back({"observables.kinetic_energy_bin",
                      num(c.observables.kinetic_energy_bin) + ": an estimated " + num(e.profile_values) +
                          " values of the kinetic-energy profile (" + num(e.samples) + " samples x " +
                          num(e.profile_bins) + " bins over scene.table_width = " + num(c.scene.table_width) +
                          ")",
                      "at most " + num(caps.max_profile_values) +
                          " values per job (server option --max-profile-values): each is 8 bytes in "
                          "the store and in memory; a wider observables.kinetic_energy_bin, a longer "
                          "run.sample_interval or a shorter run.duration bring it down"});
  }
  if (!(e.memory_bytes <= caps.max_memory_bytes)) {
    // The field of the largest part: the particles (table width), the series (sample
    // interval) or the analysis (segment length).
    const char* field = "scene.table_width";
    double value = c.scene.table_width;
    if (e.series_bytes >= e.particle_bytes && e.series_bytes >= e.analysis_bytes) {
      field = "run.sample_interval";
      value = c.run.sample_interval;
    } else if (e.analysis_bytes >= e.particle_bytes) {
      field = "analysis.spectrum.segment_length";
      value = c.analysis.spectrum.segment_length;
    }
    const double mib = 1024.0 * 1024.0;
    errors.push_back({field,
                      num(value) + ": an estimated peak memory of " + num(std::round(e.memory_bytes / mib)) +
                          " MiB (particles " + num(std::round(e.particle_bytes / mib)) + " MiB for " +
                          num(e.peak_particles) + " particles, series " + num(std::round(e.series_bytes / mib)) +
                          " MiB for " + num(e.samples) + " samples x " + num(e.channels) +
                          " channels, analysis " + num(std::round(e.analysis_bytes / mib)) + " MiB)",
                      "at most " + num(std::round(caps.max_memory_bytes / mib)) +
                          " MiB per job (server option --max-job-memory): the workers share this "
                          "machine's memory"});
  }
  return errors;
}

}  // namespace sandpile
