// Averaged periodogram and power-law fit (spectrum.h) on synthetic series with known answers:
// a brute-force DFT, Parseval, a sine's peak, white noise (alpha = 0), a random walk
// (alpha = -2), random-phase 1/f^1.5 noise (alpha = -1.5), the 1/sqrt(nseg) law of the
// standard error, scipy.signal as an independent reference, and the error messages.
#include "sandpile/spectrum.h"
#include "sandpile/rng.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace sandpile {
namespace {

constexpr double kPi = std::numbers::pi;

// The engine's portable generator (rng.h): the same numbers on every platform.
using sandpile::Rng;

std::vector<double> whiteNoise(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> x(n);
  for (double& v : x) v = rng.normal();
  return x;
}

using test::randomWalk;

// In-place iterative radix-2 FFT, sign +1 (the inverse direction, unnormalised).
void inverseFft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = 2.0 * kPi / static_cast<double>(len);
    for (std::size_t i = 0; i < n; i += len)
      for (std::size_t k = 0; k < len / 2; ++k) {
        const std::complex<double> w(std::cos(ang * k), std::sin(ang * k));
        const auto u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
      }
  }
}

// Noise with E S(f) ∝ f^-beta exactly at the Fourier frequencies of segments of L samples
// (L a power of 2): each segment is the inverse transform of complex Gaussian coefficients
// scaled by f^(-beta/2), so each periodogram ordinate is beta's power law times an
// exponential variate, as for a real Gaussian process, without leakage from outside.
std::vector<double> powerLawNoise(int segments, std::size_t L, double beta, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> x;
  x.reserve(segments * L);
  std::vector<std::complex<double>> c(L);
  for (int s = 0; s < segments; ++s) {
    std::fill(c.begin(), c.end(), std::complex<double>(0.0, 0.0));
    for (std::size_t k = 1; k < L / 2; ++k) {
      const double a = std::pow(static_cast<double>(k), -beta / 2.0) / std::sqrt(2.0);
      c[k] = std::complex<double>(a * rng.normal(), a * rng.normal());
      c[L - k] = std::conj(c[k]);
    }
    c[L / 2] = std::pow(static_cast<double>(L / 2), -beta / 2.0) * rng.normal();
    inverseFft(c);
    for (std::size_t j = 0; j < L; ++j) x.push_back(c[j].real());
  }
  return x;
}

// Reference detrend and window of one segment.
std::vector<double> prepare(std::span<const double> x, Detrend detrend, Window window, double& U) {
  const std::size_t L = x.size();
  std::vector<double> y(x.begin(), x.end());
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= L;
  if (detrend == Detrend::Mean) {
    for (double& v : y) v -= mean;
  } else {
    // Least squares a + b j solved by the normal equations in j (not centred).
    double sj = 0, sjj = 0, sy = 0, sjy = 0;
    for (std::size_t j = 0; j < L; ++j) {
      sj += j;
      sjj += double(j) * j;
      sy += y[j];
      sjy += j * y[j];
    }
    const double b = (L * sjy - sj * sy) / (L * sjj - sj * sj), a = (sy - b * sj) / L;
    for (std::size_t j = 0; j < L; ++j) y[j] -= a + b * j;
  }
  U = 1.0;
  if (window == Window::Hann) {
    double sum = 0.0;
    for (std::size_t j = 0; j < L; ++j) {
      const double w = 0.5 * (1.0 - std::cos(2.0 * kPi * j / L));
      y[j] *= w;
      sum += w * w;
    }
    U = sum / L;
  }
  return y;
}

// One-sided periodogram by the O(L^2) DFT, the convention of spectrum.h.
std::vector<double> directPeriodogram(std::span<const double> x, double dt, Detrend detrend, Window window) {
  const std::size_t L = x.size();
  double U;
  const auto y = prepare(x, detrend, window, U);
  std::vector<double> S;
  for (std::size_t k = 1; k <= L / 2; ++k) {
    double re = 0.0, im = 0.0;
    for (std::size_t j = 0; j < L; ++j) {
      const double ph = -2.0 * kPi * static_cast<double>((j * k) % L) / L;
      re += y[j] * std::cos(ph);
      im += y[j] * std::sin(ph);
    }
    const double c = (2 * k == L) ? 1.0 : 2.0;
    S.push_back(c * dt * (re * re + im * im) / (L * U));
  }
  return S;
}

double maxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

using test::expectInvalid;

TEST(AveragedPeriodogram, EqualsDirectDftOnSmallInputs) {
  const double dt = 0.5;
  for (std::size_t L : {64u, 63u}) {
    const auto x = whiteNoise(3 * L + 5, 11 + L);  // 3 segments, 5 samples left over
    for (Detrend d : {Detrend::Mean, Detrend::Linear})
      for (Window w : {Window::None, Window::Hann}) {
        SpectrumConfig cfg;
        cfg.segment_length = L * dt;
        cfg.detrend = d;
        cfg.window = w;
        const Spectrum sp = averagedPeriodogram(x, dt, cfg);
        ASSERT_EQ(sp.segments, 3);
        ASSERT_EQ(sp.segment_samples, L);
        ASSERT_EQ(sp.samples_unused, 5u);
        ASSERT_EQ(sp.f.size(), L / 2);
        EXPECT_DOUBLE_EQ(sp.df, 1.0 / (L * dt));
        std::vector<double> mean(L / 2, 0.0);
        for (int s = 0; s < 3; ++s) {
          const auto ref = directPeriodogram(std::span<const double>(x).subspan(s * L, L), dt, d, w);
          const auto got = sp.segment(s);
          for (std::size_t k = 0; k < ref.size(); ++k) {
            EXPECT_NEAR(got[k], ref[k], 1e-10 * maxAbs(ref)) << "L " << L << " segment " << s << " k " << k + 1;
            mean[k] += ref[k] / 3.0;
          }
        }
        for (std::size_t k = 0; k < mean.size(); ++k) {
          EXPECT_NEAR(sp.S[k], mean[k], 1e-10 * maxAbs(mean));
          EXPECT_DOUBLE_EQ(sp.f[k], (k + 1) / (L * dt));
        }
      }
  }
}

TEST(AveragedPeriodogram, ParsevalGivesTheSegmentVariance) {
  const double dt = 0.1;
  for (std::size_t L : {1000u, 999u}) {
    auto x = randomWalk(4 * L, 5);
    for (Detrend d : {Detrend::Mean, Detrend::Linear}) {
      SpectrumConfig cfg;
      cfg.segment_length = L * dt;
      cfg.detrend = d;
      const Spectrum sp = averagedPeriodogram(x, dt, cfg);
      for (int s = 0; s < sp.segments; ++s) {
        double U;
        const auto y = prepare(std::span<const double>(x).subspan(s * L, L), d, Window::None, U);
        double var = 0.0;  // (1/L) sum of squared residuals: the variance about the mean / line
        for (double v : y) var += v * v;
        var /= L;
        double sum = 0.0;
        for (double v : sp.segment(s)) sum += v * sp.df;
        EXPECT_NEAR(sum, var, 1e-10 * var) << "L " << L << " segment " << s;
      }
    }
    // Hann: sum S Δf = [sum (w y)^2 - Y_0^2 / L] / (L U), the identity stated in spectrum.h.
    SpectrumConfig cfg;
    cfg.segment_length = L * dt;
    cfg.window = Window::Hann;
    const Spectrum sp = averagedPeriodogram(x, dt, cfg);
    for (int s = 0; s < sp.segments; ++s) {
      double U;
      const auto y = prepare(std::span<const double>(x).subspan(s * L, L), Detrend::Mean, Window::Hann, U);
      double sq = 0.0, y0 = 0.0;
      for (double v : y) {
        sq += v * v;
        y0 += v;
      }
      const double expected = (sq - y0 * y0 / L) / (L * U);
      double sum = 0.0;
      for (double v : sp.segment(s)) sum += v * sp.df;
      EXPECT_NEAR(sum, expected, 1e-10 * expected);
    }
  }
}

