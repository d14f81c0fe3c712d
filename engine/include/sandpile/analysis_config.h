// What a job computes from its sampled series after the run (docs/analysis.md): the averaged
// periodogram and exponent alpha of x_top (paper §3) and of K(t) (§4.1), the modes (§4.2),
// the avalanche lifetime T_a, the size f(w) and the time scales T_s, T* (§5.1). The spectrum
// and fit settings are the analysis library's own structs (spectrum.h), whose defaults are
// the paper's; the avalanche settings take the library's defaults (avalanche.h) except the
// mode window, which a job gives in units of its feed interval T. These initialisers are the
// only defaults of the job spec's "analysis" section. Units as in config.h.
#pragma once

#include "sandpile/avalanche.h"
#include "sandpile/spectrum.h"

namespace sandpile {

struct AvalancheAnalysisConfig {
  double k_a = AvalancheConfig{}.k_a;    // avalanche threshold k_a, 0.05 (paper §5.1) [m g d]
  double k_eq = AvalancheConfig{}.k_eq;  // tie of K and K': |k_r - k_l| <= k_eq, 1e-8 [m g d]
  // Mode window Δt in units of the feed interval T: the paper's Δt = 50 T (§4.2) [T]. The
  // library is called with mode_window = mode_window_T * scene.feed.interval.
  double mode_window_T = 50.0;
  // Right (left) mode when K' = 1 (-1) for more than gamma of the window, 0.8 (the paper's
  // value for T = 2; 0.6 for T = 80); 0.5 <= gamma < 1 [1].
  double gamma = AvalancheConfig{}.gamma;
  // De-flickered T_a only: runs separated by gaps shorter than merge_gap are joined, 1.0;
  // 0 disables merging [sqrt(d/g)].
  double merge_gap = AvalancheConfig{}.merge_gap;
  // De-flickered T_a only: a run ends at the first sample not above hysteresis_factor * k_a,
  // 1.0 (no hysteresis); 0 < hysteresis_factor <= 1 [1].
  double hysteresis_factor = AvalancheConfig{}.hysteresis_factor;
  // Either: runs of max(k_l, k_r) > k_a (the paper's reading); Each: k_l and k_r runs pooled.
  LifetimeSides sides = AvalancheConfig{}.sides;

  // The library's settings for a job whose feed interval is T [sqrt(d/g)].
  AvalancheConfig forFeedInterval(double T) const {
    AvalancheConfig c;
    c.k_a = k_a;
    c.k_eq = k_eq;
    c.mode_window = mode_window_T * T;
    c.gamma = gamma;
    c.merge_gap = merge_gap;
    c.hysteresis_factor = hysteresis_factor;
    c.sides = sides;
    return c;
  }
};

struct AnalysisConfig {
  bool enabled = true;  // run the analysis after the job (false: series only)
  // segment_length 1e4 [sqrt(d/g)], detrend Mean, window None (spectrum.h).
  SpectrumConfig spectrum;
  // f_lo 5e-4, f_hi 1e-2 [1/sqrt(d/g)], binning None, bins_per_decade 10 [1/decade]
  // (spectrum.h); min_points (3) is not part of the job spec.
  PowerLawFitConfig fit;
  AvalancheAnalysisConfig avalanche;
};

const char* toString(Detrend);
const char* toString(Window);
const char* toString(FitBinning);
const char* toString(LifetimeSides);

}  // namespace sandpile
