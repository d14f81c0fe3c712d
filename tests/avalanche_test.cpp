// Avalanche statistics (avalanche.h) on constructed series whose answers are known exactly:
// K and K', modes of hand-made K' sequences (and a brute-force window on random ones), T_a
// on pulse trains, its de-flickered variant, f(w) and the time scales.
#include "sandpile/avalanche.h"
#include "sandpile/rng.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace sandpile {
namespace {

// The engine's portable generator (rng.h): the same numbers on every platform.
using SplitMix = sandpile::Rng;

using test::expectInvalid;

std::vector<std::int8_t> blocks(std::initializer_list<std::pair<int, int>> runs) {
  std::vector<std::int8_t> v;
  for (auto [value, length] : runs) v.insert(v.end(), length, static_cast<std::int8_t>(value));
  return v;
}

// Appends `length` samples of `value` to a series.
void append(std::vector<double>& x, double value, int length) { x.insert(x.end(), length, value); }

TEST(ModeSign, KAndKPrime) {
  const std::vector<double> k_l = {0.1, 0.3, 0.2, 1e-12, 3e-8, 0.0, 0.0};
  const std::vector<double> k_r = {0.3, 0.1, 0.2, 2e-12, 1e-8, 2e-8, 1e-8};
  // K with k_eq = 0 is eq. K literally; with 1e-8 a tie (1e-12, exactly 1e-8) is eq. K's
  // "otherwise", -1, as k_l = k_r is.
  EXPECT_EQ(modeSignK(k_l, k_r, 0.0), (std::vector<std::int8_t>{1, -1, -1, 1, -1, 1, 1}));
  EXPECT_EQ(modeSignK(k_l, k_r, 1e-8), (std::vector<std::int8_t>{1, -1, -1, -1, -1, 1, -1}));
  // A pile at rest: awake, round-off energies (1e-25 .. 1e-23 m g d); asleep, exact zeros.
  // Both are a tie at the default tolerance, so K is -1 in both, not the sign of round-off.
  const std::vector<double> restL = {1e-25, 4e-24, 0.0}, restR = {3e-24, 1e-25, 0.0};
  EXPECT_EQ(modeSignK(restL, restR, AvalancheConfig{}.k_eq), (std::vector<std::int8_t>{-1, -1, -1}));
  EXPECT_EQ(modeSignKPrime(restL, restR, AvalancheConfig{}.k_eq), (std::vector<std::int8_t>{0, 0, 0}));
  // k_eq = 1e-8: differences 2e-8 and -2e-8 count, 1e-12 and exactly 1e-8 do not.
  EXPECT_EQ(modeSignKPrime(k_l, k_r, 1e-8), (std::vector<std::int8_t>{1, -1, 0, 0, -1, 1, 0}));
  EXPECT_EQ(modeSignKPrime(k_l, k_r, 0.0), (std::vector<std::int8_t>{1, -1, 0, 1, -1, 1, 1}));
  EXPECT_EQ(asSeries(std::vector<std::int8_t>{1, -1, 0}), (std::vector<double>{1.0, -1.0, 0.0}));
  EXPECT_DOUBLE_EQ(AvalancheConfig{}.k_eq, 1e-8);
}

TEST(ClassifyModes, HandWorkedSequence) {
  // dt = 1, Δt = 10: h = 5, 11-sample windows; gamma = 0.8 needs 9 of 11 (8.8) inside.
  // K' = +1 on 0..39, -1 on 40..79, 0 on 80..119. Right while the window holds >= 9 samples
  // of +1 (i <= 36, truncated windows at the start are all +1), left for 43 <= i <= 76,
  // competitive on 37..42 and 77..119.
  const auto kp = blocks({{1, 40}, {-1, 40}, {0, 40}});
  AvalancheConfig cfg;
  cfg.mode_window = 10.0;
  const ModeStats m = classifyModes(kp, 1.0, cfg);
  ASSERT_EQ(m.mode.size(), 120u);
  EXPECT_EQ(m.window_samples, 11u);
  for (int i = 0; i < 120; ++i) {
    const int expected = i <= 36 ? 1 : (i >= 43 && i <= 76 ? -1 : 0);
    EXPECT_EQ(m.mode[i], expected) << "sample " << i;
  }
  EXPECT_DOUBLE_EQ(m.fraction_right, 37.0 / 120);
  EXPECT_DOUBLE_EQ(m.fraction_left, 34.0 / 120);
  EXPECT_DOUBLE_EQ(m.fraction_competitive, 49.0 / 120);
  EXPECT_EQ(m.right.count, 0);  // its one run starts at the first sample: censored
  EXPECT_EQ(m.right.censored, 1);
  EXPECT_TRUE(std::isnan(m.right.mean));
  EXPECT_EQ(m.left.durations, (std::vector<double>{34.0}));
  EXPECT_DOUBLE_EQ(m.left.mean, 34.0);
  EXPECT_EQ(m.competitive.durations, (std::vector<double>{6.0}));  // 77..119 ends the series
  EXPECT_EQ(m.competitive.censored, 1);

  // The same K' at dt = 0.5 with Δt = 5 gives the same modes, durations halved.
  cfg.mode_window = 5.0;
  const ModeStats half = classifyModes(kp, 0.5, cfg);
  EXPECT_EQ(half.mode, m.mode);
  EXPECT_EQ(half.left.durations, (std::vector<double>{17.0}));
}

TEST(ClassifyModes, TruncatedWindowsAtTheEnds) {
  // Δt = 10 at dt = 1 (h = 5). At sample 0 the window is samples 0..5: three +1 of six is
  // 0.5 <= 0.8, competitive; at sample 2 it is 0..7: three of eight, competitive.
  const auto kp = blocks({{1, 3}, {-1, 30}});
  AvalancheConfig cfg;
  cfg.mode_window = 10.0;
  const ModeStats m = classifyModes(kp, 1.0, cfg);
  EXPECT_EQ(m.mode[0], 0);
  EXPECT_EQ(m.mode[2], 0);
  EXPECT_EQ(m.mode.back(), -1);  // window 27..32 all -1
  // All +1 with a window longer than the series: all right, one censored run.
  const ModeStats all = classifyModes(blocks({{1, 10}}), 1.0, AvalancheConfig{});
  EXPECT_DOUBLE_EQ(all.fraction_right, 1.0);
  EXPECT_EQ(all.right.count, 0);
  EXPECT_EQ(all.right.censored, 1);
  EXPECT_TRUE(classifyModes(std::vector<std::int8_t>{}, 1.0, AvalancheConfig{}).mode.empty());
}

TEST(ClassifyModes, MatchesABruteForceWindow) {
  SplitMix rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<std::int8_t> kp;
    while (kp.size() < 600) kp.insert(kp.end(), 1 + rng.next() % 40, static_cast<std::int8_t>(int(rng.next() % 3) - 1));
    AvalancheConfig cfg;
    cfg.gamma = 0.5 + 0.45 * (rng.next() % 100) / 100.0;
    const double dt = 0.25;
    cfg.mode_window = dt * (1 + rng.next() % 80);
    const ModeStats m = classifyModes(kp, dt, cfg);
    const long n = static_cast<long>(kp.size()), h = std::lround(cfg.mode_window / (2 * dt));
    ASSERT_EQ(m.window_samples, static_cast<std::size_t>(2 * h + 1));
    for (long i = 0; i < n; ++i) {
      int plus = 0, minus = 0, count = 0;
      for (long j = std::max(0L, i - h); j <= std::min(n - 1, i + h); ++j, ++count) {
        plus += kp[j] == 1;
        minus += kp[j] == -1;
      }
      const int expected = plus > cfg.gamma * count ? 1 : (minus > cfg.gamma * count ? -1 : 0);
      ASSERT_EQ(m.mode[i], expected) << "trial " << trial << " sample " << i;
    }
    // Durations and fractions add up to the series.
    double total = 0.0;
    for (const ModeDurations* d : {&m.left, &m.right, &m.competitive})
      for (double v : d->durations) total += v;
    EXPECT_LE(total, n * dt);
    EXPECT_NEAR(m.fraction_left + m.fraction_right + m.fraction_competitive, 1.0, 1e-12);
  }
}