TEST(AveragedPeriodogram, SinePeaksAtItsFrequency) {
  const double dt = 0.1;
  const std::size_t L = 10000;  // 1000 time units, df = 1e-3
  for (double f0 : {0.037, 0.0123, 1.234}) {
    std::vector<double> x(4 * L);
    for (std::size_t j = 0; j < x.size(); ++j) x[j] = 3.0 * std::sin(2.0 * kPi * f0 * j * dt + 0.3);
    for (Window w : {Window::None, Window::Hann}) {
      SpectrumConfig cfg;
      cfg.segment_length = 1000.0;
      cfg.window = w;
      const Spectrum sp = averagedPeriodogram(x, dt, cfg);
      const auto peak = std::max_element(sp.S.begin(), sp.S.end()) - sp.S.begin();
      EXPECT_LE(std::abs(sp.f[peak] - f0), 0.5 * sp.df + 1e-12) << "f0 " << f0;
      if (std::abs(f0 / sp.df - std::round(f0 / sp.df)) < 1e-9 && w == Window::None) {
        // On a Fourier frequency all the power, A^2/2, sits in the one bin.
        EXPECT_NEAR(sp.S[peak] * sp.df, 4.5, 1e-9);
        EXPECT_NEAR(sp.S_stderr[peak], 0.0, 1e-9 * sp.S[peak]);
      }
    }
  }
}

// The tolerances of the three alpha tests: 5 standard errors of alpha as estimated from the
// spread of the per-segment slopes (the test also bounds that standard error, so the check
// is not vacuous). With 64 segments of 77-95 fit points each, one segment's slope scatters
// by ~0.2, so the standard error is ~0.03 and the tolerance ~0.15; a correct estimator fails
// it with probability ~1e-6, and the fixed seeds make the outcome reproducible anyway.
// The mean of the per-segment slopes is checked only for the unbinned fit: a log bin of one
// segment's periodogram is log10 of a mean of m exponential variates, biased by
// (psi(m) - ln m)/ln 10 (-0.25 for m = 1, -> 0 for large m), and the low-f bins hold fewer
// points than the high-f ones, so per-segment binned slopes lean positive (spectrum.h).
void expectAlpha(const PowerLawFit& fit, double alpha, double max_stderr) {
  SCOPED_TRACE(fit.binning);
  EXPECT_EQ(fit.stderr_method, "segment_spread");
  EXPECT_GT(fit.std_error, 0.0);
  EXPECT_LT(fit.std_error, max_stderr);
  EXPECT_NEAR(fit.value, alpha, 5.0 * fit.std_error) << "std_error " << fit.std_error;
  if (fit.binning == "none") {
    EXPECT_NEAR(fit.segment_slope_mean, alpha, 5.0 * fit.std_error);
  }
}

TEST(FitPowerLaw, WhiteNoiseHasAlphaZero) {
  const auto x = whiteNoise(64 * 10000, 1);
  const Spectrum sp = averagedPeriodogram(x, 1.0, SpectrumConfig{});  // L = 1e4, 64 segments
  ASSERT_EQ(sp.segments, 64);
  // One-sided density of unit white noise: 2 sigma^2 dt = 2 at every f.
  double mean = 0.0;
  for (double v : sp.S) mean += v / sp.S.size();
  EXPECT_NEAR(mean, 2.0, 0.01);
  const PowerLawFit fit = fitPowerLaw(sp, PowerLawFitConfig{});
  EXPECT_EQ(fit.points, 94);  // k = 6 .. 99: the open interval (5e-4, 1e-2) at Δf = 1e-4
  EXPECT_EQ(fit.segments, 64);
  EXPECT_EQ(fit.segments_fitted, 64);
  EXPECT_DOUBLE_EQ(fit.segment_length, 1e4);
  expectAlpha(fit, 0.0, 0.05);
  PowerLawFitConfig binned;
  binned.binning = FitBinning::LogBins;
  const PowerLawFit bfit = fitPowerLaw(sp, binned);
  EXPECT_EQ(bfit.binning, "log10 bins, 10 per decade");
  EXPECT_LE(bfit.points, 13);  // 1.3 decades at 10 bins per decade
  expectAlpha(bfit, 0.0, 0.05);
}

TEST(FitPowerLaw, RandomWalkHasAlphaMinusTwo) {
  // E S_k ∝ 1 / sin^2(pi f dt) exactly for a mean-removed random-walk segment; its local slope
  // at f = 0.01 differs from -2 by 7e-4, far inside the tolerance.
  const auto x = randomWalk(64 * 10000, 2);
  const Spectrum sp = averagedPeriodogram(x, 1.0, SpectrumConfig{});
  expectAlpha(fitPowerLaw(sp, PowerLawFitConfig{}), -2.0, 0.05);
  PowerLawFitConfig binned;
  binned.binning = FitBinning::LogBins;
  expectAlpha(fitPowerLaw(sp, binned), -2.0, 0.05);
}

