// sandpile-sleep-study: what sleeping (scene.effects.sleeping) costs in accuracy. For each
// point (w, H, T) it runs replicas always awake and with sleeping (the same seed, so the same
// initial pile, in both), through the job pipeline, and keeps per replica alpha, alpha_K,
// T_a, f(w), the activity <K>, the mode fractions and the wall time; the report pools the
// replicas (mean and standard error) and gives each difference in units of the combined
// standard error with a verdict. Resumable: each finished run is appended to its point's CSV
// at once, and a run already in the CSV is not run again, so a study can be carried over
// several sessions and machines (docs/performance.md "Sleeping").
//
//   sandpile-sleep-study run --point NAME [--replicas N] [--dir DIR] [--pile-cache DIR]
//                            [--duration D] [--transient D] [--first R] [--setting S]...
//     (awake and each --setting, default: the defaults; docs/sleeping.md "Frontier")
//   sandpile-sleep-study report [--dir DIR] [--out FILE]
//
// Points: w20_T80, w80_T80, w80_T2, w160_T5 (H = 20), w30_T2_3d, w30_T80_3d (3D, H' = 30, freezing
// off), and tiny, tiny_3d (test sizes).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sandpile/initial_pile.h"
#include "sandpile/job_pipeline.h"
#include "sleep_study.h"

using namespace sandpile;
using namespace sandpile::sleep_study;
namespace fs = std::filesystem;

