// sandpile-bench: single-thread speed of the step loop on settled 2D piles (and, when named
// with --scene w30_3d_settled, the settled 3D pile on a plate of diameter 30), in
// particle-steps per second counting every particle as LAMMPS does (the table's included),
// with the time per stage. Prints medians over repeats; --json prints one JSON object.
//
//   sandpile-bench [--steps N] [--repeats R] [--pile-cache DIR] [--json] [--quick]
//                  [--scene NAME]...   (only the named scenes; "law_cost" for the
//                                       contact stage of each law on one frozen state)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "sandpile/contact_forces.h"
#include "sandpile/contact_law_table.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

struct Scene {
  std::string name;
  double width;
  bool feeding;
  double interval;
  FrictionLaw friction;
  bool observe;
  int dimension = 2;  // 3: the paper's 3D scene (paperDefaults(3)) on a plate of diameter w
};

struct Measurement {
  std::string name;
  double particles = 0;          // mean particle count during the timed steps
  double median_rate = 0;        // particle-steps per second
  double min_rate = 0, max_rate = 0;
  StageTimes stage_per_step;     // seconds per step, medians of the repeats' means
  double rebuilds_per_1000 = 0;  // neighbour-list builds per 1000 steps
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Measurement measure(const Scene& sc, std::uint64_t steps, int repeats, const PileCache& cache) {
  JobConfig c = paperDefaults(sc.dimension);
  c.scene.table_width = sc.width;
  c.scene.contact.tangential =
      tangentialLawFromLegacy(sc.friction, sc.dimension, c.scene.contact.eta_t);
  c.scene.effects.feeding = sc.feeding;
  c.scene.feed.interval = sc.interval;
  c.run.duration = 1e9;
  if (!sc.observe) c.observables = Observables{false, false, false, false, false, false};
  // The pile is always the frictional paper pile; a frictionless scene starts from it too.
  JobConfig pileConfig = c;
  pileConfig.scene.contact.tangential = paperDefaults(sc.dimension).scene.contact.tangential;
  const SimulationState pile = cache.get(pileConfig);

  Measurement m;
  m.name = sc.name;
  std::vector<double> rates, nb, ct, in, ob, fr, builds, counts;
  for (int r = 0; r < repeats; ++r) {
    Simulation sim(c, pile);
    sim.run(200);  // warm-up: first list build, caches
    const StageTimes t0 = sim.stageTimes();
    const std::uint64_t ps0 = sim.particleSteps(), b0 = sim.neighbours().builds();
    const auto start = std::chrono::steady_clock::now();
    sim.run(steps);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double ps = static_cast<double>(sim.particleSteps() - ps0);
    rates.push_back(ps / secs);
    counts.push_back(ps / static_cast<double>(steps));
    const StageTimes& t = sim.stageTimes();
    const double n = static_cast<double>(steps);
    nb.push_back((t.neighbours - t0.neighbours) / n);
    ct.push_back((t.contacts - t0.contacts) / n);
    in.push_back((t.integrate - t0.integrate) / n);
    ob.push_back((t.observe - t0.observe) / n);
    fr.push_back((t.feed_remove - t0.feed_remove) / n);
    builds.push_back(1000.0 * static_cast<double>(sim.neighbours().builds() - b0) / n);
  }
  m.particles = median(counts);
  m.median_rate = median(rates);
  m.min_rate = *std::min_element(rates.begin(), rates.end());
  m.max_rate = *std::max_element(rates.begin(), rates.end());
  m.stage_per_step = {median(nb), median(ct), median(in), median(ob), median(fr)};
  m.rebuilds_per_1000 = median(builds);
  return m;
}

// Seconds per call of the contact stage alone on one frozen state (the settled w = 80 pile),
// for the paper's law and for the frictionless one: what a law costs, without the frictionless
// pile slumping and rebuilding its lists. Median of `repeats` runs of `calls` calls.
struct LawCost {
  double frictional = 0, frictionless = 0;
};

LawCost contactStageCost(const PileCache& cache, int calls, int repeats) {
  JobConfig c;
  c.scene.table_width = 80;
  const SimulationState pile = cache.get(c);
  auto cost = [&](FrictionLaw law) {
    SceneConfig scene = c.scene;
    scene.contact.tangential = tangentialLawFromLegacy(law, 2, scene.contact.eta_t);
    auto forces = makeContactForces(scene, c.run.dt);
    std::vector<double> secs;
    for (int r = 0; r < repeats; ++r) {
      SimulationState s = pile;
      s.neighbours = NeighbourList(c.run.skin, forces->historyWidth());
      s.neighbours.rebuild(s.particles);
      forces->compute(s.particles, s.neighbours, scene.walls, s.wall_history);  // warm-up
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < calls; ++k)
        forces->compute(s.particles, s.neighbours, scene.walls, s.wall_history);
      secs.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / calls);
    }
    return median(secs);
  };
  return {cost(FrictionLaw::ClippedSpring), cost(FrictionLaw::None)};
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t steps = 20000;
  int repeats = 5;
  bool json = false, quick = false;
  std::string cacheDir = "var/piles";
  std::vector<std::string> only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--steps" && i + 1 < argc) steps = std::stoull(argv[++i]);
    else if (a == "--repeats" && i + 1 < argc) repeats = std::stoi(argv[++i]);
    else if (a == "--pile-cache" && i + 1 < argc) cacheDir = argv[++i];
    else if (a == "--json") json = true;
    else if (a == "--quick") quick = true;
    else if (a == "--scene" && i + 1 < argc) only.push_back(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: sandpile-bench [--steps N] [--repeats R] [--pile-cache DIR] [--json] "
                   "[--quick] [--scene NAME]...\n");
      return 2;
    }
  }
  std::vector<Scene> scenes = {
      {"w80_settled", 80, false, 2, FrictionLaw::ClippedSpring, false},
      {"w80_settled_frictionless", 80, false, 2, FrictionLaw::None, false},
      {"w160_settled", 160, false, 2, FrictionLaw::ClippedSpring, false},
      {"w80_fed_T2", 80, true, 2, FrictionLaw::ClippedSpring, true},
      // The 3D pile the LAMMPS peer times (shared/peer/lammps/in.pile3d_time.lmp); only when
      // named, since its pile takes a while to build.
      {"w30_3d_settled", 30, false, 2, FrictionLaw::ClippedSpring, false, 3},
  };
  if (only.empty()) scenes.pop_back();
  if (quick) scenes.resize(2);
  if (!only.empty())
    std::erase_if(scenes, [&](const Scene& s) {
      return std::find(only.begin(), only.end(), s.name) == only.end();
    });
  const PileCache cache(cacheDir);
  std::vector<Measurement> ms;
  for (const Scene& s : scenes) {
    if (!json) std::fprintf(stderr, "bench: %s ...\n", s.name.c_str());
    ms.push_back(measure(s, steps, repeats, cache));
  }
  const bool lawCost = only.empty() || std::find(only.begin(), only.end(), "law_cost") != only.end();
  const LawCost law = lawCost ? contactStageCost(cache, 2000, repeats) : LawCost{};
  if (json) {
    std::printf("{\"steps\":%llu,\"repeats\":%d,", static_cast<unsigned long long>(steps), repeats);
    if (lawCost)
      std::printf("\"contact_stage_seconds_w80\":{\"frictional\":%.4g,\"frictionless\":%.4g},",
                  law.frictional, law.frictionless);
    std::printf("\"particle_steps_per_second\":{");
    for (std::size_t i = 0; i < ms.size(); ++i)
      std::printf("%s\"%s\":%.4g", i ? "," : "", ms[i].name.c_str(), ms[i].median_rate);
    std::printf("},\"scenes\":{");
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const auto& m = ms[i];
      const auto& t = m.stage_per_step;
      std::printf(
          "%s\"%s\":{\"particles\":%.1f,\"median\":%.4g,\"min\":%.4g,\"max\":%.4g,"
          "\"rebuilds_per_1000_steps\":%.2f,\"seconds_per_step\":{\"neighbours\":%.3g,"
          "\"contacts\":%.3g,\"integrate\":%.3g,\"observe\":%.3g,\"feed_remove\":%.3g}}",
          i ? "," : "", m.name.c_str(), m.particles, m.median_rate, m.min_rate, m.max_rate,
          m.rebuilds_per_1000, t.neighbours, t.contacts, t.integrate, t.observe, t.feed_remove);
    }
    std::printf("}}\n");
    return 0;
  }
  std::printf("%-26s %9s %12s %12s %12s %8s | us/step: %8s %8s %8s %8s %8s\n", "scene", "particles",
              "median p-s/s", "min", "max", "reb/1k", "neighb", "contacts", "integr", "observe", "feed");
  for (const auto& m : ms) {
    const auto& t = m.stage_per_step;
    std::printf("%-26s %9.0f %12.4g %12.4g %12.4g %8.2f | %17.2f %8.2f %8.2f %8.2f %8.2f\n",
                m.name.c_str(), m.particles, m.median_rate, m.min_rate, m.max_rate,
                m.rebuilds_per_1000, 1e6 * t.neighbours, 1e6 * t.contacts, 1e6 * t.integrate,
                1e6 * t.observe, 1e6 * t.feed_remove);
  }
  if (ms.size() >= 2 && ms[0].name == "w80_settled" && ms[1].name == "w80_settled_frictionless")
    std::printf("frictionless / frictional speed (w80, the frictionless pile slumping): %.3f\n",
                ms[1].median_rate / ms[0].median_rate);
  if (lawCost)
    std::printf("contact stage alone on the settled w80 pile: frictional %.2f us, frictionless "
                "%.2f us, ratio %.3f\n",
                1e6 * law.frictional, 1e6 * law.frictionless, law.frictionless / law.frictional);
  return 0;
}