TEST(FitPowerLaw, SynthesisedOneOverFToTheOnePointFiveNoise) {
  const std::size_t L = 8192;
  const auto x = powerLawNoise(64, L, 1.5, 3);
  SpectrumConfig cfg;
  cfg.segment_length = 8192.0;
  const Spectrum sp = averagedPeriodogram(x, 1.0, cfg);
  const PowerLawFit fit = fitPowerLaw(sp, PowerLawFitConfig{});
  EXPECT_EQ(fit.points, 77);  // k = 5 .. 81 at Δf = 1/8192
  expectAlpha(fit, -1.5, 0.05);
  PowerLawFitConfig binned;
  binned.binning = FitBinning::LogBins;
  binned.bins_per_decade = 5;
  expectAlpha(fitPowerLaw(sp, binned), -1.5, 0.05);
  // fit_S: 10^b f^alpha inside the open fit range, NaN outside.
  ASSERT_EQ(fit.fit_S.size(), sp.f.size());
  for (std::size_t k = 0; k < sp.f.size(); ++k) {
    if (sp.f[k] > 5e-4 && sp.f[k] < 1e-2)
      EXPECT_NEAR(fit.fit_S[k], std::pow(10.0, fit.intercept) * std::pow(sp.f[k], fit.value), 1e-12 * fit.fit_S[k]);
    else
      EXPECT_TRUE(std::isnan(fit.fit_S[k])) << k;
  }
}

TEST(FitPowerLaw, StandardErrorShrinksAsOneOverSqrtSegments) {
  // For white Gaussian noise each periodogram ordinate is an independent exponential variate,
  // whose log10 has variance (pi^2/6)/ln(10)^2, so one segment's slope has standard deviation
  // sigma = 0.557/sqrt(Sxx), Sxx the spread of log10 f over the fit points. std_error should
  // then be sigma/sqrt(nseg); the sample standard deviation of nseg slopes is within
  // 3/sqrt(2(nseg-1)) of the true one at 3 sigma.
  const std::size_t L = 1000;
  PowerLawFitConfig fc;
  fc.f_lo = 5e-3;
  fc.f_hi = 1e-1;
  for (int nseg : {16, 64, 256}) {
    const auto x = whiteNoise(nseg * L, 100 + nseg);
    SpectrumConfig cfg;
    cfg.segment_length = 1000.0;
    const Spectrum sp = averagedPeriodogram(x, 1.0, cfg);
    const PowerLawFit fit = fitPowerLaw(sp, fc);
    double mx = 0.0, sxx = 0.0;
    int n = 0;
    for (double f : sp.f)
      if (f > 5e-3 * (1 + 1e-9) && f < 1e-1 * (1 - 1e-9)) {
        mx += std::log10(f);
        ++n;
      }
    mx /= n;
    for (double f : sp.f)
      if (f > 5e-3 * (1 + 1e-9) && f < 1e-1 * (1 - 1e-9)) sxx += (std::log10(f) - mx) * (std::log10(f) - mx);
    ASSERT_EQ(n, fit.points);
    const double sigma = kPi / std::sqrt(6.0) / std::log(10.0) / std::sqrt(sxx);
    const double ratio = fit.std_error * std::sqrt(nseg) / sigma;
    EXPECT_NEAR(ratio, 1.0, 3.0 / std::sqrt(2.0 * (nseg - 1))) << "nseg " << nseg;
  }
}

TEST(FitPowerLaw, OneSegmentFallsBackToTheRegressionError) {
  const auto x = randomWalk(10000, 4);
  const Spectrum sp = averagedPeriodogram(x, 1.0, SpectrumConfig{});
  ASSERT_EQ(sp.segments, 1);
  for (double e : sp.S_stderr) EXPECT_TRUE(std::isnan(e));
  const PowerLawFit fit = fitPowerLaw(sp, PowerLawFitConfig{});
  EXPECT_EQ(fit.stderr_method, "regression");
  EXPECT_EQ(fit.segments_fitted, 1);
  EXPECT_DOUBLE_EQ(fit.std_error, fit.regression_std_error);
  EXPECT_GT(fit.std_error, 0.0);
  EXPECT_DOUBLE_EQ(fit.segment_slope_mean, fit.value);
}

