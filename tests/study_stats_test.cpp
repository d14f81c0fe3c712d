// The report's statistics (client/study_stats.h) against closed forms, and the calibration of
// its errors on synthetic runs with a known exponent and a known spread between runs: the
// reported intervals must cover the truth at their nominal rates, and the within-run error
// must be seen to fail on the same data (so that the check can fail).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "sandpile/replicas.h"
#include "sandpile/spectrum.h"
#include "study_stats.h"

namespace {

using namespace sandpile::study;

TEST(StudyStats, StudentTwoSidedMatchesClosedForms) {
  for (const double t : {0.3, 1.0, 2.5, 13.0}) {
    EXPECT_NEAR(studentTwoSided(t, 1), 2 / M_PI * std::atan(t), 1e-12) << t;      // Cauchy
    EXPECT_NEAR(studentTwoSided(t, 2), t / std::sqrt(2 + t * t), 1e-12) << t;     // dof 2
    // dof 3: (2/pi)(atan(t/sqrt3) + sqrt3 t / (3 + t^2))
    EXPECT_NEAR(studentTwoSided(t, 3), 2 / M_PI * (std::atan(t / std::sqrt(3.0)) + std::sqrt(3.0) * t / (3 + t * t)), 1e-12);
    EXPECT_NEAR(studentTwoSided(t, 100000), std::erf(t / std::sqrt(2.0)), 1e-4) << t;
  }
  EXPECT_NEAR(twoErrorFactor(1), std::tan(M_PI / 2 * std::erf(std::sqrt(2.0))), 1e-9);
  const double p = std::erf(std::sqrt(2.0));
  EXPECT_NEAR(twoErrorFactor(2), std::sqrt(2 * p * p / (1 - p * p)), 1e-9);  // t = p sqrt(2 / (1 - p^2))
  EXPECT_NEAR(twoErrorFactor(9), 2.32, 0.01);
  EXPECT_NEAR(twoErrorFactor(100000), 2.0, 1e-3);
  EXPECT_NEAR(twoErrorFactor(1001), twoErrorFactor(1000), 1e-5);  // the two forms meet
  EXPECT_TRUE(std::isinf(twoErrorFactor(0)));
}

TEST(StudyStats, JackknifeAndBootstrapOfAMeanAreItsStandardError) {
  const std::vector<double> v = {1, 4, 2, 8, 5, 7, 3, 6};
  const RunEstimate m = runMean(v);
  double ss = 0;
  for (const double x : v) ss += (x - 4.5) * (x - 4.5);
  EXPECT_DOUBLE_EQ(m.value, 4.5);
  EXPECT_NEAR(m.se, std::sqrt(ss / 7 / 8), 1e-12);
  EXPECT_EQ(m.runs, 8);
  // The delete-one jackknife of a mean is exactly sd / sqrt(n).
  const RunEstimate jk = jackknife(v.size(), 4.5, [&](std::size_t out) { return (36 - v[out]) / 7; });
  EXPECT_NEAR(jk.se, m.se, 1e-12);
  // The bootstrap of a mean: sd sqrt((n - 1) / n) / sqrt(n), to its Monte Carlo error (2000 samples: ~2 %).
  const auto mean = [&](const std::vector<std::size_t>& s) {
    double sum = 0;
    for (const std::size_t i : s) sum += v[i];
    return sum / static_cast<double>(s.size());
  };
  const RunEstimate bs = bootstrap(v.size(), 4.5, mean);
  EXPECT_NEAR(bs.se, m.se * std::sqrt(7.0 / 8), 0.06 * m.se);
  EXPECT_EQ(bootstrap(v.size(), 4.5, mean).se, bs.se);  // fixed seed: the same every time
  EXPECT_NE(bootstrap(v.size(), 4.5, mean, 2000, 30).se, bs.se);
}

TEST(StudyStats, WeightedSlopeMatchesClosedForms) {
  // y = 1 + 2x exactly, equal errors 0.1: slope 2, se 0.1 / sqrt(sum (x - xbar)^2) = 0.1 / sqrt(5).
  const SlopeFit line = fitSlope({0, 1, 2, 3}, {1, 3, 5, 7}, {0.1, 0.1, 0.1, 0.1});
  EXPECT_NEAR(line.slope, 2, 1e-12);
  EXPECT_NEAR(line.slope_se, 0.1 / std::sqrt(5.0), 1e-12);
  EXPECT_NEAR(line.chi2, 0, 1e-12);
  EXPECT_EQ(line.dof, 2);
  // Two groups with their own intercepts and one slope.
  const SlopeFit two = fitSlope({0, 1, 2, 0, 1, 2}, {1, 2, 3, 10, 11, 12}, {1, 1, 1, 1, 1, 1}, {0, 0, 0, 1, 1, 1});
  EXPECT_NEAR(two.slope, 1, 1e-12);
  EXPECT_NEAR(two.slope_se, 1 / std::sqrt(4.0), 1e-12);
  EXPECT_EQ(two.dof, 3);
  // Scatter beyond the errors: residuals +-1 at errors 0.1 (chi2 = 400 over 2 dof) scale the se by sqrt(200).
  const SlopeFit scattered = fitSlope({0, 1, 2, 3}, {1, 2, 1, 2}, {0.1, 0.1, 0.1, 0.1});
  EXPECT_NEAR(scattered.slope_se, scattered.slope_se_points * std::sqrt(scattered.chi2 / 2), 1e-12);
  // The coefficients give the slope as a linear combination of y.
  double b = 0;
  for (std::size_t i = 0; i < 4; ++i) b += scattered.coefficient[i] * std::vector<double>{1, 2, 1, 2}[i];
  EXPECT_NEAR(b, scattered.slope, 1e-12);
}

TEST(StudyStats, ThreeVerdictsAndTheRunsThatWouldDecide) {
  const double k9 = twoErrorFactor(9);
  // Equality: effect 1, half of it 0.5; se 0.1 over 10 runs gives a margin 0.232.
  EXPECT_EQ(judge({true, 0.1, 0.1, 10, 1.0}).kind, VerdictKind::Agrees);
  EXPECT_EQ(judge({true, 0.3, 0.1, 10, 1.0}).kind, VerdictKind::Differs);
  const Verdict wide = judge({true, 0.1, 0.3, 10, 1.0});  // margin 0.70 > 0.5
  EXPECT_EQ(wide.kind, VerdictKind::Untestable);
  // The fewest n with k(n - 1) 0.3 sqrt(10 / n) < 0.5.
  int n = 10;
  while (twoErrorFactor(n - 1) * 0.3 * std::sqrt(10.0 / n) >= 0.5) ++n;
  EXPECT_EQ(wide.needed, n);
  EXPECT_NEAR(wide.margin, k9 * 0.3, 1e-12);
  // A tolerance: |d| up to it counts as zero.
  EXPECT_EQ(judge({true, 0.6, 0.1, 10, 1.0, 0.5}).kind, VerdictKind::Agrees);
  // Direction: significant, excluded, neither.
  EXPECT_EQ(judge({false, 0.5, 0.1, 10, 1.0}).kind, VerdictKind::Agrees);
  EXPECT_EQ(judge({false, 0.1, 0.05, 10, 1.0}).kind, VerdictKind::Differs);  // 0.1 + 0.116 < 0.5
  EXPECT_EQ(judge({false, -0.5, 0.1, 10, 1.0}).kind, VerdictKind::Differs);
  EXPECT_EQ(judge({false, 0.1, 0.01, 10, 1.0}).kind, VerdictKind::Differs);  // significant, but below half the effect
  const Verdict open = judge({false, 0.2, 0.2, 10, 1.0});
  EXPECT_EQ(open.kind, VerdictKind::Untestable);
  n = 10;
  while (twoErrorFactor(n - 1) * 0.2 * std::sqrt(10.0 / n) >= 0.25) ++n;
  EXPECT_EQ(open.needed, n);
  // A fixed part (the paper's own error) that alone exceeds the target: no number of runs.
  EXPECT_TRUE(std::isinf(judge({true, 0.0, 0.3, 10, 1.0, 0, 0.28}).needed));
  // No effect and no error is no agreement; an exact match is no difference.
  EXPECT_EQ(judge({false, 0.0, 0.0, 10, 1.0}).kind, VerdictKind::Differs);
  EXPECT_EQ(judge({true, 0.0, 0.0, 10, 1.0}).kind, VerdictKind::Agrees);
  // Two runs: the margin is 13.97 errors.
  EXPECT_EQ(judge({false, 1.0, 0.1, 2, 1.0}).kind, VerdictKind::Untestable);
  // A row of parts.
  const Verdict a = judge({true, 0.1, 0.1, 10, 1.0}), d = judge({true, 0.3, 0.1, 10, 1.0});
  EXPECT_EQ(judgeAll({a, a}, {"x", "y"}).kind, VerdictKind::Agrees);
  EXPECT_EQ(judgeAll({a, wide}, {"x", "y"}).kind, VerdictKind::Untestable);
  EXPECT_EQ(judgeAll({a, wide}, {"x", "y"}).needed, wide.needed);
  EXPECT_EQ(judgeAll({wide, d}, {"x", "y"}).kind, VerdictKind::Differs);
  EXPECT_NE(judgeAll({wide, d}, {"x", "y"}).text.find("y: "), std::string::npos);
}

// Calibration. Each synthetic set: `runs` series of 256 samples whose spectra are power laws
// (f / f0)^alpha_r, alpha_r = alpha + delta_r with delta_r ~ N(0, 0.3) between runs (random
// Fourier phases and amplitudes, so each periodogram ordinate scatters as the exponential
// law of a Gaussian series). Each set is analysed as a sweep point is: the runs' periodograms
// pooled and fitted (engine's poolSpectra, fitPowerLaw) in 4/256 < f < 64/256; its error from
// the spread of the runs' slopes (the engine's, the report's alpha error) and by the jackknife
// over runs of the pooled fit (study_stats). The interval +-1 se must cover alpha at the rate
// P(|t_{runs-1}| < 1) and +-k se (the report's two calibrated errors) at 0.9545, each within 3
// binomial standard deviations of the rate over `sets` sets (1000 sets: 0.045 and 0.020). The
// regression's own error of the pooled fit (within the runs: it knows nothing of delta_r) must
// miss that rate by more than the tolerance.
struct Coverage {
  double one = 0, two = 0;
  void add(double estimate, double se, double truth, double k) {
    one += std::abs(estimate - truth) < se;
    two += std::abs(estimate - truth) < k * se;
  }
};

TEST(StudyStats, CalibrationReportedErrorsCoverAKnownExponentAtTheirNominalRate) {
  constexpr int kSets = 1000, kRuns = 10, kSamples = 256;
  constexpr double kAlpha = -1.5, kSpread = 0.3;
  std::mt19937_64 rng(2029);
  std::normal_distribution<double> normal(0, 1);
  sandpile::SpectrumConfig sc;
  sc.segment_length = kSamples;
  sandpile::PowerLawFitConfig fc;
  fc.f_lo = 4.0 / kSamples;
  fc.f_hi = 64.0 / kSamples;
  const double f0 = std::sqrt(fc.f_lo * fc.f_hi);
  const double k = twoErrorFactor(kRuns - 1);
  Coverage spread, jack, within;
  std::vector<double> x(kSamples);
  for (int set = 0; set < kSets; ++set) {
    std::vector<sandpile::Spectrum> spectra;
    for (int r = 0; r < kRuns; ++r) {
      const double alpha = kAlpha + kSpread * normal(rng);
      std::fill(x.begin(), x.end(), 0.0);
      for (int m = 1; m <= kSamples / 2; ++m) {
        const double amp = std::pow(static_cast<double>(m) / kSamples / f0, alpha / 2);
        const double a = amp * normal(rng), b = amp * normal(rng);
        // cos and sin of 2 pi m t / N by rotation: no trigonometry in the inner loop.
        const double c1 = std::cos(2 * M_PI * m / kSamples), s1 = std::sin(2 * M_PI * m / kSamples);
        double c = 1, s = 0;
        for (int t = 0; t < kSamples; ++t) {
          x[t] += a * c + b * s;
          const double cn = c * c1 - s * s1;
          s = s * c1 + c * s1;
          c = cn;
        }
      }
      spectra.push_back(sandpile::averagedPeriodogram(x, 1.0, sc));
    }
    const sandpile::PowerLawFit all = sandpile::fitPowerLaw(sandpile::poolSpectra(spectra), fc);
    ASSERT_EQ(all.stderr_method, "segment_spread");
    const RunEstimate jk = jackknife(kRuns, all.value, [&](std::size_t out) {
      std::vector<sandpile::Spectrum> rest;
      for (std::size_t i = 0; i < spectra.size(); ++i)
        if (i != out) rest.push_back(spectra[i]);
      return sandpile::fitPowerLaw(sandpile::poolSpectra(rest), fc).value;
    });
    spread.add(all.value, all.std_error, kAlpha, k);
    jack.add(all.value, jk.se, kAlpha, k);
    within.add(all.value, all.regression_std_error, kAlpha, k);
  }
  const double pOne = studentTwoSided(1.0, kRuns - 1), pTwo = std::erf(std::sqrt(2.0));
  const double tolOne = 3 * std::sqrt(pOne * (1 - pOne) / kSets), tolTwo = 3 * std::sqrt(pTwo * (1 - pTwo) / kSets);
  // The runs' slope spread (the engine's alpha error, which the report shows: the committed
  // results hold no per-run periodograms to jackknife) is conservative, never short: one
  // run's slope scatters more than its share of the pooled fit (0.72 against 0.66 at +-1 se
  // with this seed).
  EXPECT_GT(spread.one / kSets, pOne - tolOne) << "runs' slope spread, +-1 se";
  EXPECT_GT(spread.two / kSets, pTwo - tolTwo) << "runs' slope spread, +-k se";
  EXPECT_NEAR(jack.one / kSets, pOne, tolOne) << "jackknife, +-1 se";
  EXPECT_NEAR(jack.two / kSets, pTwo, tolTwo) << "jackknife, +-k se";
  // The within-run error fails the same check.
  EXPECT_LT(within.one / kSets, pOne - tolOne) << "the regression's own error should undercover";
  EXPECT_LT(within.two / kSets, pTwo - tolTwo) << "the regression's own error should undercover";
  std::printf("coverage over %d sets of %d runs: +-1 se (nominal %.3f +- %.3f): spread %.3f, jackknife %.3f, within %.3f; "
              "+-k se (nominal %.4f +- %.3f): spread %.3f, jackknife %.3f, within %.3f\n",
              kSets, kRuns, pOne, tolOne, spread.one / kSets, jack.one / kSets, within.one / kSets, pTwo, tolTwo,
              spread.two / kSets, jack.two / kSets, within.two / kSets);
}

// The same for a statistic pooled over runs as T_a and the SM tables are (sum over runs of a
// total / sum of a count): durations exponential with a mean that varies between runs by a
// factor 1 + 0.2 N(0, 1) (the runs' piles differ). The jackknife over runs covers the truth,
// the error that treats every duration as independent (within the runs) does not.
TEST(StudyStats, CalibrationPooledRatioJackknifeCoversWhereTheWithinRunErrorDoesNot) {
  constexpr int kSets = 1000, kRuns = 10, kPerRun = 40;
  std::mt19937_64 rng(29);
  std::normal_distribution<double> normal(0, 1);
  std::exponential_distribution<double> expo(1.0);
  const double truth = 5.0;  // E[5 (1 + 0.2 N(0, 1))]
  const double k = twoErrorFactor(kRuns - 1);
  Coverage jack, within;
  for (int set = 0; set < kSets; ++set) {
    std::vector<double> totals(kRuns), counts(kRuns, kPerRun);
    double sum2 = 0;
    for (int r = 0; r < kRuns; ++r) {
      const double mean = 5.0 * (1 + 0.2 * normal(rng));  // > 0 but for 1 in 3.5e6
      for (int i = 0; i < kPerRun; ++i) {
        const double d = mean * expo(rng);
        totals[r] += d, sum2 += d * d;
      }
    }
    double T = 0, N = 0;
    for (int r = 0; r < kRuns; ++r) T += totals[r], N += counts[r];
    const RunEstimate jk = jackknife(kRuns, T / N, [&](std::size_t out) { return (T - totals[out]) / (N - counts[out]); });
    const double naive = std::sqrt((sum2 / N - (T / N) * (T / N)) / (N - 1));
    jack.add(T / N, jk.se, truth, k);
    within.add(T / N, naive, truth, k);
  }
  const double pOne = studentTwoSided(1.0, kRuns - 1), pTwo = std::erf(std::sqrt(2.0));
  const double tolOne = 3 * std::sqrt(pOne * (1 - pOne) / kSets), tolTwo = 3 * std::sqrt(pTwo * (1 - pTwo) / kSets);
  EXPECT_NEAR(jack.one / kSets, pOne, tolOne);
  EXPECT_NEAR(jack.two / kSets, pTwo, tolTwo);
  EXPECT_LT(within.one / kSets, pOne - tolOne);
  EXPECT_LT(within.two / kSets, pTwo - tolTwo);
  std::printf("pooled ratio over %d sets of %d runs: +-1 se (nominal %.3f): jackknife %.3f, within %.3f; +-k se (nominal "
              "%.4f): jackknife %.3f, within %.3f\n",
              kSets, kRuns, pOne, jack.one / kSets, within.one / kSets, pTwo, jack.two / kSets, within.two / kSets);
}

}  // namespace