TEST(AvalancheLifetime, ExactOnAPulseTrain) {
  // dt = 0.25 (exact in binary). Pulses of 12, 20 and 28 samples (3, 5, 7 time units) on
  // k_l, one of 8 samples on k_r, a pulse cut by each end, and a sample exactly at k_a that
  // is not "above".
  const double dt = 0.25;
  std::vector<double> k_l, k_r;
  append(k_l, 0.2, 10);  // cut by the start
  append(k_l, 0.0, 30);
  append(k_l, 0.1, 12);
  append(k_l, 0.0, 30);
  append(k_l, 0.06, 20);
  append(k_l, 0.05, 5);  // == k_a: not above, ends the run
  append(k_l, 0.0, 25);
  append(k_l, 0.3, 28);
  append(k_l, 0.0, 60);
  append(k_l, 0.1, 7);  // cut by the end
  k_r.assign(k_l.size(), 0.01);
  for (int i = 0; i < 8; ++i) k_r[180 + i] = 0.07;  // inside the zeros after the 28-pulse
  ASSERT_EQ(k_l[179], 0.0);
  ASSERT_EQ(k_l[188], 0.0);
  const AvalancheLifetime t = avalancheLifetime(k_l, k_r, dt, AvalancheConfig{});
  EXPECT_EQ(t.durations, (std::vector<double>{3.0, 5.0, 7.0, 2.0}));
  EXPECT_EQ(t.count, 4);
  EXPECT_EQ(t.censored, 2);
  EXPECT_DOUBLE_EQ(t.value, 17.0 / 4);
  // Sample standard deviation of {3, 5, 7, 2}: sqrt(14.75 / 3); standard error / sqrt(4).
  EXPECT_NEAR(t.std_error, std::sqrt(14.75 / 3.0) / 2.0, 1e-15);
  EXPECT_EQ(t.definition.rfind("paper: runs of max(k_l, k_r) > k_a = 0.05", 0), 0u) << t.definition;
  EXPECT_DOUBLE_EQ(t.k_a, 0.05);
}