TEST(FitPowerLaw, ExactPowerLawIsRecoveredByBothFits) {
  // A hand-made spectrum S = 3 f^-1.5: both fits return it to round-off.
  Spectrum sp;
  sp.segments = 2;
  sp.df = 1e-4;
  for (int k = 1; k <= 200; ++k) {
    sp.f.push_back(k * 1e-4);
    sp.S.push_back(3.0 * std::pow(k * 1e-4, -1.5));
  }
  sp.segment_S = sp.S;
  sp.segment_S.insert(sp.segment_S.end(), sp.S.begin(), sp.S.end());
  for (FitBinning b : {FitBinning::None, FitBinning::LogBins}) {
    PowerLawFitConfig cfg;
    cfg.binning = b;
    const PowerLawFit fit = fitPowerLaw(sp, cfg);
    // A log bin's point is log10 of the mean S at the mean log10 f, which is not on the line:
    // the binned fit is exact only to the curvature within a bin (<= 0.2 %).
    const double tol = b == FitBinning::None ? 1e-12 : 2e-3;
    EXPECT_NEAR(fit.value, -1.5, tol);
    EXPECT_NEAR(fit.intercept, std::log10(3.0), b == FitBinning::None ? 1e-11 : 1e-2);
  }
}

TEST(AveragedPeriodogram, ThreadsGetTheSameResult) {
  // Lengths no other test plans, two threads racing for the same one: the threads plan
  // concurrently (serialised by the planner mutex) before the serial reference runs.
  const auto x = whiteNoise(60000, 9);
  const double lengths[] = {1001, 1503, 2007, 2511, 3001, 1001};
  std::vector<std::vector<double>> parallel(6), serial;
  std::vector<std::thread> threads;
  for (int i = 0; i < 6; ++i)
    threads.emplace_back([&, i] {
      SpectrumConfig cfg;
      cfg.segment_length = lengths[i];
      parallel[i] = averagedPeriodogram(x, 1.0, cfg).S;
    });
  for (auto& t : threads) t.join();
  for (double len : lengths) {
    SpectrumConfig cfg;
    cfg.segment_length = len;
    serial.push_back(averagedPeriodogram(x, 1.0, cfg).S);
  }
  for (int i = 0; i < 6; ++i) EXPECT_EQ(parallel[i], serial[i]);
}

TEST(AveragedPeriodogram, InvalidInputsNameTheParameter) {
  const auto x = whiteNoise(1000, 1);
  SpectrumConfig cfg;
  expectInvalid([&] { averagedPeriodogram(x, 1.0, cfg); }, {"segment_length", "10000", "1000 samples"});
  cfg.segment_length = 100.0;
  expectInvalid([&] { averagedPeriodogram(x, 0.0, cfg); }, {"dt_s", "0"});
  expectInvalid([&] { averagedPeriodogram(x, -1.0, cfg); }, {"dt_s", "-1"});
  cfg.segment_length = 1.0;
  expectInvalid([&] { averagedPeriodogram(x, 1.0, cfg); }, {"segment_length", "at least 2"});
  cfg.segment_length = -5.0;
  expectInvalid([&] { averagedPeriodogram(x, 1.0, cfg); }, {"segment_length", "-5"});
  auto bad = x;
  bad[17] = std::nan("");
  cfg.segment_length = 100.0;
  expectInvalid([&] { averagedPeriodogram(bad, 1.0, cfg); }, {"x[17]", "nan"});
}

TEST(FitPowerLaw, InvalidInputsNameTheParameter) {
  const auto x = whiteNoise(20000, 1);
  SpectrumConfig scfg;
  scfg.segment_length = 1000.0;
  const Spectrum sp = averagedPeriodogram(x, 1.0, scfg);  // Δf = 1e-3
  PowerLawFitConfig cfg;
  cfg.f_lo = 0.02;
  cfg.f_hi = 0.01;
  expectInvalid([&] { fitPowerLaw(sp, cfg); }, {"f_lo = 0.02", "f_hi = 0.01"});
  cfg.f_lo = 0.0;
  expectInvalid([&] { fitPowerLaw(sp, cfg); }, {"f_lo = 0"});
  cfg = PowerLawFitConfig{};  // (5e-4, 1e-2) holds k = 1 .. 9 at Δf = 1e-3: 9 points, fine
  EXPECT_EQ(fitPowerLaw(sp, cfg).points, 9);
  cfg.f_hi = 2.5e-3;  // only k = 1, 2
  expectInvalid([&] { fitPowerLaw(sp, cfg); }, {"f_lo", "f_hi", "2 usable points", "min_points = 3"});
  cfg = PowerLawFitConfig{};
  cfg.binning = FitBinning::LogBins;
  cfg.bins_per_decade = 0;
  expectInvalid([&] { fitPowerLaw(sp, cfg); }, {"bins_per_decade = 0"});
  cfg.bins_per_decade = 1;  // 1.3 decades: 2 bins
  expectInvalid([&] { fitPowerLaw(sp, cfg); }, {"2 usable points"});
  cfg = PowerLawFitConfig{};
  cfg.min_points = 2;
  expectInvalid([&] { fitPowerLaw(sp, cfg); }, {"min_points = 2"});
}

