// analyseSeries (analysis.h) on constructed series whose answers are known: a random walk's
// alpha, exact T_a, modes and f(w) of hand-made pulse trains, the skipped parts when an
// observable is off or the series is short, NaN in x_top, and library errors kept per part.
#include "sandpile/analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace sandpile {
namespace {

// splitmix64 and Box-Muller: the same normal variates on every platform.
struct Normal {
  std::uint64_t s;
  double uniform() {  // (0, 1]
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 1.0) / 9007199254740992.0;
  }
  double next() {
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * std::numbers::pi * uniform());
  }
};

std::vector<double> randomWalk(std::size_t n, std::uint64_t seed) {
  Normal g{seed};
  std::vector<double> x(n);
  double v = 0.0;
  for (double& xi : x) xi = (v += g.next());
  return x;
}

// The columns a job records, as the engine names them; an empty vector leaves a column out.
struct Columns {
  std::vector<double> x_top, k_l, k_r, N_l, N_r;
};

Series makeSeries(const Columns& c, std::size_t n, double dt_s) {
  Series s;
  s.addColumn("t", "sqrt(d/g)");
  for (std::size_t i = 0; i < n; ++i) s.columns()[0].values.push_back(static_cast<double>(i) * dt_s);
  auto add = [&](const char* name, const char* unit, const std::vector<double>& v) {
    if (v.empty()) return;
    s.addColumn(name, unit);
    s.columns().back().values = v;
  };
  add("x_top", "d", c.x_top);
  add("k_l", "m g d", c.k_l);
  add("k_r", "m g d", c.k_r);
  add("N_l", "1", c.N_l);
  add("N_r", "1", c.N_r);
  return s;
}

bool hasMessage(const JobAnalysis& a, const std::string& start, const std::string& word = "") {
  for (const std::string& m : a.messages)
    if (m.rfind(start, 0) == 0 && m.find(word) != std::string::npos) return true;
  return false;
}

std::string allMessages(const JobAnalysis& a) {
  std::string text;
  for (const std::string& m : a.messages) text += m + "\n";
  return text;
}

void append(std::vector<double>& x, double value, int length) { x.insert(x.end(), length, value); }

// 3000 samples of 0.1 with known answers (T = 1, Δt = 10 T = 10, so h = 50, 101-sample
// windows; gamma = 0.8 needs more than 80.8 samples):
//   [0, 1000)     k_r = 0.01 > k_l = 0           K' = 1
//   [1000, 2000)  k_l = 0.01 > k_r = 0           K' = -1
//   [2000, 3000)  both 0, but pulses of k_r on [2010 + 100 j, 2030 + 100 j), j = 0..8: 8
//                 samples of 1, 2 of 0.04 (below k_a = 0.05, a flicker), 10 of 1; and k_r = 1
//                 on [2990, 3000), cut by the end.
// The energies 0.01 stay below k_a. N_l alternates 10, 12 (std 1), N_r 20, 24 (std 2).
struct PulseTrain {
  static constexpr std::size_t n = 3000;
  static constexpr double dt_s = 0.1;
  Columns columns;
  JobConfig config;

  PulseTrain() {
    std::vector<double>& k_l = columns.k_l;
    std::vector<double>& k_r = columns.k_r;
    append(k_l, 0.0, 1000), append(k_r, 0.01, 1000);
    append(k_l, 0.01, 1000), append(k_r, 0.0, 1000);
    append(k_l, 0.0, 1000), append(k_r, 0.0, 1000);
    for (int j = 0; j < 9; ++j) {
      const std::size_t start = 2010 + 100 * j;
      for (std::size_t i = 0; i < 20; ++i) k_r[start + i] = (i == 8 || i == 9) ? 0.04 : 1.0;
    }
    for (std::size_t i = 2990; i < n; ++i) k_r[i] = 1.0;
    for (std::size_t i = 0; i < n; ++i) {
      columns.N_l.push_back(i % 2 ? 12.0 : 10.0);
      columns.N_r.push_back(i % 2 ? 24.0 : 20.0);
    }
    columns.x_top = randomWalk(n, 7);
    config.scene.feed.interval = 1.0;
    config.run.sample_interval = dt_s;
    config.analysis.avalanche.mode_window_T = 10.0;
    config.analysis.avalanche.gamma = 0.8;
    config.analysis.spectrum.segment_length = 100.0;  // 3 segments of 1000 samples
    config.analysis.fit.f_lo = 0.02;
    config.analysis.fit.f_hi = 1.0;
  }
  Series series() const { return makeSeries(columns, n, dt_s); }
};

