// The mode-memory experiment (paper §4.3, Tables SM1 and SM2; docs/analysis.md "Mode memory"):
// the tables from a hand-made cycle list in closed form, the cycles read from a synthetic
// series with the windows' exact placement, and the engine's feed pauses on a small scene:
// no drop while paused, the end at k_l, k_r <= k*, the stop times from the seed, checkpoint and
// resume inside a pause, the spec's refusals, and nothing changed when the pauses are off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "analysis_output.h"
#include "engine_checks.h"
#include "jobspec.h"
#include "sandpile/analysis.h"
#include "sandpile/avalanche.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

ModeMemoryCycle cycle(std::int8_t before, std::int8_t after,
                      ModeMemoryStatus status = ModeMemoryStatus::Counted) {
  ModeMemoryCycle c;
  c.before_known = c.after_known = true;
  c.before = before;
  c.after = after;
  c.status = status;
  return c;
}

double binomialError(double count, double total) {
  const double p = count / total;
  return std::sqrt(p * (1 - p) / total);
}

// A small fed scene with pauses as a valid API payload: w = 8, T = 0.5, Δt = 4 T = 2, feeding
// times of 4 to 8 T, k* = 1e-3 (a small pile comes to rest at it in a few time units); `pauses`
// overrides fields of scene.feed.pauses.
nlohmann::json pausedSpec(const nlohmann::json& pauses = nlohmann::json::object(), std::uint64_t seed = 5,
                          double duration = 30) {
  nlohmann::json spec = nlohmann::json::parse(R"({
      "scene": {"table_width": 8, "pile": {"settle_time": 2},
                "feed": {"interval": 0.5, "pauses": {"enabled": true, "cycles": 3, "k_star": 1e-3,
                                                     "feed_time_min": 4, "feed_time_max": 8, "max_pause": 40}}},
      "run": {"transient": 1, "sample_interval": 0.05},
      "analysis": {"spectrum": {"segment_length": 10}, "fit": {"f_lo": 0.2, "f_hi": 5},
                   "avalanche": {"mode_window_T": 4}}})");
  spec["run"]["seed"] = seed;
  spec["run"]["duration"] = duration;
  if (pauses.is_object()) spec["scene"]["feed"]["pauses"].update(pauses);
  return spec;
}

JobConfig parsed(const nlohmann::json& spec) {
  const SpecResult r = jobSpecFromJson(spec);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + " = " + r.errors[0].value + ": " + r.errors[0].allowed);
  return r.config;
}

const std::vector<double>& col(const Simulation& sim, const char* name) {
  const SeriesColumn* c = sim.series().find(name);
  EXPECT_NE(c, nullptr) << name;
  static const std::vector<double> none;
  return c ? c->values : none;
}

// The stop and restart sample indices of a finished run's feeding column.
struct Pause {
  std::size_t stop, restart;  // restart == size when unfinished
};
std::vector<Pause> pausesOf(const std::vector<double>& feeding) {
  std::vector<Pause> out;
  for (std::size_t i = 1; i < feeding.size(); ++i) {
    if (!(feeding[i - 1] == 1.0 && feeding[i] == 0.0)) continue;
    std::size_t r = i;
    while (r < feeding.size() && feeding[r] == 0.0) ++r;
    out.push_back({i, r});
    i = r;
  }
  return out;
}

}  // namespace