TEST(AvalancheLifetime, SidesOverlapIntoOneRunUnlessCountedSeparately) {
  std::vector<double> k_l(200, 0.0), k_r(200, 0.0);
  for (int i = 100; i < 110; ++i) k_l[i] = 0.2;
  for (int i = 105; i < 120; ++i) k_r[i] = 0.2;
  AvalancheConfig cfg;
  EXPECT_EQ(avalancheLifetime(k_l, k_r, 1.0, cfg).durations, (std::vector<double>{20.0}));
  cfg.sides = LifetimeSides::EachSide;
  const AvalancheLifetime each = avalancheLifetime(k_l, k_r, 1.0, cfg);
  EXPECT_EQ(each.durations, (std::vector<double>{10.0, 15.0}));
  EXPECT_DOUBLE_EQ(each.value, 12.5);
}

TEST(AvalancheLifetime, NoRunsGiveNaN) {
  const std::vector<double> quiet(50, 0.01);
  const AvalancheLifetime t = avalancheLifetime(quiet, quiet, 1.0, AvalancheConfig{});
  EXPECT_EQ(t.count, 0);
  EXPECT_TRUE(std::isnan(t.value));
  EXPECT_TRUE(std::isnan(t.std_error));
  std::vector<double> one(50, 0.0);
  for (int i = 10; i < 15; ++i) one[i] = 1.0;
  const AvalancheLifetime single = avalancheLifetime(one, quiet, 1.0, AvalancheConfig{});
  EXPECT_DOUBLE_EQ(single.value, 5.0);
  EXPECT_TRUE(std::isnan(single.std_error));
}