TEST(AnalyseSeries, RandomWalkHasAlphaMinusTwo) {
  // 16 segments of 5000 samples (500 time units at dt_s = 0.1). A random walk's expected
  // periodogram is proportional to 1 / sin^2(pi f dt_s): slope -2 to 1e-3 below f = 0.1.
  // Each averaged ordinate has a relative spread 1/4 (16 exponential variates), about 0.11
  // in log10 S; over the 47 points of (0.004, 0.1) that gives a slope error near 0.06, so
  // 0.3 is a 5-sigma band; the reported standard error must be of that size too.
  const std::size_t n = 80000;
  const double dt_s = 0.1;
  Columns c;
  c.x_top = randomWalk(n, 42);
  JobConfig config;
  config.run.sample_interval = dt_s;
  config.analysis.spectrum.segment_length = 500.0;
  config.analysis.fit.f_lo = 0.004;
  config.analysis.fit.f_hi = 0.1;
  const JobAnalysis a = analyseSeries(makeSeries(c, n, dt_s), config);
  ASSERT_TRUE(a.alpha) << allMessages(a);
  EXPECT_NEAR(a.alpha->value, -2.0, 0.3);
  EXPECT_EQ(a.alpha->stderr_method, "segment_spread");
  EXPECT_EQ(a.alpha->segments, 16);
  EXPECT_EQ(a.alpha->points, 47);
  EXPECT_GT(a.alpha->std_error, 0.02);
  EXPECT_LT(a.alpha->std_error, 0.15);
  EXPECT_LT(std::abs(a.alpha->value + 2.0), 5 * a.alpha->std_error);
  EXPECT_NEAR(a.sample_interval, dt_s, 1e-12);
  ASSERT_TRUE(a.x_top_spectrum);
  EXPECT_EQ(a.x_top_spectrum->f.size(), 2500u);
  // k_lr and n_lr are off here: those parts say so and nothing else is lost.
  EXPECT_FALSE(a.T_a);
  EXPECT_FALSE(a.f_w);
  EXPECT_TRUE(hasMessage(a, "T_a:", "observables.k_lr is off")) << allMessages(a);
  EXPECT_TRUE(hasMessage(a, "f_w:", "observables.n_lr is off")) << allMessages(a);
}