// Table SM1 over 7 L/R cycles (4 same, 2 C, 1 contrary), SM2 over 5 C cycles (3 C, 2 L/R);
// censored, incomplete and unfinished cycles are not counted.
TEST(ModeMemory, TablesFromAHandMadeCycleList) {
  const std::vector<ModeMemoryCycle> cycles = {
      cycle(1, 1),  cycle(-1, -1), cycle(1, 1), cycle(-1, -1), cycle(1, 0), cycle(-1, 0), cycle(1, -1),
      cycle(0, 0),  cycle(0, 0),   cycle(0, 0), cycle(0, 1),   cycle(0, -1),
      cycle(1, -1, ModeMemoryStatus::Censored), cycle(0, 1, ModeMemoryStatus::Incomplete),
      cycle(-1, 1, ModeMemoryStatus::Unfinished)};
  const ModeMemoryTables t = tabulateModeMemory(cycles);
  EXPECT_EQ(t.lr_same.total, 7u);
  EXPECT_EQ(t.lr_same.count, 4u);
  EXPECT_EQ(t.lr_competitive.count, 2u);
  EXPECT_EQ(t.lr_contrary.count, 1u);
  EXPECT_DOUBLE_EQ(t.lr_same.fraction, 4.0 / 7);
  EXPECT_DOUBLE_EQ(t.lr_competitive.fraction, 2.0 / 7);
  EXPECT_DOUBLE_EQ(t.lr_contrary.fraction, 1.0 / 7);
  EXPECT_DOUBLE_EQ(t.lr_same.std_error, binomialError(4, 7));
  EXPECT_DOUBLE_EQ(t.lr_contrary.std_error, binomialError(1, 7));
  EXPECT_EQ(t.c_competitive.total, 5u);
  EXPECT_EQ(t.c_competitive.count, 3u);
  EXPECT_EQ(t.c_lr.count, 2u);
  EXPECT_DOUBLE_EQ(t.c_competitive.fraction, 0.6);
  EXPECT_DOUBLE_EQ(t.c_lr.std_error, binomialError(2, 5));
  // The paper's Table SM1 as counts: 58 % of 139 has the error sqrt(0.58 0.42 / 139) = 0.042.
  EXPECT_NEAR(proportion(81, 139).std_error, 0.0419, 1e-4);
  const Proportion none = proportion(0, 0);
  EXPECT_TRUE(std::isnan(none.fraction));
  EXPECT_TRUE(std::isnan(none.std_error));
  const Proportion all = proportion(3, 3);
  EXPECT_EQ(all.fraction, 1.0);
  EXPECT_EQ(all.std_error, 0.0);
}