namespace {

JobConfig configOf(const Point& pt, const Setting& setting, std::uint64_t seed, double duration, double transient) {
  JobConfig c = paperDefaults(pt.dimension);
  if (pt.dimension == 3) c.scene.effects.freezing = false;
  c.scene.table_width = pt.width;
  c.scene.feed.height = pt.height;
  c.scene.feed.interval = pt.interval;
  c.scene.effects.sleeping = setting.apply != nullptr;
  if (setting.apply) setting.apply(c.scene.sleeping);
  c.run.duration = duration;
  c.run.transient = transient;
  c.run.seed = seed;
  c.analysis.spectrum.segment_length = duration;  // one segment per replica
  return c;
}

double nanIfMissing(const std::optional<PowerLawFit>& f) { return f ? f->value : std::nan(""); }

// The first study's files (docs/sleeping/POINT.csv) have a 0/1 `sleeping` column; the
// frontier's (docs/sleeping/frontier/POINT.csv) a `setting` name.
std::string csvHeader(const Point& pt) {
  std::string h = "replica,seed,setting,duration,wall_seconds,asleep_fraction,jumped_fraction";
  for (const auto& m : metricsOf(pt)) h += "," + m;
  return h;
}

// Runs one replica; the CSV row.
std::string runReplica(const Point& pt, int replica, const Setting& setting, double duration, double transient,
                       const std::string& pileCache) {
  const std::uint64_t seed = 1000 + static_cast<std::uint64_t>(replica);
  const JobConfig c = configOf(pt, setting, seed, duration, transient);
  JobHooks hooks;
  hooks.pile_cache = pileCache;
  // The pile first, untimed: the first setting of a replica to run would otherwise pay its
  // build (rows written before 2026-12-25 10:20 UTC have it in the awake arm's wall time).
  if (!pileCache.empty()) PileCache(pileCache).get(c);
  const auto t0 = std::chrono::steady_clock::now();
  const JobRun run = runJob(c, hooks);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (run.outcome != JobRun::Outcome::Finished) throw std::runtime_error("replica failed: " + run.failure);
  const JobAnalysis& a = run.analysis;
  const SleepStats& z = run.simulation->sleepStats();
  double kMean = 0, active = 0;
  for (const std::int8_t k : a.K) kMean += k;
  kMean = a.K.empty() ? std::nan("") : kMean / static_cast<double>(a.K.size());
  const Series& series = run.simulation->series();
  // k_l and k_r are observed where the scene asks for them (the 2D paper's; not the 3D one's).
  const auto* kl = series.find("k_l");
  const auto* kr = series.find("k_r");
  const std::size_t samples = kl && kr ? std::min(kl->values.size(), kr->values.size()) : 0;
  for (std::size_t k = 0; k < samples; ++k) active += std::max(kl->values[k], kr->values[k]) > c.analysis.avalanche.k_a;
  active = samples == 0 ? std::nan("") : active / static_cast<double>(samples);
  std::vector<double> values = {nanIfMissing(a.alpha),
                           nanIfMissing(a.alpha_K),
                           a.T_a ? a.T_a->value : std::nan(""),
                           a.f_w ? a.f_w->mean_std : std::nan(""),
                           active,
                           kMean,
                           a.modes ? a.modes->fraction_left : std::nan(""),
                           a.modes ? a.modes->fraction_right : std::nan(""),
                           a.modes ? a.modes->fraction_competitive : std::nan("")};
  if (pt.dimension == 3) values.insert(values.end(), {nanIfMissing(a.alpha_phi), nanIfMissing(a.alpha_theta)});
  std::ostringstream row;
  row.precision(10);
  row << replica << ',' << seed << ',' << setting.name << ',' << duration << ',' << wall << ','
      << (z.particle_steps ? static_cast<double>(z.asleep_particle_steps) / static_cast<double>(z.particle_steps) : 0.0)
      << ','
      << (run.simulation->stepCount() ? static_cast<double>(z.skipped_steps) / static_cast<double>(run.simulation->stepCount())
                                      : 0.0);
  for (const double v : values) row << ',' << v;
  return row.str();
}

int runCommand(const Point& pt, int first, int replicas, const fs::path& dir, const std::string& cache,
               double duration, double transient, const std::vector<const Setting*>& settings) {
  fs::create_directories(dir);
  const fs::path file = dir / (pt.name + ".csv");
  std::set<std::pair<int, std::string>> done;
  for (const Row& r : readRows(file)) done.insert({r.replica, r.setting});
  const bool fresh = !fs::exists(file) || fs::file_size(file) == 0;
  std::ofstream out(file, std::ios::app);
  if (fresh)
    out << "# sandpile-sleep-study point " << pt.name << ": w = " << pt.width << ", H = " << pt.height
        << ", T = " << pt.interval << (pt.dimension == 3 ? ", 3D, paper parameters, freezing off" : ", paper parameters")
        << ", seed 1000 + replica\n"
        << csvHeader(pt) << "\n";
  for (int r = first; r < replicas; ++r)
    for (const Setting* s : settings) {
      if (done.count({r, s->name})) continue;
      const std::string row = runReplica(pt, r, *s, duration, transient, cache);
      out << row << "\n" << std::flush;
      std::printf("%s replica %d %s: %s\n", pt.name.c_str(), r, s->name.c_str(), row.c_str());
      std::fflush(stdout);
    }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: sandpile-sleep-study run --point NAME [--replicas N] [--dir DIR] [--pile-cache DIR]\n"
                         "                            [--duration D] [--transient D] [--first R] [--setting S]...\n"
                         "       sandpile-sleep-study report [--dir DIR] [--out FILE]\n");
    return 2;
  }
  const std::string command = argv[1];
  std::string point, cache = "var/piles";
  fs::path dir = "docs/sleeping", out;
  int replicas = 10, first = 0;  // replicas [first, replicas): two processes can share a point
  double duration = -1, transient = -1;
  std::vector<const Setting*> settings = {&kSettings[0]};  // awake, always
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--point") point = v;
    else if (a == "--replicas") replicas = std::stoi(v);
    else if (a == "--first") first = std::max(0, std::stoi(v));
    else if (a == "--dir") dir = v;
    else if (a == "--pile-cache") cache = v;
    else if (a == "--out") out = v;
    else if (a == "--duration") duration = std::stod(v);
    else if (a == "--transient") transient = std::stod(v);
    else if (a == "--setting") {
      const Setting* s = settingOf(v);
      if (!s || !s->apply) {
        std::fprintf(stderr, "unknown setting %s (settings:", v.c_str());
        for (const Setting& k : kSettings)
          if (k.apply) std::fprintf(stderr, " %s", k.name.c_str());
        std::fprintf(stderr, ")\n");
        return 2;
      }
      settings.push_back(s);
    }
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (command == "report") return reportCommand(dir, out);
  if (command != "run") return 2;
  for (const Point& pt : kPoints)
    if (pt.name == point)
      return runCommand(pt, first, replicas, dir, cache, duration > 0 ? duration : pt.duration,
                        transient >= 0 ? transient : pt.transient,
                        settings.size() > 1 ? settings : std::vector<const Setting*>{&kSettings[0], &kSettings[1]});
  std::fprintf(stderr, "unknown point %s\n", point.c_str());
  return 2;
}