TEST(AnalyseSeries, PulseTrainsGiveExactLifetimesModesAndSizes) {
  const PulseTrain p;
  const JobAnalysis a = analyseSeries(p.series(), p.config);
  EXPECT_TRUE(a.messages.empty()) << allMessages(a);

  // The paper's T_a: runs of 8 and 10 samples, 18 of them; the run at the end is censored.
  ASSERT_TRUE(a.T_a);
  EXPECT_EQ(a.T_a->count, 18);
  EXPECT_EQ(a.T_a->censored, 1);
  EXPECT_NEAR(a.T_a->value, 0.9, 1e-12);
  EXPECT_NE(a.T_a->definition.find("paper"), std::string::npos) << a.T_a->definition;
  // De-flickered: the 0.2 gap is shorter than merge_gap = 1, so each pulse is one run of 2.
  ASSERT_TRUE(a.T_a_deflickered);
  EXPECT_EQ(a.T_a_deflickered->count, 9);
  EXPECT_EQ(a.T_a_deflickered->censored, 1);
  EXPECT_NEAR(a.T_a_deflickered->value, 2.0, 1e-12);
  EXPECT_NE(a.T_a_deflickered->definition.find("de-flickered"), std::string::npos);

  // Modes: right on 0..969 (until fewer than 81 of the 101 samples are K' = 1), competitive
  // on 970..1029, left on 1030..1969, competitive from 1970 on (pulses hold at most 40 of a
  // window).
  ASSERT_TRUE(a.modes);
  EXPECT_EQ(a.modes->window_samples, 101u);
  EXPECT_NEAR(a.modes->mode_window, 10.0, 1e-12);  // mode_window_T * T
  EXPECT_DOUBLE_EQ(a.modes->fraction_right, 970.0 / 3000.0);
  EXPECT_DOUBLE_EQ(a.modes->fraction_left, 940.0 / 3000.0);
  EXPECT_DOUBLE_EQ(a.modes->fraction_competitive, 1090.0 / 3000.0);
  EXPECT_EQ(a.modes->right.count, 0);  // its only run starts at the first sample
  EXPECT_EQ(a.modes->right.censored, 1);
  EXPECT_EQ(a.modes->left.count, 1);
  EXPECT_NEAR(a.modes->left.mean, 94.0, 1e-9);
  EXPECT_EQ(a.modes->competitive.count, 1);
  EXPECT_EQ(a.modes->competitive.censored, 1);
  EXPECT_NEAR(a.modes->competitive.mean, 6.0, 1e-9);
  ASSERT_EQ(a.K_prime.size(), PulseTrain::n);
  ASSERT_EQ(a.K.size(), PulseTrain::n);
  ASSERT_EQ(a.t.size(), PulseTrain::n);
  EXPECT_EQ(a.K_prime[0], 1);
  EXPECT_EQ(a.K_prime[1500], -1);
  EXPECT_EQ(a.K_prime[2005], 0);
  EXPECT_EQ(a.K[2005], -1);  // k_l < k_r is false when both are 0

  // f(w) and the time scales with the paper-definition T_a.
  ASSERT_TRUE(a.f_w);
  EXPECT_DOUBLE_EQ(a.f_w->std_left, 1.0);
  EXPECT_DOUBLE_EQ(a.f_w->std_right, 2.0);
  EXPECT_DOUBLE_EQ(a.f_w->mean_std, 1.5);
  ASSERT_TRUE(a.time_scales);
  EXPECT_NEAR(a.time_scales->T_s, 1.5, 1e-12);
  EXPECT_NEAR(a.time_scales->T_star, 0.9 / 1.5, 1e-12);
  EXPECT_NEAR(a.time_scales->ratio, 1.5 / 0.9, 1e-12);

  // Both spectra: same segments, same frequencies.
  ASSERT_TRUE(a.alpha && a.alpha_K) << allMessages(a);
  EXPECT_EQ(a.x_top_spectrum->segments, 3);
  EXPECT_EQ(a.K_spectrum->f, a.x_top_spectrum->f);
}

TEST(AnalyseSeries, MissingObservablesAreNotedAndTheRestComputed) {
  PulseTrain p;
  p.columns.x_top.clear();
  const JobAnalysis noTop = analyseSeries(p.series(), p.config);
  EXPECT_FALSE(noTop.alpha);
  EXPECT_FALSE(noTop.x_top_spectrum);
  EXPECT_TRUE(hasMessage(noTop, "alpha:", "observables.x_top is off")) << allMessages(noTop);
  EXPECT_EQ(noTop.messages.size(), 1u) << allMessages(noTop);
  ASSERT_TRUE(noTop.T_a && noTop.modes && noTop.f_w && noTop.time_scales && noTop.alpha_K);
  EXPECT_NEAR(noTop.T_a->value, 0.9, 1e-12);

  PulseTrain q;
  q.columns.k_l.clear();
  q.columns.k_r.clear();
  const JobAnalysis noK = analyseSeries(q.series(), q.config);
  for (const char* part : {"alpha_K:", "T_a:", "T_a_deflickered:", "modes:"})
    EXPECT_TRUE(hasMessage(noK, part, "observables.k_lr is off")) << part << "\n" << allMessages(noK);
  EXPECT_TRUE(hasMessage(noK, "T_s, T_star, Ts_over_Ta:", "need T_a")) << allMessages(noK);
  EXPECT_FALSE(noK.T_a || noK.T_a_deflickered || noK.modes || noK.alpha_K || noK.time_scales);
  EXPECT_TRUE(noK.K.empty() && noK.K_prime.empty());
  ASSERT_TRUE(noK.alpha && noK.f_w);
  EXPECT_DOUBLE_EQ(noK.f_w->mean_std, 1.5);

  PulseTrain r;
  r.columns.N_l.clear();
  r.columns.N_r.clear();
  const JobAnalysis noN = analyseSeries(r.series(), r.config);
  EXPECT_TRUE(hasMessage(noN, "f_w:", "observables.n_lr is off")) << allMessages(noN);
  EXPECT_FALSE(noN.f_w || noN.time_scales);
  EXPECT_TRUE(noN.T_a && noN.modes && noN.alpha);
}