TEST(AvalancheLifetime, DeflickeredMergesShortGapsAndHonoursHysteresis) {
  const double dt = 0.25;
  // Two 20-sample pulses separated by a dip of `gap` samples at level `dip`.
  auto flicker = [&](int gap, double dip) {
    std::vector<double> k;
    append(k, 0.0, 10);
    append(k, 0.1, 20);
    append(k, dip, gap);
    append(k, 0.1, 20);
    append(k, 0.0, 10);
    return k;
  };
  const std::vector<double> zero(100, 0.0);
  AvalancheConfig cfg;  // merge_gap = 1, hysteresis off
  {
    const auto k = flicker(2, 0.01);  // gap 0.5 < 1: merged, 42 samples
    const std::span<const double> kr(zero.data(), k.size());
    EXPECT_EQ(avalancheLifetime(k, kr, dt, cfg).durations, (std::vector<double>{5.0, 5.0}));
    const AvalancheLifetime d = avalancheLifetimeDeflickered(k, kr, dt, cfg);
    EXPECT_EQ(d.durations, (std::vector<double>{10.5}));
    EXPECT_EQ(d.definition.rfind("de-flickered:", 0), 0u) << d.definition;
    EXPECT_DOUBLE_EQ(d.merge_gap, 1.0);
  }
  {
    const auto k = flicker(4, 0.01);  // gap 1.0 is not shorter than merge_gap: kept apart
    const std::span<const double> kr(zero.data(), k.size());
    EXPECT_EQ(avalancheLifetimeDeflickered(k, kr, dt, cfg).durations, (std::vector<double>{5.0, 5.0}));
  }
  AvalancheConfig hyst;
  hyst.merge_gap = 0.0;
  hyst.hysteresis_factor = 0.5;  // k_a_low = 0.025
  {
    const auto k = flicker(8, 0.03);  // the dip stays above k_a_low: one run of 48 samples
    const std::span<const double> kr(zero.data(), k.size());
    const AvalancheLifetime d = avalancheLifetimeDeflickered(k, kr, dt, hyst);
    EXPECT_EQ(d.durations, (std::vector<double>{12.0}));
    EXPECT_DOUBLE_EQ(d.k_a_low, 0.025);
    EXPECT_EQ(avalancheLifetime(k, kr, dt, hyst).durations, (std::vector<double>{5.0, 5.0}));
  }
  {
    const auto k = flicker(8, 0.025);  // not above k_a_low: ends; 0.025 < k_a: no restart
    const std::span<const double> kr(zero.data(), k.size());
    EXPECT_EQ(avalancheLifetimeDeflickered(k, kr, dt, hyst).durations, (std::vector<double>{5.0, 5.0}));
  }
  {
    // Neither merging nor hysteresis: identical to the paper's definition.
    SplitMix rng(7);
    std::vector<double> kl(3000), kr(3000);
    for (std::size_t i = 0; i < kl.size(); ++i) {
      kl[i] = 0.1 * (rng.next() % 1000) / 1000.0;
      kr[i] = 0.1 * (rng.next() % 1000) / 1000.0;
    }
    AvalancheConfig off;
    off.merge_gap = 0.0;
    EXPECT_EQ(avalancheLifetimeDeflickered(kl, kr, 0.1, off).durations,
              avalancheLifetime(kl, kr, 0.1, off).durations);
  }
}

TEST(SizeFluctuation, KnownStandardDeviations) {
  // {2, 4, 4, 4, 5, 5, 7, 9}: mean 5, population standard deviation 2.
  const std::vector<double> n_l = {2, 4, 4, 4, 5, 5, 7, 9};
  const std::vector<double> n_r = {10, 16, 10, 16, 10, 16, 10, 16};  // mean 13, std 3
  const SizeFluctuation s = sizeFluctuation(n_l, n_r);
  EXPECT_DOUBLE_EQ(s.std_left, 2.0);
  EXPECT_DOUBLE_EQ(s.std_right, 3.0);
  EXPECT_DOUBLE_EQ(s.mean_std, 2.5);
  EXPECT_DOUBLE_EQ(s.mean_left, 5.0);
  EXPECT_DOUBLE_EQ(s.mean_right, 13.0);
  EXPECT_EQ(s.samples, 8u);
}

// f(w) of shorter series, against closed forms: L consecutive integers have the population
// standard deviation sqrt((L^2 - 1) / 12) wherever they start, and a step between two levels
// is seen only by the windows that hold it.
TEST(SizeFluctuation, WindowsOfARampAndOfAStep) {
  std::vector<double> n_l(1003), n_r(1003);
  for (std::size_t i = 0; i < n_l.size(); ++i) n_l[i] = static_cast<double>(i), n_r[i] = 2.0 * static_cast<double>(i);
  const auto ramp = [](double L) { return 1.5 * std::sqrt((L * L - 1.0) / 12.0); };  // (1 + 2) / 2 of the std
  WindowedSizeFluctuation w = windowedSizeFluctuation(n_l, n_r, 100);
  EXPECT_EQ(w.window, 100u);
  EXPECT_EQ(w.windows, 10u);  // the last 3 samples left out
  EXPECT_NEAR(w.mean, ramp(100), 1e-9);
  EXPECT_NEAR(w.sd, 0.0, 1e-9);
  w = windowedSizeFluctuation(n_l, n_r, n_l.size());
  EXPECT_EQ(w.windows, 1u);
  EXPECT_NEAR(w.mean, ramp(1003), 1e-9);
  EXPECT_DOUBLE_EQ(w.mean, sizeFluctuation(n_l, n_r).mean_std);
  EXPECT_EQ(w.sd, 0.0);

  // 50 samples at 0, then 50 at 10, on both sides.
  std::vector<double> step(100, 0.0);
  std::fill(step.begin() + 50, step.end(), 10.0);
  EXPECT_EQ(windowedSizeFluctuation(step, step, 50).mean, 0.0);  // each window on one level
  EXPECT_EQ(windowedSizeFluctuation(step, step, 25).windows, 4u);
  EXPECT_DOUBLE_EQ(windowedSizeFluctuation(step, step, 100).mean, 5.0);
  // Windows of 30: only the second (20 at 0, 10 at 10) holds the step, std 10 sqrt(2) / 3.
  const double a = 10.0 * std::sqrt(2.0) / 3.0;
  w = windowedSizeFluctuation(step, step, 30);
  EXPECT_EQ(w.windows, 3u);
  EXPECT_NEAR(w.mean, a / 3.0, 1e-12);
  EXPECT_NEAR(w.sd, a / std::sqrt(3.0), 1e-12);  // of {0, a, 0}

  expectInvalid([&] { windowedSizeFluctuation(step, step, 1); }, {"window of 1 samples", "2 to the series' 100"});
  expectInvalid([&] { windowedSizeFluctuation(step, step, 101); }, {"window of 101"});
  expectInvalid([&] { windowedSizeFluctuation(step, n_l, 10); }, {"N_l", "N_r"});
}