// A synthetic series, dt_s = 1, Δt = 10 (window 11 samples), γ = 0.8 (more than 8.8 of 11):
// the before window is exactly the 11 samples before the stop sample, the after window the 11
// from the restart sample on; one sample earlier would give C in both.
TEST(ModeMemory, CyclesFromASeriesWithTheWindowsInPlace) {
  const std::size_t n = 120;
  std::vector<double> t(n), feeding(n, 1.0), k_l(n, 0.0), k_r(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(i);
  auto right = [&](std::size_t i) { k_r[i] = 1.0; };
  auto left = [&](std::size_t i) { k_l[i] = 1.0; };
  // Cycle 1: stop at 30, R in 21..29 (9 of the window 19..29), paused 30..39, restart at 40
  // at rest, L in 41..49 (9 of 40..50).
  for (std::size_t i = 21; i <= 29; ++i) right(i);
  for (std::size_t i = 30; i <= 39; ++i) feeding[i] = 0.0;
  for (std::size_t i = 41; i <= 49; ++i) left(i);
  for (std::size_t i = 35; i <= 39; ++i) right(i);  // moving while paused, at rest at 40
  // Cycle 2: stop at 70, C before, restart at 80 still moving (censored).
  for (std::size_t i = 70; i <= 79; ++i) feeding[i] = 0.0;
  right(80);
  // Cycle 3: stop at 100, restart at 110 with only 10 samples left (incomplete).
  for (std::size_t i = 100; i <= 109; ++i) feeding[i] = 0.0;
  AvalancheConfig config;
  config.mode_window = 10.0;
  config.gamma = 0.8;
  const std::vector<std::int8_t> kp = modeSignKPrime(k_l, k_r, config.k_eq);
  const ModeMemory m = modeMemory(feeding, t, kp, k_l, k_r, 1.0, config, 1e-6);
  EXPECT_EQ(m.window_samples, 11u);
  ASSERT_EQ(m.cycles.size(), 3u);
  EXPECT_EQ(m.cycles[0].stop_time, 30.0);
  EXPECT_EQ(m.cycles[0].restart_time, 40.0);
  EXPECT_EQ(m.cycles[0].status, ModeMemoryStatus::Counted);
  EXPECT_EQ(m.cycles[0].before, 1);
  EXPECT_EQ(m.cycles[0].after, -1);
  EXPECT_EQ(m.cycles[1].status, ModeMemoryStatus::Censored);
  EXPECT_EQ(m.cycles[1].before, 0);
  EXPECT_EQ(m.cycles[2].status, ModeMemoryStatus::Incomplete);
  EXPECT_TRUE(m.cycles[2].before_known);
  EXPECT_FALSE(m.cycles[2].after_known);
  EXPECT_EQ(m.tables.lr_contrary.count, 1u);
  EXPECT_EQ(m.tables.lr_contrary.total, 1u);
  EXPECT_EQ(m.tables.c_competitive.total, 0u);
  // The centred reading: the mode at the stop sample 30 (window 25..35: R at 25..29 and 35, 6
  // of 11: C) and at the restart sample 40 (35..45: R 5, L 5: C). The censored cycle is left
  // out, the incomplete one (fed window cut by the end) is in, its windows centred at 100 and
  // 110 both quiet (K' = 0: C). So SM2 centred: 2 of 2 C, and no L or R before.
  EXPECT_TRUE(m.cycles[0].before_centred_known);
  EXPECT_EQ(m.cycles[0].before_centred, 0);
  EXPECT_EQ(m.cycles[0].after_centred, 0);
  EXPECT_EQ(m.tables_centred.c_competitive.total, 2u);
  EXPECT_EQ(m.tables_centred.c_competitive.count, 2u);
  EXPECT_EQ(m.tables_centred.lr_same.total, 0u);
  // The avalanche going on after the stop (R in 30..34) is in the centred window only.
  std::vector<double> k_r3 = k_r;
  for (std::size_t i = 30; i <= 34; ++i) k_r3[i] = 1.0;
  const ModeMemory going = modeMemory(feeding, t, modeSignKPrime(k_l, k_r3, config.k_eq), k_l, k_r3, 1.0, config, 1e-6);
  EXPECT_EQ(going.cycles[0].before, 1);
  EXPECT_EQ(going.cycles[0].before_centred, 1);  // 11 of 11
  EXPECT_EQ(going.tables_centred.lr_contrary.total, 1u);  // R before, C after
  EXPECT_EQ(going.tables_centred.lr_competitive.count, 1u);
  // The windows' placement: one K' = 1 less at the last fed sample before the stop leaves 8
  // of 11 (C), and so does one K' = -1 less at the last sample of the after window.
  std::vector<double> k_r2 = k_r;
  k_r2[29] = 0.0;
  const ModeMemory shifted = modeMemory(feeding, t, modeSignKPrime(k_l, k_r2, config.k_eq), k_l, k_r2, 1.0,
                                        config, 1e-6);
  EXPECT_EQ(shifted.cycles[0].before, 0);
  std::vector<double> k_l2 = k_l;
  k_l2[51] = 1.0;  // just past the after window 40..50: no change
  EXPECT_EQ(modeMemory(feeding, t, modeSignKPrime(k_l2, k_r, config.k_eq), k_l2, k_r, 1.0, config, 1e-6)
                .cycles[0].after, -1);
  k_l2[49] = 0.0;  // 8 of 11 in 40..50: C
  const ModeMemory after = modeMemory(feeding, t, modeSignKPrime(k_l2, k_r, config.k_eq), k_l2, k_r, 1.0,
                                      config, 1e-6);
  EXPECT_EQ(after.cycles[0].after, 0);
  // The series ending inside a pause: unfinished.
  std::vector<double> f3 = feeding;
  for (std::size_t i = 112; i < n; ++i) f3[i] = 0.0;
  const ModeMemory open = modeMemory(f3, t, kp, k_l, k_r, 1.0, config, 1e-6);
  ASSERT_EQ(open.cycles.size(), 4u);
  EXPECT_EQ(open.cycles[3].status, ModeMemoryStatus::Unfinished);
  EXPECT_TRUE(std::isnan(open.cycles[3].restart_time));
}

// No drop while paused (fedCount constant, the pile's count never rises), each pause ends at
// the first sample where k_l, k_r <= k*, and the analysis finds the same cycles.
TEST(ModeMemory, PausesStopFeedingAndEndAtKStar) {
  const JobConfig c = parsed(pausedSpec());
  Simulation sim(c, buildInitialPile(c));
  std::uint64_t fedAtStop = 0;
  bool wasOn = true;
  std::size_t pausedSteps = 0;
  while (!sim.finished()) {
    sim.run(1);
    if (!sim.feedingOn()) {
      if (wasOn) fedAtStop = sim.fedCount();
      EXPECT_EQ(sim.fedCount(), fedAtStop) << "a drop at step " << sim.stepCount();
      ++pausedSteps;
    }
    wasOn = sim.feedingOn();
  }
  EXPECT_GT(pausedSteps, 0u);
  const auto& feeding = col(sim, "feeding");
  const auto& kl = col(sim, "k_l");
  const auto& kr = col(sim, "k_r");
  const auto& count = col(sim, "count");
  const std::vector<Pause> pauses = pausesOf(feeding);
  ASSERT_EQ(pauses.size(), 3u) << "all three cycles within the run";
  std::size_t longest = 0;
  for (const Pause& p : pauses) longest = std::max(longest, p.restart - p.stop);
  EXPECT_GT(longest, 5u) << "the pile comes to rest at once: the test would prove nothing";
  for (const Pause& p : pauses) {
    ASSERT_LT(p.restart, feeding.size());
    for (std::size_t i = p.stop + 1; i < p.restart; ++i) {
      EXPECT_GT(std::max(kl[i], kr[i]), 1e-3) << "paused at rest at sample " << i;
      EXPECT_LE(count[i], count[i - 1]) << "a particle appeared in the pause at sample " << i;
    }
    EXPECT_LE(kl[p.restart], 1e-3);
    EXPECT_LE(kr[p.restart], 1e-3);
  }
  const JobAnalysis a = analyseSeries(sim.series(), c);
  ASSERT_TRUE(a.mode_memory) << (a.messages.empty() ? "" : a.messages.back());
  ASSERT_EQ(a.mode_memory->cycles.size(), 3u);
  const auto& t = col(sim, "t");
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(a.mode_memory->cycles[k].stop_time, t[pauses[k].stop]);
    EXPECT_EQ(a.mode_memory->cycles[k].restart_time, t[pauses[k].restart]);
    EXPECT_EQ(a.mode_memory->cycles[k].status, ModeMemoryStatus::Counted);
  }
  const ModeMemoryTables& tab = a.mode_memory->tables;
  EXPECT_EQ(tab.lr_same.total + tab.c_competitive.total, 3u);
  // results.json's key and the two CSVs.
  const nlohmann::json j = modeMemoryJson(a);
  EXPECT_EQ(j["counted"], 3);
  EXPECT_EQ(j["cycles"].size(), 3u);
  const std::string tables = modeMemoryTablesCsv(j), rows = modeMemoryCyclesCsv(j);
  EXPECT_NE(tables.find("table,before,after,count,total,fraction,stderr\nSM1,L or R,same,"), std::string::npos);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 2 + 3);
}