TEST(AnalyseSeries, LeadingNaNOfXTopIsDroppedLaterNaNFailsAlphaOnly) {
  PulseTrain p;
  for (std::size_t i = 0; i < 100; ++i) p.columns.x_top[i] = std::nan("");
  const JobAnalysis lead = analyseSeries(p.series(), p.config);
  ASSERT_TRUE(lead.alpha) << allMessages(lead);
  EXPECT_EQ(lead.x_top_leading_nan, 100u);
  EXPECT_TRUE(hasMessage(lead, "alpha: note:", "first 100 samples")) << allMessages(lead);
  // 2900 samples left: 2 whole segments of 1000.
  EXPECT_EQ(lead.x_top_spectrum->segments, 2);
  EXPECT_EQ(lead.x_top_spectrum->samples_unused, 900u);

  p.columns.x_top[500] = std::nan("");
  const JobAnalysis gap = analyseSeries(p.series(), p.config);
  EXPECT_FALSE(gap.alpha);
  EXPECT_FALSE(gap.x_top_spectrum);
  EXPECT_TRUE(hasMessage(gap, "alpha: failed:", "sample 500")) << allMessages(gap);
  ASSERT_TRUE(gap.T_a && gap.modes && gap.f_w && gap.alpha_K && gap.time_scales);
  EXPECT_NEAR(gap.T_a->value, 0.9, 1e-12);

  PulseTrain q;
  q.columns.x_top.assign(PulseTrain::n, std::nan(""));
  const JobAnalysis none = analyseSeries(q.series(), q.config);
  EXPECT_FALSE(none.alpha);
  EXPECT_TRUE(hasMessage(none, "alpha: skipped:", "NaN at every sample")) << allMessages(none);
}

TEST(AnalyseSeries, LibraryErrorsStayInTheirPart) {
  // A constant x_top has S = 0 everywhere: no logarithm, so the fit throws. The spectrum is
  // kept, alpha is not, and nothing else is lost.
  PulseTrain p;
  p.columns.x_top.assign(PulseTrain::n, 1.5);
  const JobAnalysis a = analyseSeries(p.series(), p.config);
  EXPECT_TRUE(a.x_top_spectrum);
  EXPECT_FALSE(a.alpha);
  EXPECT_TRUE(hasMessage(a, "alpha: failed:", "usable points")) << allMessages(a);
  EXPECT_TRUE(a.alpha_K && a.T_a && a.T_a_deflickered && a.modes && a.f_w && a.time_scales);

  // A gamma the library rejects fails the modes only.
  PulseTrain q;
  q.config.analysis.avalanche.gamma = 1.0;
  const JobAnalysis b = analyseSeries(q.series(), q.config);
  EXPECT_FALSE(b.modes);
  EXPECT_TRUE(b.K_prime.empty());
  EXPECT_TRUE(hasMessage(b, "modes: failed:", "gamma")) << allMessages(b);
  EXPECT_TRUE(b.alpha && b.T_a && b.f_w && b.time_scales);
}

TEST(AnalyseSeries, ShortSeriesSkipsTheSpectraOnly) {
  PulseTrain p;
  p.config.analysis.spectrum.segment_length = 1000.0;  // the series lasts 300
  const JobAnalysis a = analyseSeries(p.series(), p.config);
  EXPECT_FALSE(a.alpha || a.x_top_spectrum || a.alpha_K || a.K_spectrum);
  EXPECT_TRUE(hasMessage(a, "alpha: skipped:", "lasts 300")) << allMessages(a);
  EXPECT_TRUE(hasMessage(a, "alpha_K: skipped:", "analysis.spectrum.segment_length = 1000"))
      << allMessages(a);
  EXPECT_TRUE(a.T_a && a.modes && a.f_w && a.time_scales);
}

