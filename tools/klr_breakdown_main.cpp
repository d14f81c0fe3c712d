// sandpile-klr-breakdown: which part of observables.k_lr_counts "pile" changes T_a. Runs one
// job spec (its pile from the cache) and at every sample sums k_l and k_r over four sets of
// mobile particles: all ("all", the old definition), those over the table (|x| <= w/2), those
// in contact (the flags x_top uses), and both ("pile", the default); then prints, for each,
// the analysis' T_a (paper and de-flickered definitions, analysis.avalanche of the spec) over
// the four series. docs/model.md "What k_l and k_r count" quotes it.
//   sandpile-klr-breakdown SPEC.json [--pile-cache DIR]
// A measurement, not a test.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "jobspec.h"
#include "sandpile/avalanche.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

int main(int argc, char** argv) {
  std::string cache = "var/piles";
  if (argc == 4 && std::string(argv[2]) == "--pile-cache") cache = argv[3];
  else if (argc != 2) {
    std::cerr << "usage: sandpile-klr-breakdown SPEC.json [--pile-cache DIR]\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  std::stringstream text;
  text << in.rdbuf();
  const SpecResult spec = parseJobSpec(text.str());
  if (!spec.ok() || spec.config.scene.dimension != 2) {
    std::cerr << "sandpile-klr-breakdown: " << argv[1] << " is not a valid 2D job spec\n";
    return 2;
  }
  const JobConfig& c = spec.config;
  Simulation sim(c, PileCache(cache).get(c));
  if (sim.series().columns().empty()) {
    std::cerr << "sandpile-klr-breakdown: " << argv[1] << " records no observables, so it takes no samples\n";
    return 2;
  }
  const double half = 0.5 * c.scene.table_width;
  constexpr int kSets = 4;
  const char* names[kSets] = {"all", "over the table (|x| <= w/2)", "in contact", "pile (both)"};
  std::vector<double> kl[kSets], kr[kSets];
  for (std::size_t rows = 0; !sim.finished();) {
    sim.step();
    if (sim.series().rows() == rows) continue;
    rows = sim.series().rows();
    const Particles& p = sim.particles();
    const std::vector<std::uint8_t> touching = sim.contactFlags();
    double l[kSets] = {}, r[kSets] = {};
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      const bool over = std::abs(p.x[i]) <= half, on = touching[i] != 0;
      const bool in[kSets] = {true, over, on, over && on};
      const double k = p.kineticEnergy(i);
      for (int s = 0; s < kSets; ++s) {
        if (!in[s]) continue;
        if (p.x[i] < -1.0) l[s] += k;
        else if (p.x[i] > 1.0) r[s] += k;
      }
    }
    for (int s = 0; s < kSets; ++s) {
      kl[s].push_back(l[s]);
      kr[s].push_back(r[s]);
    }
  }
  const AvalancheConfig a = c.analysis.avalanche.forFeedInterval(c.scene.feed.interval);
  // The sample interval as analyseSeries takes it, from the t column (the de-flickered merge
  // compares gaps with merge_gap, so the last bit matters).
  const SeriesColumn* t = sim.series().find("t");
  const std::size_t n = t ? t->values.size() : 0;
  const double dt_s = n > 1 ? (t->values.back() - t->values.front()) / static_cast<double>(n - 1) : c.run.sample_interval;
  std::printf("%s: %zu samples every %g; T_a of max(k_l, k_r) > k_a = %g\n", argv[1], kl[0].size(), dt_s, a.k_a);
  for (int s = 0; s < kSets; ++s) {
    const AvalancheLifetime plain = avalancheLifetime(kl[s], kr[s], dt_s, a);
    const AvalancheLifetime merged = avalancheLifetimeDeflickered(kl[s], kr[s], dt_s, a);
    std::printf("  %-28s T_a %7.3f (%4d runs), de-flickered %7.3f (%4d runs)\n", names[s], plain.value, plain.count,
                merged.value, merged.count);
  }
  return 0;
}