// A pause that never reaches k* (k* below round-off) restarts after max_pause and is censored.
TEST(ModeMemory, APauseReachingItsLimitIsCensored) {
  const JobConfig c = parsed(pausedSpec({{"k_star", 1e-300}, {"max_pause", 2}}, 5, 12));
  Simulation sim(c, buildInitialPile(c));
  sim.run(sim.totalSteps());
  const auto& t = col(sim, "t");
  const std::vector<Pause> pauses = pausesOf(col(sim, "feeding"));
  ASSERT_GE(pauses.size(), 1u);
  ASSERT_LT(pauses[0].restart, t.size());
  EXPECT_NEAR(t[pauses[0].restart] - t[pauses[0].stop], 2 * 0.5, 1e-9);  // max_pause 2 T
  const JobAnalysis a = analyseSeries(sim.series(), c);
  ASSERT_TRUE(a.mode_memory);
  EXPECT_EQ(a.mode_memory->cycles[0].status, ModeMemoryStatus::Censored);
}

// The stop times come from the seed: the same seed gives the same ones, another seed others;
// the first lies in transient + [feed_time_min, feed_time_max] T (rounded up to a sample).
TEST(ModeMemory, StopTimesComeFromTheSeed) {
  auto stops = [](std::uint64_t seed) {
    const JobConfig c = parsed(pausedSpec({}, seed, 12));
    Simulation sim(c, buildInitialPile(c));
    sim.run(sim.totalSteps());
    std::vector<double> out;
    const auto& t = col(sim, "t");
    for (const Pause& p : pausesOf(col(sim, "feeding"))) out.push_back(t[p.stop]);
    return out;
  };
  const std::vector<double> a = stops(5), b = stops(5), other = stops(6);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  ASSERT_FALSE(other.empty());
  EXPECT_NE(a[0], other[0]);
  for (double first : {a[0], other[0]}) {
    EXPECT_GE(first, 1 + 4 * 0.5 - 1e-9);
    EXPECT_LE(first, 1 + 8 * 0.5 + 0.05 + 1e-9);
  }
}

// Checkpoint and resume inside a pause (and at its first and last step) give the same bits.
TEST(ModeMemory, CheckpointResumeInsideAPauseIsBitIdentical) {
  JobConfig c = parsed(pausedSpec({}, 5, 10));
  const SimulationState initial = buildInitialPile(c);
  Simulation probe(c, initial);
  std::uint64_t first = 0, last = 0;
  while (!probe.finished()) {
    probe.run(1);
    if (!probe.feedingOn()) {
      if (first == 0) first = probe.stepCount();
      last = probe.stepCount();
    } else if (first != 0) {
      break;
    }
  }
  ASSERT_GT(first, 0u) << "no pause in the run";
  test::expectResumeBitIdentical(c, initial, {first - 1, first, (first + last) / 2, last, last + 1});
}