TEST(AnalyseSeries, NoTAMeansNoTimeScales) {
  PulseTrain p;
  p.config.analysis.avalanche.k_a = 10.0;  // no sample above it
  const JobAnalysis a = analyseSeries(p.series(), p.config);
  ASSERT_TRUE(a.T_a);
  EXPECT_EQ(a.T_a->count, 0);
  EXPECT_TRUE(std::isnan(a.T_a->value));
  EXPECT_FALSE(a.time_scales);
  EXPECT_TRUE(hasMessage(a, "T_s, T_star, Ts_over_Ta: skipped:", "T_a is undefined")) << allMessages(a);

  PulseTrain q;
  q.config.scene.effects.feeding = false;
  const JobAnalysis b = analyseSeries(q.series(), q.config);
  EXPECT_FALSE(b.time_scales);
  EXPECT_TRUE(hasMessage(b, "T_s, T_star, Ts_over_Ta: skipped:", "feeding is off")) << allMessages(b);
}

TEST(AnalyseSeries, DisabledOrEmptyComputesNothing) {
  PulseTrain p;
  p.config.analysis.enabled = false;
  const JobAnalysis off = analyseSeries(p.series(), p.config);
  EXPECT_FALSE(off.alpha || off.T_a || off.modes || off.f_w);
  ASSERT_EQ(off.messages.size(), 1u);
  EXPECT_NE(off.messages[0].find("analysis.enabled"), std::string::npos);

  const JobAnalysis empty = analyseSeries(makeSeries(Columns{}, 1, 0.1), JobConfig{});
  EXPECT_FALSE(empty.alpha || empty.T_a);
  EXPECT_TRUE(hasMessage(empty, "analysis: skipped:", "1 samples")) << allMessages(empty);
}

// validate() counts the fit points as fitPowerLaw does (config.cpp mirrors spectrum.cpp): a
// fit range it accepts never throws for lack of points, and one it rejects always does.
TEST(AnalyseSeries, ValidateCountsFitPointsAsTheLibrary) {
  const double dt_s = 0.1;
  JobConfig config;
  config.run.sample_interval = dt_s;
  config.analysis.spectrum.segment_length = 50.0;  // 500 samples, Δf = 0.02
  const std::vector<double> x = randomWalk(500, 3);
  const Spectrum spectrum = averagedPeriodogram(x, dt_s, config.analysis.spectrum);
  int accepted = 0, rejected = 0;
  for (const FitBinning binning : {FitBinning::None, FitBinning::LogBins}) {
    for (const int bins : {1, 3, 10, 50}) {
      for (int lo = 1; lo <= 12; ++lo) {
        for (int width = 1; width <= 12; ++width) {
          PowerLawFitConfig& fit = config.analysis.fit;
          fit.binning = binning;
          fit.bins_per_decade = bins;
          fit.f_lo = 0.02 * lo * (lo % 3 == 0 ? 1.0 : 1.1);  // on a frequency, or between two
          fit.f_hi = fit.f_lo + 0.01 * width;
          bool pointsError = false;
          for (const FieldError& e : validate(config)) {
            ASSERT_EQ(e.path, "analysis.fit") << e.value << " " << e.allowed;
            pointsError = true;
          }
          bool throws = false;
          try {
            fitPowerLaw(spectrum, fit);
          } catch (const std::invalid_argument&) {
            throws = true;
          }
          EXPECT_EQ(pointsError, throws) << "f_lo " << fit.f_lo << " f_hi " << fit.f_hi
                                         << " bins " << bins << " binned " << (binning == FitBinning::LogBins);
          (throws ? rejected : accepted) += 1;
        }
      }
    }
  }
  EXPECT_GT(accepted, 100);
  EXPECT_GT(rejected, 100);
}

}  // namespace
}  // namespace sandpile
