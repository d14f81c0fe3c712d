// The analysis of one job (docs/analysis.md): everything the paper measures on a 2D run,
// computed from the sampled series with the settings of JobConfig::analysis. Pure: no I/O.
//
// Each part needs some observables and is skipped, with a note in messages, when they are off
// or the series cannot give it; a part that fails (the library's std::invalid_argument) is
// noted the same way and never takes the other parts with it:
//   alpha                 x_top      spectrum of x_top and its power-law fit (paper §3)
//   alpha_phi, alpha_theta x_top, theta (3D) spectra of the top's azimuth φ and of the
//                          avalanche direction θ, and their fits (paper §6)
//   alpha_K               k_l, k_r   spectrum of K(t) and its fit (§4.1)
//   T_a, T_a_deflickered  k_l, k_r   avalanche lifetime, paper's and de-flickered (§5.1)
//   modes                 k_l, k_r   K', the left/right/competitive modes (§4.2)
//   mode_memory           k_l, k_r, feeding (scene.feed.pauses)  the mode before each stop
//                          against the mode after the restart, Tables SM1, SM2 (§4.3)
//   f_w                   N_l, N_r   f(w), the std of N_l and N_r (§5.1)
//   time scales           T_a and f_w, and feeding on: T_s, T*, T_s / T_a
// The spectra need at least one whole segment of the series; shorter series skip them.
//
// NaN in x_top (no particle touches another, e.g. the empty table at the start): leading NaN
// samples are dropped and counted (the spectrum starts at the first finite sample); a NaN
// after a finite sample fails the alpha part, naming the sample.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sandpile/avalanche.h"
#include "sandpile/cancel.h"
#include "sandpile/config.h"
#include "sandpile/series.h"
#include "sandpile/spectrum.h"

namespace sandpile {

struct JobAnalysis {
  double sample_interval = 0.0;      // dt_s, from the series' t column [sqrt(d/g)]
  std::size_t samples = 0;           // rows of the series

  std::optional<Spectrum> x_top_spectrum;  // S of x_top [d^2 sqrt(d/g)]
  std::optional<PowerLawFit> alpha;        // its exponent and fit
  std::size_t x_top_leading_nan = 0;       // leading NaN samples of x_top left out
  // 3D (paper §6): φ of the top and θ, each in [-π, π] as sampled (not unwrapped) [rad^2 sqrt(d/g)].
  std::optional<Spectrum> phi_spectrum, theta_spectrum;
  std::optional<PowerLawFit> alpha_phi, alpha_theta;
  std::size_t phi_leading_nan = 0;

  std::optional<Spectrum> K_spectrum;      // S of K(t) [sqrt(d/g)]
  std::optional<PowerLawFit> alpha_K;

  AvalancheConfig avalanche;               // the library settings used (mode_window = 50 T etc.)
  std::optional<AvalancheLifetime> T_a;              // the paper's definition
  std::optional<AvalancheLifetime> T_a_deflickered;  // merging and hysteresis

  // K, K' and the mode series, one value per sample at times t (modes.csv).
  std::vector<double> t;
  std::vector<std::int8_t> K, K_prime;
  std::optional<ModeStats> modes;
  // scene.feed.pauses only: the cycles and the tables, and the cycles the spec asked for.
  std::optional<ModeMemory> mode_memory;
  std::uint64_t mode_memory_cycles_planned = 0;

  std::optional<SizeFluctuation> f_w;
  // T_s = T f_w.mean_std, T* = T_a / f_w.mean_std, T_s / T_a, with the paper-definition T_a.
  std::optional<AvalancheTimeScales> time_scales;
  double feed_interval = 0.0;              // T [sqrt(d/g)]

  // Parts skipped or failed, one line each, "part: why".
  std::vector<std::string> messages;
};

// The analysis of a job's series (columns "t", "x_top", "k_l", "k_r", "N_l", "N_r", starting
// after the transient). Never throws for the series' contents; with config.analysis.enabled
// false it computes nothing and says so. A set `cancel` stops it between its parts by throwing
// Cancelled (each part takes well under a second for a series the caps allow).
JobAnalysis analyseSeries(const Series& series, const JobConfig& config,
                          const CancelToken* cancel = nullptr);

}  // namespace sandpile