// Each refusal names its field; the cross-field ones say what they depend on.
TEST(ModeMemory, SpecRefusalsNameTheField) {
  // The paths of the errors of the paused spec with one field of the pauses changed.
  auto errorPaths = [](const char* key, const nlohmann::json& value) {
    std::vector<std::string> paths;
    for (const FieldError& e : jobSpecFromJson(pausedSpec({{key, value}})).errors) paths.push_back(e.path);
    return paths;
  };
  auto only = [&](const char* key, const nlohmann::json& value, const std::string& path) {
    const std::vector<std::string> paths = errorPaths(key, value);
    ASSERT_EQ(paths.size(), 1u) << key;
    EXPECT_EQ(paths[0], path);
  };
  ASSERT_TRUE(errorPaths("k_star", 1e-3).empty());
  only("k_star", -1, "scene.feed.pauses.k_star");
  only("k_star", 2e6, "scene.feed.pauses.k_star");
  only("cycles", 0, "scene.feed.pauses.cycles");
  only("cycles", 100001, "scene.feed.pauses.cycles");
  only("feed_time_max", 3, "scene.feed.pauses.feed_time_max");  // below feed_time_min 4
  only("max_pause", 0, "scene.feed.pauses.max_pause");
  only("feed_time_min", 2, "scene.feed.pauses.feed_time_min");  // below mode_window_T 4
  only("colour", 1, "scene.feed.pauses.colour");
  const SpecResult bad = jobSpecFromJson(pausedSpec({{"k_star", -1}}));
  EXPECT_EQ(bad.errors[0].value, "-1");
  EXPECT_EQ(bad.errors[0].allowed, "(0, 1e+06]");
  const SpecResult window = jobSpecFromJson(pausedSpec({{"feed_time_min", 2}}));
  EXPECT_NE(window.errors[0].allowed.find("analysis.avalanche.mode_window_T"), std::string::npos);
  auto has = [](const std::vector<std::string>& paths, const std::string& p) {
    return std::find(paths.begin(), paths.end(), p) != paths.end();
  };
  auto pathsOf = [](const std::string& text) {
    std::vector<std::string> paths;
    for (const FieldError& e : parseJobSpec(text).errors) paths.push_back(e.path);
    return paths;
  };
  const SpecResult noKlr = parseJobSpec(R"({"scene": {"feed": {"pauses": {"enabled": true}}},
                                           "observables": {"k_lr": false}})");
  ASSERT_FALSE(noKlr.ok());
  EXPECT_EQ(noKlr.errors[0].path, "observables.k_lr");
  EXPECT_NE(noKlr.errors[0].allowed.find("scene.feed.pauses.enabled"), std::string::npos);
  EXPECT_TRUE(has(pathsOf(R"({"scene": {"effects": {"feeding": false}, "feed": {"pauses": {"enabled": true}}}})"),
                  "scene.feed.pauses.enabled"));
  // The paper's values are the defaults: valid with the default analysis (Δt = 50 T <= 100 T).
  EXPECT_TRUE(parseJobSpec(R"({"scene": {"feed": {"pauses": {"enabled": true}}}})").ok());
  const FeedPauses d;
  EXPECT_FALSE(d.enabled);
  EXPECT_EQ(d.k_star, 1e-6);
  EXPECT_EQ(d.cycles, 350u);
}

// Off (the default) costs nothing and changes nothing: no column, no key, the same fingerprint
// whatever the pauses' other fields say, and the same bits as before (the golden hashes of
// tests/determinism_test.cpp pin the rest).
TEST(ModeMemory, OffByDefaultChangesNothing) {
  JobConfig off = parsed(pausedSpec());
  off.scene.feed.pauses.enabled = false;
  JobConfig plain = off;
  plain.scene.feed.pauses = FeedPauses{};
  EXPECT_EQ(runFingerprint(off), runFingerprint(plain));
  JobConfig on = off;
  on.scene.feed.pauses.enabled = true;
  EXPECT_NE(runFingerprint(on), runFingerprint(plain));
  Simulation a(off, buildInitialPile(off)), b(plain, buildInitialPile(plain));
  a.run(4000);
  b.run(4000);
  EXPECT_EQ(a.stateHash(), b.stateHash());
  EXPECT_EQ(a.series().find("feeding"), nullptr);
  EXPECT_FALSE(analyseSeries(a.series(), off).mode_memory);
  // Until the first stop the paused run is the plain one, drop for drop.
  Simulation c(on, buildInitialPile(on)), d(plain, buildInitialPile(plain));
  c.run(2000);
  d.run(2000);
  EXPECT_EQ(c.fedCount(), d.fedCount());
  EXPECT_EQ(c.particles().x, d.particles().x);
}
