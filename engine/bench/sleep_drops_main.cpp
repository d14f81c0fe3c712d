// sandpile-sleep-drops: where sleeping's bias comes from (docs/sleeping.md "Mechanism"). Single
// drops on the same pile, awake and with each sleeping variant: an awake base run at (w, H, T)
// is fed for a warm-up, then before each of its next K drops its state is copied into one run
// per arm. Each arm's run starts at rest from that state (a sleeping arm's pile falls asleep in
// the first T), receives the same drop at t = T (the same seed) and runs to 2T. Per drop and
// arm, over [T, 2T): the active time (samples with max(k_l, k_r) > k_a), the number of active
// runs, the kinetic energy integral, the last time any energy is above 1e-3 k_a (the slow
// tail), the grains moved by more than 0.05 d, the grains removed. Paired against the awake
// arm drop by drop: the mean difference and its standard error over the K drops.
//
//   sandpile-sleep-drops [--scene NAME] [--drops K] [--warmup N] [--pile-cache DIR]
//                        [--arm NAME]... [--csv FILE]
//
// Scenes (2D, paper parameters): w20_T80, w80_T80, w160_T80. Arms: awake (always run), default,
// and the variants listed by --arm help.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

// Steps in `time`, rounded to the nearest step (as the effects count).
std::uint64_t stepsFor(double time, double dt) { return static_cast<std::uint64_t>(std::llround(time / dt)); }

struct Arm {
  std::string name;
  std::string what;
  std::function<void(JobConfig&)> set;
};

const std::vector<Arm>& arms() {
  static const std::vector<Arm> all = {
      {"awake", "always awake", [](JobConfig& c) { c.scene.effects.sleeping = false; }},
      {"default", "sleeping at its defaults", [](JobConfig&) {}},
      {"slow", "speed 1e-3 (a slower tail before sleep)", [](JobConfig& c) { c.scene.sleeping.speed = 1e-3; }},
      {"long", "rest_time 4", [](JobConfig& c) { c.scene.sleeping.rest_time = 4; }},
      {"force", "wake_force 0.05", [](JobConfig& c) { c.scene.sleeping.wake_force = 0.05; }},
      {"force01", "wake_force 0.01", [](JobConfig& c) { c.scene.sleeping.wake_force = 0.01; }},
      {"island", "a wake spreads through every touching sleeper (island)",
       [](JobConfig& c) { c.scene.sleeping.wake_hops = 0; }},
      {"hops3", "a wake spreads three contacts deep", [](JobConfig& c) { c.scene.sleeping.wake_hops = 3; }},
      {"hops10", "a wake spreads ten contacts deep", [](JobConfig& c) { c.scene.sleeping.wake_hops = 10; }},
      {"slow_island", "speed 1e-3 and island wakes",
       [](JobConfig& c) {
         c.scene.sleeping.speed = 1e-3;
         c.scene.sleeping.wake_hops = 0;
       }},
      {"slow_hops3", "speed 1e-3 and wakes three contacts deep",
       [](JobConfig& c) {
         c.scene.sleeping.speed = 1e-3;
         c.scene.sleeping.wake_hops = 3;
       }},
      {"slow_long", "speed 1e-3 and rest_time 4",
       [](JobConfig& c) {
         c.scene.sleeping.speed = 1e-3;
         c.scene.sleeping.rest_time = 4;
       }},
  };
  return all;
}

struct Scene {
  std::string name;
  double width, height, interval;
};

struct Drop {
  double active = 0, runs = 0, energy = 0, tail = 0, moved = 0, removed = 0;
  double sleeps = 0, wakes = 0, energy_removed = 0;  // the sleeping effect's, over [0, 2T)
};
const char* kMetricNames[] = {"active", "runs", "energy", "tail", "moved", "removed"};
double metric(const Drop& d, int k) {
  const double v[] = {d.active, d.runs, d.energy, d.tail, d.moved, d.removed};
  return v[k];
}

