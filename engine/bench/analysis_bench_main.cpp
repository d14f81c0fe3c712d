// Times the full analysis of one run's series: the spectrum and alpha of x_top and of K, the
// modes, T_a (paper's and de-flickered), f(w) and the time scales, on synthetic series of
// 1e6 samples at dt = 0.1 (1e5 time units: ten segments of the paper's 1e4). Prints the median
// of 5 runs per stage and in total; --json prints the same as one JSON object.
//
//   sandpile-analysis-bench [--json] [--samples N]
#include "sandpile/avalanche.h"
#include "sandpile/spectrum.h"
#include "sandpile/rng.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

// The engine's portable generator (rng.h).
using sandpile::Rng;

struct SyntheticRun {
  std::vector<double> x_top, k_l, k_r, n_l, n_r;
};

// x_top: a mean-reverting random walk; k_l, k_r: avalanches kicked at random, decaying with
// time constant 2, on a round-off floor; N_l, N_r: noisy counts.
SyntheticRun makeSeries(std::size_t n, double dt) {
  Rng rng(12345);
  SyntheticRun s;
  s.x_top.resize(n);
  s.k_l.resize(n);
  s.k_r.resize(n);
  s.n_l.resize(n);
  s.n_r.resize(n);
  double x = 0.0, kl = 0.0, kr = 0.0;
  const double decay = std::exp(-dt / 2.0);
  for (std::size_t i = 0; i < n; ++i) {
    x += 0.05 * rng.normal() - 1e-4 * x;
    if (rng.uniform() < 0.002) kl += 0.5 * rng.uniform();
    if (rng.uniform() < 0.002) kr += 0.5 * rng.uniform();
    kl *= decay;
    kr *= decay;
    s.x_top[i] = x;
    s.k_l[i] = kl + 1e-20 * rng.uniform();
    s.k_r[i] = kr + 1e-20 * rng.uniform();
    s.n_l[i] = std::round(300.0 + 5.0 * rng.normal());
    s.n_r[i] = std::round(300.0 + 5.0 * rng.normal());
  }
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  std::size_t samples = 1000000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0) {
      json = true;
    } else if (std::strcmp(argv[i], "--samples") == 0 && i + 1 < argc) {
      samples = std::strtoull(argv[++i], nullptr, 10);
    } else {
      std::fprintf(stderr, "usage: %s [--json] [--samples N]\n", argv[0]);
      return 2;
    }
  }
  const double dt = 0.1;        // the engine's default sample interval [sqrt(d/g)]
  const double feed_T = 2.0;    // T for the mode window 50 T
  const SyntheticRun s = makeSeries(samples, dt);

  sandpile::SpectrumConfig spectrum_cfg;
  if (spectrum_cfg.segment_length > samples * dt) spectrum_cfg.segment_length = samples * dt;
  const sandpile::PowerLawFitConfig fit_cfg;
  sandpile::AvalancheConfig av_cfg;
  av_cfg.mode_window = 50.0 * feed_T;

  constexpr int kRuns = 5;
  const char* stages[] = {"spectrum_x_top", "spectrum_K", "modes", "lifetime", "size_and_scales"};
  std::vector<std::vector<double>> stage_ms(5), total_ms(1);
  sandpile::PowerLawFit alpha_x, alpha_K;
  sandpile::ModeStats modes;
  sandpile::AvalancheLifetime ta, ta_d;
  sandpile::AvalancheTimeScales scales;
  for (int run = 0; run < kRuns; ++run) {
    const auto t0 = Clock::now();
    const auto sx = sandpile::averagedPeriodogram(s.x_top, dt, spectrum_cfg);
    alpha_x = sandpile::fitPowerLaw(sx, fit_cfg);
    const auto t1 = Clock::now();
    const auto K = sandpile::asSeries(sandpile::modeSignK(s.k_l, s.k_r, sandpile::AvalancheConfig{}.k_eq));
    const auto sK = sandpile::averagedPeriodogram(K, dt, spectrum_cfg);
    alpha_K = sandpile::fitPowerLaw(sK, fit_cfg);
    const auto t2 = Clock::now();
    modes = sandpile::classifyModes(sandpile::modeSignKPrime(s.k_l, s.k_r, av_cfg.k_eq), dt, av_cfg);
    const auto t3 = Clock::now();
    ta = sandpile::avalancheLifetime(s.k_l, s.k_r, dt, av_cfg);
    ta_d = sandpile::avalancheLifetimeDeflickered(s.k_l, s.k_r, dt, av_cfg);
    const auto t4 = Clock::now();
    const auto fw = sandpile::sizeFluctuation(s.n_l, s.n_r);
    scales = sandpile::avalancheTimeScales(feed_T, ta.value, fw.mean_std);
    const auto t5 = Clock::now();
    const Clock::time_point t[] = {t0, t1, t2, t3, t4, t5};
    for (int k = 0; k < 5; ++k) stage_ms[k].push_back(std::chrono::duration<double, std::milli>(t[k + 1] - t[k]).count());
    total_ms[0].push_back(std::chrono::duration<double, std::milli>(t5 - t0).count());
  }

  const double total = median(total_ms[0]);
  if (json) {
    std::printf("{\"benchmark\": \"analysis\", \"samples\": %zu, \"dt\": %g, \"runs\": %d, \"median_ms\": %.3f, \"stages_median_ms\": {",
                samples, dt, kRuns, total);
    for (int k = 0; k < 5; ++k) std::printf("%s\"%s\": %.3f", k ? ", " : "", stages[k], median(stage_ms[k]));
    std::printf("}, \"alpha_x_top\": %.4f, \"alpha_K\": %.4f, \"T_a\": %.4f, \"T_a_deflickered\": %.4f, \"T_s_over_T_a\": %.4f}\n",
                alpha_x.value, alpha_K.value, ta.value, ta_d.value, scales.ratio);
  } else {
    std::printf("analysis of %zu samples (dt = %g, %d segments of %g): median of %d runs %.3f ms\n", samples, dt,
                alpha_x.segments, alpha_x.segment_length, kRuns, total);
    for (int k = 0; k < 5; ++k) std::printf("  %-16s %8.3f ms\n", stages[k], median(stage_ms[k]));
    std::printf("  alpha(x_top) = %.4f +- %.4f (%s), alpha(K) = %.4f, T_a = %.3f (%d runs), de-flickered %.3f, "
                "modes L/R/C = %.2f/%.2f/%.2f\n",
                alpha_x.value, alpha_x.std_error, alpha_x.stderr_method.c_str(), alpha_K.value, ta.value, ta.count,
                ta_d.value, modes.fraction_left, modes.fraction_right, modes.fraction_competitive);
  }
  return 0;
}
