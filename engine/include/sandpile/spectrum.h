// Power spectra of sampled series and the power-law exponent alpha of S(f) ~ f^alpha
// (paper §3: x_top; §4: K(t); §6: the 3D azimuths phi and theta). Pure functions over a
// series sampled every dt_s; no I/O. FFTW is used behind spectrum.cpp only.
//
// Units: a series x in [X] sampled every dt_s [sqrt(d/g)]; frequencies in [1/sqrt(d/g)];
// S in [X^2 sqrt(d/g)] (a density per unit frequency).
//
// Normalisation (one-sided PSD, the same as scipy.signal.periodogram/welch with
// scaling='density'). A segment of L samples y_j (after detrending) with window w_j has
//   Y_k = sum_{j=0}^{L-1} w_j y_j exp(-2 pi i j k / L),      U = (1/L) sum_j w_j^2,
//   S_k = c_k dt |Y_k|^2 / (L U),   f_k = k / (L dt),   k = 1 .. floor(L/2),
// with c_k = 2, except c_{L/2} = 1 for the Nyquist bin of an even L (it has no negative
// twin). f = 0 is excluded. Δf = 1/(L dt). Parseval then reads
//   sum_{k=1}^{floor(L/2)} S_k Δf = (1/L) sum_j y_j^2 = the segment's variance
// exactly (to round-off) when the window is None and the mean is removed (with the linear
// detrend it is the variance of the residual about the line, i.e. (1/L) sum of the squared
// residuals). With the Hann window the identity holds for the windowed series:
//   sum_{k>=1} S_k Δf = [sum_j (w_j y_j)^2 - |Y_0|^2 / L] / (L U),
// i.e. the window-weighted variance less the DC leakage; U = 3/8 for the periodic Hann
// window, so the level of a broadband spectrum is unchanged by the window.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace sandpile {

// What is removed from each segment before the transform.
enum class Detrend { Mean, Linear };
// Taper applied to each segment. None is the paper's (a plain periodogram); Hann is the
// periodic Hann window w_j = (1 - cos(2 pi j / L)) / 2 (scipy's 'hann' for spectra), with
// the power normalisation U above.
enum class Window { None, Hann };
// How the fit treats the periodogram points in [f_lo, f_hi] (see fitPowerLaw).
enum class FitBinning { None, LogBins };

struct SpectrumConfig {
  // Length of each non-overlapping segment [sqrt(d/g)]; L = round(segment_length / dt_s)
  // samples. The paper averages periodograms of series of length 1e4 (§3).
  double segment_length = 1.0e4;
  Detrend detrend = Detrend::Mean;
  Window window = Window::None;
};

// The segment-averaged periodogram.
struct Spectrum {
  std::vector<double> f;          // f_k = k Δf, k = 1 .. floor(L/2) [1/sqrt(d/g)]
  std::vector<double> S;          // mean over segments of S_k [X^2 sqrt(d/g)]
  // Standard error of that mean: (sample standard deviation across segments) / sqrt(segments).
  // NaN at every f when segments == 1 (no spread to estimate it from).
  std::vector<double> S_stderr;
  // Each segment's own periodogram, row-major: segment i occupies
  // [i * f.size(), (i + 1) * f.size()). Used for the per-segment spread of alpha.
  std::vector<double> segment_S;
  int segments = 0;               // number of segments averaged
  std::size_t segment_samples = 0;// L [samples]
  double segment_length = 0.0;    // L dt, the length actually used [sqrt(d/g)]
  double dt = 0.0;                // sample interval [sqrt(d/g)]
  double df = 0.0;                // 1 / (L dt) [1/sqrt(d/g)]
  std::size_t samples_unused = 0; // trailing samples that fill no whole segment (dropped)
  Detrend detrend = Detrend::Mean;
  Window window = Window::None;

  // The periodogram of segment i (0 <= i < segments).
  std::span<const double> segment(int i) const;
};

// Splits x into floor(n / L) non-overlapping segments of L samples (the trailing n mod L
// samples are dropped and counted in samples_unused), detrends and windows each, and averages
// their one-sided periodograms (normalisation above). One FFTW plan per length L is made once
// per process and reused (planner calls are serialised by a mutex; execution is thread safe).
// Throws std::invalid_argument (message naming the parameter and its value) when dt_s is not
// positive and finite, x holds a non-finite sample, segment_length is not positive, gives
// fewer than 2 samples, or exceeds the series.
Spectrum averagedPeriodogram(std::span<const double> x, double dt_s, const SpectrumConfig& config);

