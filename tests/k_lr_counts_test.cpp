// What k_l and k_r count (observables.k_lr_counts, docs/model.md "What k_l and k_r count"):
// "table" (the default), the particles over the table; "pile", those of them touching another
// particle or the table; "all", every mobile particle (the definition before issue 16). Each against brute
// force over the state at every sample of a scene with grains in flight (case A drops them
// anywhere over the table) and grains rolling off its ends; the choice changes the k_l, k_r
// columns only, never the dynamics; and the fingerprint.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "jobspec.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

JobConfig scene(const char* counts) {
  const SpecResult r = parseJobSpec(std::string(R"({"scene": {"table_width": 8,
        "feed": {"interval": 0.4, "height": 3, "position": "uniform"}, "pile": {"settle_time": 2}},
      "run": {"duration": 25, "transient": 0, "sample_interval": 0.05, "seed": 3},
      "observables": {"k_lr_counts": ")") + counts + R"("}, "analysis": {"enabled": false}})");
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

// k_l, k_r from the state by brute force: every pair tested for overlap (the table's disks
// included), no neighbour list.
std::pair<double, double> bruteForce(const Particles& p, double half, KlrCounts counts) {
  std::vector<bool> touching(p.size(), false);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], reach = p.radius[i] + p.radius[j];
      if (dx * dx + dy * dy < reach * reach) touching[i] = touching[j] = true;
    }
  double kl = 0, kr = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    if (counts != KlrCounts::All && std::abs(p.x[i]) > half) continue;
    if (counts == KlrCounts::Pile && !touching[i]) continue;
    const double inertia = 0.5 * p.mass[i] * p.radius[i] * p.radius[i];
    const double k = 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]) + 0.5 * inertia * p.omega[i] * p.omega[i];
    if (p.x[i] < -1.0) kl += k;
    else if (p.x[i] > 1.0) kr += k;
  }
  return {kl, kr};
}

}  // namespace

TEST(KlrCounts, TableIsTheDefault) {
  EXPECT_EQ(parseJobSpec("{}").config.observables.k_lr_counts, KlrCounts::Table);
  EXPECT_EQ(parseJobSpec(R"({"observables": {"k_lr_counts": "all"}})").config.observables.k_lr_counts, KlrCounts::All);
  EXPECT_EQ(parseJobSpec(R"({"observables": {"k_lr_counts": "pile"}})").config.observables.k_lr_counts, KlrCounts::Pile);
  const SpecResult bad = parseJobSpec(R"({"observables": {"k_lr_counts": "slopes"}})");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.errors[0].path, "observables.k_lr_counts");
  EXPECT_EQ(bad.errors[0].value, "\"slopes\"");
  EXPECT_NE(bad.errors[0].allowed.find("\"table\", \"pile\", \"all\""), std::string::npos) << bad.errors[0].allowed;
}

// At every sample each definition equals its brute force (1e-12 relative: only the order of
// the additions differs); the same scene runs the same way under each (the same state at the
// end); pile <= table <= all, and they differ at samples with a grain in flight (pile) or off
// the table (table) on a side.
TEST(KlrCounts, EachDefinitionIsItsBruteForceAndNoneChangesTheRun) {
  const JobConfig pile = scene("pile"), table = scene("table"), all = scene("all");
  const SimulationState start = buildInitialPile(pile);
  Simulation a(pile, start), t(table, start), b(all, start);
  const double half = 4.0;
  int samples = 0, pileDiffers = 0, tableDiffers = 0;
  double largest = 0;
  auto last = [](const Simulation& s, const char* c) { return s.series().find(c)->values.back(); };
  while (!a.finished()) {
    const std::size_t rows = a.series().rows();
    a.step();
    t.step();
    b.step();
    if (a.series().rows() == rows) continue;
    ++samples;
    const auto [plKl, plKr] = bruteForce(a.particles(), half, KlrCounts::Pile);
    const auto [tbKl, tbKr] = bruteForce(t.particles(), half, KlrCounts::Table);
    const auto [alKl, alKr] = bruteForce(b.particles(), half, KlrCounts::All);
    const double kl = last(a, "k_l"), kr = last(a, "k_r");
    const double tl = last(t, "k_l"), tr = last(t, "k_r");
    const double Kl = last(b, "k_l"), Kr = last(b, "k_r");
    EXPECT_NEAR(kl, plKl, 1e-12 * plKl) << "t = " << a.time();
    EXPECT_NEAR(kr, plKr, 1e-12 * plKr) << "t = " << a.time();
    EXPECT_NEAR(tl, tbKl, 1e-12 * tbKl) << "t = " << a.time();
    EXPECT_NEAR(tr, tbKr, 1e-12 * tbKr) << "t = " << a.time();
    EXPECT_NEAR(Kl, alKl, 1e-12 * alKl) << "t = " << a.time();
    EXPECT_NEAR(Kr, alKr, 1e-12 * alKr) << "t = " << a.time();
    EXPECT_LE(kl, tl * (1 + 1e-12));
    EXPECT_LE(kr, tr * (1 + 1e-12));
    EXPECT_LE(tl, Kl * (1 + 1e-12));
    EXPECT_LE(tr, Kr * (1 + 1e-12));
    pileDiffers += (tl - kl > 1e-3 * tl) || (tr - kr > 1e-3 * tr);
    tableDiffers += (Kl - tl > 1e-3 * Kl) || (Kr - tr > 1e-3 * Kr);
    largest = std::max({largest, kl, kr});
  }
  EXPECT_EQ(samples, 500);
  EXPECT_GT(pileDiffers, 50);  // drops in flight over x < -1 or x > 1
  EXPECT_GT(tableDiffers, 5);  // grains rolling off the ends
  EXPECT_GT(largest, 0.05);    // and the pile's own avalanches are counted (above k_a)
  EXPECT_EQ(a.particles().x, b.particles().x);
  EXPECT_EQ(t.particles().x, b.particles().x);
  EXPECT_EQ(a.particles().omega, b.particles().omega);
  EXPECT_EQ(a.series().find("x_top")->values, b.series().find("x_top")->values);
}

// "all" is the old definition and writes nothing into the run fingerprint (the stored jobs,
// which say "all", keep theirs); "table" and "pile" change the series and so the fingerprint,
// each its own, unless k_l, k_r are not recorded at all.
TEST(KlrCounts, OnlyTheNewDefinitionsAreInTheFingerprint) {
  JobConfig pile = scene("pile"), table = scene("table"), all = scene("all");
  EXPECT_NE(runFingerprint(pile), runFingerprint(all));
  EXPECT_NE(runFingerprint(table), runFingerprint(all));
  EXPECT_NE(runFingerprint(table), runFingerprint(pile));
  EXPECT_EQ(pileFingerprint(pile), pileFingerprint(all));
  pile.observables.k_lr = all.observables.k_lr = table.observables.k_lr = false;
  EXPECT_EQ(runFingerprint(pile), runFingerprint(all));
  EXPECT_EQ(runFingerprint(table), runFingerprint(all));
}