// Cross-check against scipy.signal.welch / periodogram (an independent implementation of the
// same one-sided density convention). The interpreter on PATH may lack scipy while the
// system one has it, so both are tried.
TEST(AveragedPeriodogram, AgreesWithScipy) {
  std::string python;
  for (const char* candidate : {"python3", "/usr/bin/python3"}) {
    const std::string probe = std::string(candidate) + " -c 'import scipy.signal' >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) {
      python = candidate;
      break;
    }
  }
  if (python.empty()) GTEST_SKIP() << "python3 cannot import scipy (apt-get install python3-scipy)";

  const auto dir = std::filesystem::temp_directory_path() / ("sandpile_spectrum_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const double dt = 0.25;
  const std::size_t L = 1024;
  const auto x = randomWalk(4 * L + 100, 21);
  {
    std::ofstream out(dir / "x.txt");
    out.precision(17);
    for (double v : x) out << v << '\n';
  }
  {
    std::ofstream py(dir / "ref.py");
    py << "import numpy as np, scipy.signal as sg, sys\n"
          "d = sys.argv[1]; x = np.loadtxt(d + '/x.txt'); fs = 1.0 / " << dt << "; L = " << L << "\n"
          "runs = [('boxcar', 'constant'), ('boxcar', 'linear'), ('hann', 'constant')]\n"
          "for i, (w, dtr) in enumerate(runs):\n"
          "    f, p = sg.welch(x, fs=fs, window=w, nperseg=L, noverlap=0, detrend=dtr, scaling='density', average='mean')\n"
          "    np.savetxt(d + '/welch%d.txt' % i, np.column_stack([f, p]), fmt='%.17g')\n"
          "f, p = sg.periodogram(x[:L], fs=fs, window='boxcar', detrend='constant', scaling='density')\n"
          "np.savetxt(d + '/periodogram.txt', np.column_stack([f, p]), fmt='%.17g')\n";
  }
  const std::string cmd = python + " " + (dir / "ref.py").string() + " " + dir.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  auto load = [&](const std::string& name, std::vector<double>& f, std::vector<double>& p) {
    std::ifstream in(dir / name);
    double a, b;
    while (in >> a >> b) {
      f.push_back(a);
      p.push_back(b);
    }
  };
  auto compare = [&](const Spectrum& sp, const std::string& name) {
    std::vector<double> f, p;
    load(name, f, p);
    ASSERT_EQ(f.size(), sp.f.size() + 1) << name;  // scipy includes f = 0
    const double scale = maxAbs(p);
    for (std::size_t k = 0; k < sp.f.size(); ++k) {
      EXPECT_NEAR(sp.f[k], f[k + 1], 1e-12) << name;
      EXPECT_NEAR(sp.S[k], p[k + 1], 1e-10 * scale) << name << " k " << k + 1;
    }
  };
  const std::pair<Window, Detrend> runs[] = {
      {Window::None, Detrend::Mean}, {Window::None, Detrend::Linear}, {Window::Hann, Detrend::Mean}};
  for (int i = 0; i < 3; ++i) {
    SpectrumConfig cfg;
    cfg.segment_length = L * dt;
    cfg.window = runs[i].first;
    cfg.detrend = runs[i].second;
    compare(averagedPeriodogram(x, dt, cfg), "welch" + std::to_string(i) + ".txt");
  }
  SpectrumConfig one;
  one.segment_length = L * dt;
  compare(averagedPeriodogram(std::span<const double>(x).first(L), dt, one), "periodogram.txt");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sandpile