// Sets S and S_stderr from segment_S, segments and f (the last step of averagedPeriodogram;
// pooling spectra of several series calls it on their segments together).
void averageSegments(Spectrum& spectrum);

struct PowerLawFitConfig {
  // Fit range, the paper's 0.0005 < f < 0.01 (§3, §6) [1/sqrt(d/g)]. Open interval: a
  // frequency equal to a bound (within a relative 1e-9, so that k Δf landing on 5e-4 up to
  // round-off is treated consistently) is left out, as in the paper's strict inequalities.
  double f_lo = 5.0e-4;
  double f_hi = 1.0e-2;
  // None: ordinary least squares on every periodogram point (log10 f_k, log10 S_k) in range.
  //   The points are equally spaced in f, so the upper decade holds ~10x the points of the
  //   lower one and dominates the slope; this is the paper's plain fit.
  // LogBins: the points in range are grouped into bins of equal width in log10 f
  //   (bins_per_decade per decade, the first edge at f_lo); each non-empty bin contributes one
  //   point (mean of log10 f of its members, log10 of the mean of their S). Every decade then
  //   weighs about equally, and the many high-f points are averaged rather than counted; the
  //   low-f bins hold one or few points each and are noisier, which the unweighted fit ignores.
  //   On an exact power law both give the same alpha (the binned one to the curvature
  //   inside a bin); on a curved spectrum they differ, the plain fit leaning towards the
  //   local slope near f_hi. Caveat for the per-segment fits: log10 of the mean of m
  //   periodogram ordinates (exponential variates) is biased by (psi(m) - ln m)/ln 10
  //   (-0.25 for m = 1, -> 0 as m grows), and low-f bins hold fewer points, so one
  //   segment's binned slope is biased upwards (~ +0.2 for 1.3 decades at 10 bins per
  //   decade); their spread, hence std_error, stays fair, but segment_slope_mean is then
  //   not an estimate of alpha. The averaged S averages `segments` times more ordinates,
  //   which shrinks that bias by the same factor in value.
  FitBinning binning = FitBinning::None;
  int bins_per_decade = 10;       // for LogBins [1/decade]
  // Fewest fit points (periodogram points or non-empty bins) accepted; at least 3 so that
  // the regression's own standard error is defined.
  int min_points = 3;
};

struct PowerLawFit {
  double value = 0.0;             // alpha: slope of log10 S vs log10 f for the averaged S [1]
  // Standard error of alpha (named std_error because `stderr` is a <cstdio> macro). When
  // segments_fitted >= 2: (sample standard deviation of the per-segment slopes, each segment's
  // periodogram fitted the same way in the same range) / sqrt(segments_fitted); otherwise the
  // regression's own standard error. stderr_method says which.
  double std_error = 0.0;
  std::string stderr_method;      // "segment_spread" or "regression"
  double regression_std_error = 0.0;  // the regression's own: sqrt(SSR/(n-2) / Sxx) [1]
  double segment_slope_mean = 0.0;    // mean of the per-segment slopes (NaN if none) [1]
  double intercept = 0.0;         // b of log10 S = b + alpha log10 f, so S_fit = 10^b f^alpha
  double f_lo = 0.0, f_hi = 0.0;  // the fit range used [1/sqrt(d/g)]
  int points = 0;                 // fit points used (periodogram points or non-empty bins)
  int segments = 0;               // segments in the spectrum
  int segments_fitted = 0;        // segments whose own fit entered std_error
  double segment_length = 0.0;    // [sqrt(d/g)]
  std::string binning;            // "none" or "log10 bins, N per decade"
  // 10^intercept f^alpha at each frequency of the spectrum inside the fit range, NaN outside
  // (same length as Spectrum::f).
  std::vector<double> fit_S;
};

// Least-squares fit of log10 S against log10 f over the open range (f_lo, f_hi). Points with
// S <= 0 (no logarithm; only a constant or degenerate series gives them) are left out; a
// segment with fewer than min_points usable points is left out of the spread (and of
// segments_fitted). Throws std::invalid_argument when f_lo is not positive, f_lo >= f_hi,
// bins_per_decade < 1, min_points < 3, or the range holds fewer than min_points points.
PowerLawFit fitPowerLaw(const Spectrum& spectrum, const PowerLawFitConfig& config);

}  // namespace sandpile