Drop measure(const JobConfig& c, const SimulationState& start) {
  Simulation sim(c, start);
  const double T = c.scene.feed.interval;
  sim.run(stepsFor(T, c.run.dt) - 1);  // to just before the drop
  // Positions by identity: the sets permute the arrays, so match by (x, y) of the grains of
  // the pile at the drop: record them sorted by index after bringing the run to rest order.
  struct P {
    double x, y;
  };
  std::vector<P> before;
  const auto snapshot = [&] {
    std::vector<P> out;
    const Particles& p = sim.particles();
    for (std::size_t i = sim.pileBegin(); i < p.size(); ++i) out.push_back({p.x[i], p.y[i]});
    std::sort(out.begin(), out.end(), [](const P& a, const P& b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
    return out;
  };
  before = snapshot();
  const std::size_t removedBefore = sim.removedCount();
  while (!sim.finished()) sim.step();
  Drop d;
  const Series& s = sim.series();
  const auto& kl = s.find("k_l")->values;
  const auto& kr = s.find("k_r")->values;
  const double dts = c.run.sample_interval, ka = c.analysis.avalanche.k_a;
  const std::size_t first = static_cast<std::size_t>(std::llround(T / dts));
  bool on = false;
  for (std::size_t k = first; k < kl.size(); ++k) {
    const double m = std::max(kl[k], kr[k]);
    const bool a = m > ka;
    d.active += a ? dts : 0.0;
    if (a && !on) d.runs += 1;
    on = a;
    d.energy += (kl[k] + kr[k]) * dts;
    if (m > 1e-3 * ka) d.tail = (static_cast<double>(k - first) + 1) * dts;
  }
  // Moved grains: every grain of `before` without a grain of the end state within 0.05 d
  // (a grain at rest keeps its place to far better than that; greedy nearest match).
  const std::vector<P> after = snapshot();
  for (const P& b : before) {
    const auto lo = std::lower_bound(after.begin(), after.end(), b.x - 0.05, [](const P& a, double x) { return a.x < x; });
    bool found = false;
    for (auto it = lo; it != after.end() && it->x <= b.x + 0.05; ++it)
      if (std::hypot(it->x - b.x, it->y - b.y) < 0.05) {
        found = true;
        break;
      }
    d.moved += found ? 0.0 : 1.0;
  }
  d.removed = static_cast<double>(sim.removedCount() - removedBefore);
  const SleepStats& z = sim.sleepStats();
  d.sleeps = static_cast<double>(z.sleeps);
  d.wakes = static_cast<double>(z.wakes_approach + z.wakes_force + z.wakes_neighbour);
  d.energy_removed = z.energy_removed;
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sceneName = "w80_T80", cacheDir = "pile-cache", csv;
  int drops = 40, warmup = 5;
  std::vector<std::string> chosen;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scene" && i + 1 < argc) sceneName = argv[++i];
    else if (a == "--drops" && i + 1 < argc) drops = std::max(2, std::stoi(argv[++i]));
    else if (a == "--warmup" && i + 1 < argc) warmup = std::max(0, std::stoi(argv[++i]));
    else if (a == "--pile-cache" && i + 1 < argc) cacheDir = argv[++i];
    else if (a == "--csv" && i + 1 < argc) csv = argv[++i];
    else if (a == "--arm" && i + 1 < argc) chosen.push_back(argv[++i]);
    else {
      std::fprintf(stderr, "usage: sandpile-sleep-drops [--scene NAME] [--drops K] [--warmup N] [--pile-cache DIR] [--arm NAME]... [--csv FILE]\narms:\n");
      for (const Arm& arm : arms()) std::fprintf(stderr, "  %-9s %s\n", arm.name.c_str(), arm.what.c_str());
      return 2;
    }
  }
  const std::vector<Scene> scenes = {{"w20_T80", 20, 20, 80}, {"w80_T80", 80, 20, 80}, {"w160_T80", 160, 20, 80},
                                     {"w40_T80", 40, 20, 80}};
  const auto sc = std::find_if(scenes.begin(), scenes.end(), [&](const Scene& s) { return s.name == sceneName; });
  if (sc == scenes.end()) {
    std::fprintf(stderr, "unknown scene %s\n", sceneName.c_str());
    return 2;
  }
  if (chosen.empty()) chosen = {"default"};
  std::vector<const Arm*> run = {&arms()[0]};
  for (const std::string& n : chosen) {
    const auto it = std::find_if(arms().begin(), arms().end(), [&](const Arm& a) { return a.name == n; });
    if (it == arms().end()) {
      std::fprintf(stderr, "unknown arm %s\n", n.c_str());
      return 2;
    }
    if (&*it != run[0]) run.push_back(&*it);
  }
  JobConfig base = paperDefaults(2);
  base.scene.table_width = sc->width;
  base.scene.feed.height = sc->height;
  base.scene.feed.interval = sc->interval;
  base.run.transient = 0;
  base.run.duration = 1e7;
  const double T = sc->interval;
  Simulation feeder(base, PileCache(cacheDir).get(base));
  feeder.run(stepsFor(warmup * T + T / 2, base.run.dt));  // mid-way between two drops
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "# sandpile-sleep-drops " << sc->name << ", warm-up " << warmup << " drops\ndrop,arm";
    for (const char* m : kMetricNames) out << ',' << m;
    out << '\n';
  }
  std::map<std::string, std::vector<Drop>> results;
  for (int k = 0; k < drops; ++k) {
    const SimulationState start = feeder.state();
    for (const Arm* arm : run) {
      JobConfig c = base;
      c.scene.effects.sleeping = true;
      arm->set(c);
      c.run.duration = 2 * T;
      c.run.seed = 5000 + static_cast<std::uint64_t>(k);
      const Drop d = measure(c, start);
      results[arm->name].push_back(d);
      if (out) {
        out << k << ',' << arm->name;
        for (int m = 0; m < 6; ++m) out << ',' << metric(d, m);
        out << '\n' << std::flush;
      }
    }
    feeder.run(stepsFor(T, base.run.dt));
    std::fprintf(stderr, "drop %d done\n", k);
  }
  std::printf("%s, %d drops (paired with awake: mean of sleep - awake and its s.e.; z = mean / s.e.)\n",
              sc->name.c_str(), drops);
  std::printf("%-9s", "arm");
  for (const char* m : kMetricNames) std::printf(" | %-26s", m);
  std::printf("\n%-9s", "awake");
  const std::vector<Drop>& ref = results["awake"];
  for (int m = 0; m < 6; ++m) {
    double s = 0;
    for (const Drop& d : ref) s += metric(d, m);
    std::printf(" | mean %-21.4g", s / static_cast<double>(ref.size()));
  }
  std::printf("\n");
  for (const Arm* arm : run) {
    if (arm->name == "awake") continue;
    std::printf("%-9s", arm->name.c_str());
    const std::vector<Drop>& r = results[arm->name];
    double sleeps = 0, wakes = 0, er = 0;
    for (const Drop& d : r) {
      sleeps += d.sleeps;
      wakes += d.wakes;
      er += d.energy_removed;
    }
    for (int m = 0; m < 6; ++m) {
      double s = 0, s2 = 0;
      const std::size_t n = r.size();
      for (std::size_t k = 0; k < n; ++k) {
        const double x = metric(r[k], m) - metric(ref[k], m);
        s += x;
        s2 += x * x;
      }
      const double mean = s / static_cast<double>(n);
      const double se = std::sqrt(std::max(0.0, (s2 - static_cast<double>(n) * mean * mean) / static_cast<double>(n - 1)) /
                                  static_cast<double>(n));
      std::printf(" | %+9.3g ± %-8.2g z %+5.1f", mean, se, se > 0 ? mean / se : 0.0);
    }
    const double n = static_cast<double>(r.size());
    std::printf(" | per drop: %.0f sleeps, %.0f wakes, %.3g m g d removed\n", sleeps / n, wakes / n, er / n);
  }
  return 0;
}