TEST(AvalancheTimeScales, PaperRelations) {
  // T = 80, T_a = 5, f(w) = 4: T_s = 320, T* = 1.25, T_s / T_a = 64 = T / T*.
  const AvalancheTimeScales t = avalancheTimeScales(80.0, 5.0, 4.0);
  EXPECT_DOUBLE_EQ(t.T_s, 320.0);
  EXPECT_DOUBLE_EQ(t.T_star, 1.25);
  EXPECT_DOUBLE_EQ(t.ratio, 64.0);
  EXPECT_DOUBLE_EQ(t.ratio, 80.0 / t.T_star);
}

TEST(Avalanche, InvalidInputsNameTheParameter) {
  const std::vector<double> a(10, 0.0), b(9, 0.0);
  expectInvalid([&] { modeSignK(a, b, 1e-8); }, {"k_l has 10", "k_r has 9"});
  expectInvalid([&] { modeSignKPrime(a, a, -1.0); }, {"k_eq = -1"});
  expectInvalid([&] { avalancheLifetime(a, b, 1.0, AvalancheConfig{}); }, {"k_l", "k_r"});
  expectInvalid([&] { avalancheLifetime(a, a, 0.0, AvalancheConfig{}); }, {"dt_s = 0"});
  AvalancheConfig cfg;
  cfg.k_a = -0.1;
  expectInvalid([&] { avalancheLifetime(a, a, 1.0, cfg); }, {"k_a = -0.1"});
  cfg = AvalancheConfig{};
  cfg.hysteresis_factor = 1.5;
  expectInvalid([&] { avalancheLifetimeDeflickered(a, a, 1.0, cfg); }, {"hysteresis_factor = 1.5"});
  cfg = AvalancheConfig{};
  cfg.merge_gap = -1.0;
  expectInvalid([&] { avalancheLifetimeDeflickered(a, a, 1.0, cfg); }, {"merge_gap = -1"});
  cfg = AvalancheConfig{};
  cfg.gamma = 1.0;
  const std::vector<std::int8_t> kp(10, 0);
  expectInvalid([&] { classifyModes(kp, 1.0, cfg); }, {"gamma = 1"});
  cfg.gamma = 0.4;
  expectInvalid([&] { classifyModes(kp, 1.0, cfg); }, {"gamma = 0.4"});
  cfg = AvalancheConfig{};
  cfg.mode_window = 0.0;
  expectInvalid([&] { classifyModes(kp, 1.0, cfg); }, {"mode_window = 0"});
  const std::vector<std::int8_t> bad = {0, 2};
  expectInvalid([&] { classifyModes(bad, 1.0, AvalancheConfig{}); }, {"k_prime[1] = 2"});
  auto nan = a;
  nan[3] = std::nan("");
  expectInvalid([&] { avalancheLifetime(nan, a, 1.0, AvalancheConfig{}); }, {"k_l[3]"});
  expectInvalid([&] { sizeFluctuation(std::vector<double>{1.0}, std::vector<double>{1.0}); }, {"at least 2"});
  expectInvalid([&] { avalancheTimeScales(80.0, 0.0, 4.0); }, {"lifetime = 0"});
  expectInvalid([&] { avalancheTimeScales(-1.0, 5.0, 4.0); }, {"feed_interval = -1"});
  expectInvalid([&] { avalancheTimeScales(80.0, 5.0, 0.0); }, {"size_fluctuation = 0"});
}

}  // namespace
}  // namespace sandpile
