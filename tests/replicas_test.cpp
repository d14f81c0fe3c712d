// Pooling replicas (replicas.h): the pooled spectrum of several series equals the
// periodogram of their concatenation (bit for bit when each series is a whole number of
// segments), and so does alpha with its error; T_a pools the runs, its error
// taken between replicas; f(w) is the replica mean.
#include "sandpile/replicas.h"
#include "sandpile/rng.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace sandpile {
namespace {

using test::randomWalk;

// x_top a random walk; k_l pulses of `width` samples every 20 samples, k_l and k_r random
// below k_a = 0.05 elsewhere (so K flips at random); N_l, N_r
// alternating around their means with amplitudes a_l, a_r.
Series replicaSeries(std::size_t n, std::uint64_t seed, int width, double a_l, double a_r) {
  Series s;
  s.addColumn("t", "sqrt(d/g)");
  s.addColumn("x_top", "d");
  s.addColumn("k_l", "m g d");
  s.addColumn("k_r", "m g d");
  s.addColumn("N_l", "1");
  s.addColumn("N_r", "1");
  const std::vector<double> walk = randomWalk(n, seed);
  Rng rng(seed + 1000);
  for (std::size_t i = 0; i < n; ++i) {
    s.columns()[0].values.push_back(static_cast<double>(i) * 0.1);
    s.columns()[1].values.push_back(walk[i]);
    const double quiet_l = 0.04 * rng.uniform(), quiet_r = 0.04 * rng.uniform();
    s.columns()[2].values.push_back(i % 20 >= 5 && i % 20 < 5u + width ? 1.0 : quiet_l);
    s.columns()[3].values.push_back(quiet_r);
    s.columns()[4].values.push_back(100 + (i % 2 ? a_l : -a_l));
    s.columns()[5].values.push_back(100 + (i % 2 ? a_r : -a_r));
  }
  return s;
}

JobConfig replicaConfig() {
  JobConfig c;
  c.scene.feed.interval = 2.0;
  c.analysis.spectrum.segment_length = 100.0;  // 1000 samples of 0.1
  c.analysis.fit.f_lo = 0.02;
  c.analysis.fit.f_hi = 1.0;
  return c;
}

TEST(Replicas, PooledSpectrumIsThatOfTheConcatenatedSegments) {
  const SpectrumConfig sc{100.0, Detrend::Mean, Window::None};
  const std::vector<double> a = randomWalk(3000, 1), b = randomWalk(2000, 2);
  std::vector<double> joined = a;
  joined.insert(joined.end(), b.begin(), b.end());
  const std::vector<Spectrum> parts{averagedPeriodogram(a, 0.1, sc), averagedPeriodogram(b, 0.1, sc)};
  const Spectrum pooled = poolSpectra(parts);
  const Spectrum whole = averagedPeriodogram(joined, 0.1, sc);
  EXPECT_EQ(pooled.segments, 5);
  EXPECT_EQ(pooled.f, whole.f);
  EXPECT_EQ(pooled.segment_S, whole.segment_S);
  EXPECT_EQ(pooled.S, whole.S);  // same sums in the same order: identical bits
  EXPECT_EQ(pooled.S_stderr, whole.S_stderr);

  const PowerLawFitConfig fc{0.02, 1.0};
  const PowerLawFit fp = fitPowerLaw(pooled, fc), fw = fitPowerLaw(whole, fc);
  EXPECT_EQ(fp.value, fw.value);
  EXPECT_EQ(fp.std_error, fw.std_error);
  EXPECT_EQ(fp.segments_fitted, 5);
  EXPECT_NEAR(fp.value, -2.0, 0.25);  // a random walk
}

TEST(Replicas, SpectraOfOtherSegmentLengthsAreNotPooled) {
  const std::vector<double> a = randomWalk(2000, 1);
  const std::vector<Spectrum> parts{averagedPeriodogram(a, 0.1, {100.0}),
                                    averagedPeriodogram(a, 0.1, {50.0})};
  EXPECT_THROW(poolSpectra(parts), std::invalid_argument);
  EXPECT_THROW(poolSpectra(std::span<const Spectrum>()), std::invalid_argument);
}

TEST(Replicas, ReplicaMeanAndStandardError) {
  const std::vector<double> v{1.0, 2.0, 3.0, 6.0, NAN};
  const ReplicaMean m = replicaMean(v);
  EXPECT_EQ(m.count, 4);
  EXPECT_DOUBLE_EQ(m.mean, 3.0);
  // sample variance (4 + 1 + 0 + 9) / 3 = 14/3; stderr sqrt(14/3 / 4)
  EXPECT_NEAR(m.std_error, std::sqrt(14.0 / 12.0), 1e-14);
  EXPECT_EQ(replicaMean(std::vector<double>{5.0}).count, 1);
  EXPECT_TRUE(std::isnan(replicaMean(std::vector<double>{5.0}).std_error));
  EXPECT_TRUE(std::isnan(replicaMean(std::vector<double>{}).mean));
}

TEST(Replicas, AggregatePoolsSpectraRunsAndSizes) {
  const JobConfig c = replicaConfig();
  const std::vector<JobAnalysis> analyses{analyseSeries(replicaSeries(3000, 11, 2, 1.0, 3.0), c),
                                          analyseSeries(replicaSeries(2000, 12, 4, 2.0, 4.0), c)};
  const ReplicaAggregate r = aggregateReplicas(analyses, c.analysis, c.scene.feed.interval);
  EXPECT_EQ(r.replicas, 2);
  EXPECT_TRUE(r.messages.empty()) << r.messages.front();

  // alpha: exactly the fit of the two replicas' x_top segments together.
  std::vector<double> joined = randomWalk(3000, 11);
  const std::vector<double> b = randomWalk(2000, 12);
  joined.insert(joined.end(), b.begin(), b.end());
  const PowerLawFit whole = fitPowerLaw(averagedPeriodogram(joined, 0.1, c.analysis.spectrum), c.analysis.fit);
  ASSERT_TRUE(r.alpha);
  EXPECT_EQ(r.alpha->value, whole.value);
  EXPECT_EQ(r.alpha->std_error, whole.std_error);
  EXPECT_EQ(r.x_top_spectrum->segments, 5);
  ASSERT_TRUE(r.alpha_K);

  // T_a: runs of 2 samples (0.2) in the first replica, of 4 (0.4) in the second; the pooled
  // mean weighs each run once.
  ASSERT_TRUE(r.T_a && analyses[0].T_a && analyses[1].T_a);
  const int n0 = analyses[0].T_a->count, n1 = analyses[1].T_a->count;
  EXPECT_EQ(r.T_a->count, n0 + n1);
  EXPECT_NEAR(r.T_a->value, (n0 * 0.2 + n1 * 0.4) / (n0 + n1), 1e-12);
  EXPECT_GT(r.T_a->std_error, 0.0);
  const std::vector<const AvalancheLifetime*> both = {&*analyses[0].T_a, &*analyses[1].T_a};
  EXPECT_EQ(r.T_a->std_error, pooledLifetimeStdError(both, r.T_a->value));

  // f(w): replica means of (std_l + std_r) / 2 = 2 and 3.
  ASSERT_TRUE(r.f_w);
  EXPECT_EQ(r.f_w->count, 2);
  EXPECT_NEAR(r.f_w->mean, 2.5, 1e-9);
  EXPECT_NEAR(r.f_w->std_error, 0.5, 1e-9);
  ASSERT_TRUE(r.time_scales);
  EXPECT_NEAR(r.time_scales->T_s, 2.0 * 2.5, 1e-9);
  EXPECT_NEAR(r.time_scales->ratio, 5.0 / r.T_a->value, 1e-9);
}

// The pooled T_a's error treats the replicas, not the runs, as independent: closed form on two
// small replicas, zero for identical replicas (every run-by-run error is not), and on replicas
// whose mean duration varies from seed to seed (as at (20, 20, 80): seed sd 1.0 against a
// run-by-run error of 0.08) it matches the spread of the pooled mean over 400 repetitions
// within 15 %, where the run-by-run error is less than half of it.
TEST(Replicas, PooledLifetimeErrorIsBetweenReplicas) {
  AvalancheLifetime a, b;
  a.durations = {1.0, 1.0, 1.0};
  b.durations = {3.0};
  const std::vector<const AvalancheLifetime*> two = {&a, &b};
  // R = 6 / 4 = 1.5; sqrt(2 ((3 - 4.5)^2 + (3 - 1.5)^2)) / 4 = 0.75
  EXPECT_NEAR(pooledLifetimeStdError(two, 1.5), 0.75, 1e-15);
  EXPECT_TRUE(std::isnan(pooledLifetimeStdError(std::span(two).first(1), 1.0)));
  AvalancheLifetime none;  // a replica without a run: with only one other, no spread to measure
  const std::vector<const AvalancheLifetime*> oneWithRuns = {&a, &none};
  EXPECT_TRUE(std::isnan(pooledLifetimeStdError(oneWithRuns, 1.0)));
  const std::vector<const AvalancheLifetime*> three = {&a, &b, &none};  // k = 2 replicas with runs
  EXPECT_NEAR(pooledLifetimeStdError(three, 1.5), 0.75, 1e-15);

  AvalancheLifetime c;
  c.durations = {0.5, 2.0, 7.5};
  const std::vector<const AvalancheLifetime*> same = {&c, &c, &c};
  EXPECT_NEAR(pooledLifetimeStdError(same, 10.0 / 3.0), 0.0, 1e-12);

  Rng rng(2026);
  const int repetitions = 400, k = 10, runs = 50;
  std::vector<double> means;
  double clustered = 0.0, byRun = 0.0;
  for (int rep = 0; rep < repetitions; ++rep) {
    std::vector<AvalancheLifetime> replicas(k);
    std::vector<const AvalancheLifetime*> ptrs;
    AvalancheLifetime all;
    for (AvalancheLifetime& r : replicas) {
      const double mu = 1.0 + 6.0 * rng.uniform();  // the seed's own mean duration
      for (int i = 0; i < runs; ++i) r.durations.push_back(-mu * std::log(1.0 - rng.uniform()));
      all.durations.insert(all.durations.end(), r.durations.begin(), r.durations.end());
      ptrs.push_back(&r);
    }
    summariseDurations(all);
    means.push_back(all.value);
    clustered += std::pow(pooledLifetimeStdError(ptrs, all.value), 2);
    byRun += all.std_error * all.std_error;
  }
  double m = 0.0, ss = 0.0;
  for (double v : means) m += v / repetitions;
  for (double v : means) ss += (v - m) * (v - m);
  const double spread = std::sqrt(ss / (repetitions - 1));
  EXPECT_NEAR(std::sqrt(clustered / repetitions) / spread, 1.0, 0.15);
  EXPECT_LT(std::sqrt(byRun / repetitions) / spread, 0.5);
}

TEST(Replicas, NoReplicasGiveNothingButAMessage) {
  const JobConfig c = replicaConfig();
  const ReplicaAggregate r = aggregateReplicas({}, c.analysis, 2.0);
  EXPECT_EQ(r.replicas, 0);
  EXPECT_FALSE(r.alpha);
  EXPECT_FALSE(r.messages.empty());
}

}  // namespace
}  // namespace sandpile
