// sandpile-sleep-bench: what sleeping (scene.effects.sleeping, docs/model.md "Sleeping") buys,
// as simulated time per wall second, sleeping / awake, on the same settled pile with the same
// seed, the two runs interleaved round by round; with where the sleeping run's time goes
// (stages, the fraction of particle-time awake, the time jumped over). Single thread.
//
//   sandpile-sleep-bench [--rounds R] [--duration D] [--pile-cache DIR] [--scene NAME]...
//                        [--wake-hops N] [--speed V] [--rest-time T] [--wake-force F]
//                        [--rest-measure speed|slip] [--force-steps 1|2]
//                                          (scene.sleeping.* of the sleeping run)
//                        [--sleeping-only] (no awake run, for a profiler: awake/s reads 1)
//
// Scenes (w, H, T): w20_T80, w80_T80, w160_T80, w160_T5 (2D, paper parameters) and w30_T80_3d
// (3D, H' = 30, freezing off in both runs). Each run starts from the settled pile and lasts D
// time units (default: 400, at least 5 T), the paper's observables sampled every 0.1.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

struct Scene {
  std::string name;
  int dimension;
  double width, height, interval;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Run {
  double seconds = 0, sim_time = 0;
  StageTimes stages;
  SleepStats sleep;
  std::uint64_t steps = 0, particles = 0;
};

Run runOnce(const JobConfig& c, const SimulationState& pile) {
  Simulation sim(c, pile);
  const auto t0 = std::chrono::steady_clock::now();
  while (!sim.finished()) sim.step();
  Run r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.sim_time = sim.time();
  r.stages = sim.stageTimes();
  r.sleep = sim.sleepStats();
  r.steps = sim.stepCount();
  r.particles = sim.particleCount();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 3;
  double duration = 0;
  std::string cacheDir = "pile-cache";
  std::vector<std::string> only;
  SleepingConfig sleeping;  // the sleeping run's thresholds
  bool sleepingOnly = false;  // for a profiler: the sleeping run alone (no ratio)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rounds" && i + 1 < argc) rounds = std::max(1, std::stoi(argv[++i]));
    else if (a == "--duration" && i + 1 < argc) duration = std::stod(argv[++i]);
    else if (a == "--pile-cache" && i + 1 < argc) cacheDir = argv[++i];
    else if (a == "--scene" && i + 1 < argc) only.push_back(argv[++i]);
    else if (a == "--wake-hops" && i + 1 < argc) sleeping.wake_hops = std::stoi(argv[++i]);
    else if (a == "--speed" && i + 1 < argc) sleeping.speed = std::stod(argv[++i]);
    else if (a == "--rest-time" && i + 1 < argc) sleeping.rest_time = std::stod(argv[++i]);
    else if (a == "--wake-force" && i + 1 < argc) sleeping.wake_force = std::stod(argv[++i]);
    else if (a == "--rest-measure" && i + 1 < argc)
      sleeping.rest_measure = std::string(argv[++i]) == "slip" ? RestMeasure::Slip : RestMeasure::Speed;
    else if (a == "--force-steps" && i + 1 < argc) sleeping.force_steps = std::stoi(argv[++i]);
    else if (a == "--sleeping-only") sleepingOnly = true;
    else {
      std::fprintf(stderr, "usage: sandpile-sleep-bench [--rounds R] [--duration D] [--pile-cache DIR] [--scene NAME]... [--wake-hops N] [--speed V] [--rest-time T] [--wake-force F] [--rest-measure speed|slip] [--force-steps N] [--sleeping-only]\n");
      return 2;
    }
  }
  std::vector<Scene> scenes = {{"w20_T80", 2, 20, 20, 80},
                               {"w80_T80", 2, 80, 20, 80},
                               {"w160_T80", 2, 160, 20, 80},
                               {"w160_T5", 2, 160, 20, 5},
                               {"w30_T80_3d", 3, 30, 30, 80}};
  if (!only.empty())
    std::erase_if(scenes, [&](const Scene& s) { return std::find(only.begin(), only.end(), s.name) == only.end(); });
  const PileCache cache(cacheDir);
  std::printf("%-11s %9s %7s | %9s %9s %7s %7s | %7s %7s %7s | sleeping run's seconds: %s\n", "scene",
              "particles", "time", "awake/s", "sleep/s", "ratio", "min", "awake%", "jumped%", "wakes",
              "contacts neighbours integrate observe feed_remove");
  for (const Scene& sc : scenes) {
    JobConfig awake = paperDefaults(sc.dimension);
    awake.scene.table_width = sc.width;
    awake.scene.feed.height = sc.height;
    awake.scene.feed.interval = sc.interval;
    awake.run.duration = duration > 0 ? duration : std::max(400.0, 5 * sc.interval);
    JobConfig asleep = awake;
    asleep.scene.effects.sleeping = true;
    asleep.scene.sleeping = sleeping;
    const SimulationState pile = cache.get(awake);
    std::vector<double> ratios, awakeRates, sleepRates;
    Run last;
    for (int r = 0; r < rounds; ++r) {
      const Run a = sleepingOnly ? Run{1, 1} : runOnce(awake, pile);
      const Run s = runOnce(asleep, pile);
      awakeRates.push_back(a.sim_time / a.seconds);
      sleepRates.push_back(s.sim_time / s.seconds);
      ratios.push_back(sleepRates.back() / awakeRates.back());
      last = s;
    }
    const SleepStats& z = last.sleep;
    const double awakeShare = z.particle_steps ? 1.0 - static_cast<double>(z.asleep_particle_steps) /
                                                           static_cast<double>(z.particle_steps)
                                               : 1.0;
    const StageTimes& t = last.stages;
    std::printf("%-11s %9llu %7.0f | %9.3g %9.3g %7.2f %7.2f | %7.1f %7.1f %7llu | %.2f %.2f %.2f %.2f %.2f\n",
                sc.name.c_str(), static_cast<unsigned long long>(last.particles), last.sim_time,
                median(awakeRates), median(sleepRates), median(ratios),
                *std::min_element(ratios.begin(), ratios.end()), 100 * awakeShare,
                100.0 * static_cast<double>(z.skipped_steps) / static_cast<double>(last.steps),
                static_cast<unsigned long long>(z.wakes_approach + z.wakes_force + z.wakes_neighbour),
                t.contacts, t.neighbours, t.integrate, t.observe, t.feed_remove);
    std::fflush(stdout);
  }
  return 0;
}
