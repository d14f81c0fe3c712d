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
//                            [--duration D] [--transient D] [--first R]
//   sandpile-sleep-study report [--dir DIR] [--out FILE]
//
// Points: w20_T80, w80_T80, w80_T2, w160_T5 (H = 20), and tiny (w = 12, T = 20, a test size).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sandpile/initial_pile.h"
#include "sandpile/job_pipeline.h"

using namespace sandpile;
namespace fs = std::filesystem;

namespace {

struct Point {
  std::string name;
  double width, height, interval, duration, transient;
};

const std::vector<Point> kPoints = {
    {"w20_T80", 20, 20, 80, 2000, 500}, {"w80_T80", 80, 20, 80, 2000, 500},
    {"w80_T2", 80, 20, 2, 2000, 500},   {"w160_T5", 160, 20, 5, 2000, 500},
    {"tiny", 12, 20, 20, 300, 50},
};

// The measured quantities, in CSV order.
// active: the fraction of samples with max(k_l, k_r) > k_a (the avalanche activity T_a is
// made of); K_mean: the mean of K = sign(k_r - k_l) (paper eq. K), which at rest is decided by
// whatever energy is left (exactly none asleep).
const std::vector<std::string> kMetrics = {"alpha",     "alpha_K",   "T_a",        "f_w",
                                           "active",    "K_mean",    "mode_left",  "mode_right",
                                           "mode_competitive"};

JobConfig configOf(const Point& pt, bool sleeping, std::uint64_t seed, double duration, double transient) {
  JobConfig c = paperDefaults(2);
  c.scene.table_width = pt.width;
  c.scene.feed.height = pt.height;
  c.scene.feed.interval = pt.interval;
  c.scene.effects.sleeping = sleeping;
  c.run.duration = duration;
  c.run.transient = transient;
  c.run.seed = seed;
  c.analysis.spectrum.segment_length = duration;  // one segment per replica
  return c;
}

double nanIfMissing(const std::optional<PowerLawFit>& f) { return f ? f->value : std::nan(""); }

std::string csvHeader() {
  std::string h = "replica,seed,sleeping,duration,wall_seconds,asleep_fraction,jumped_fraction";
  for (const auto& m : kMetrics) h += "," + m;
  return h;
}

// Runs one replica; the CSV row.
std::string runReplica(const Point& pt, int replica, bool sleeping, double duration, double transient,
                       const std::string& pileCache) {
  const std::uint64_t seed = 1000 + static_cast<std::uint64_t>(replica);
  const JobConfig c = configOf(pt, sleeping, seed, duration, transient);
  JobHooks hooks;
  hooks.pile_cache = pileCache;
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
  const auto& kl = series.find("k_l")->values;
  const auto& kr = series.find("k_r")->values;
  for (std::size_t k = 0; k < kl.size(); ++k) active += std::max(kl[k], kr[k]) > c.analysis.avalanche.k_a;
  active = kl.empty() ? std::nan("") : active / static_cast<double>(kl.size());
  const double values[] = {nanIfMissing(a.alpha),
                           nanIfMissing(a.alpha_K),
                           a.T_a ? a.T_a->value : std::nan(""),
                           a.f_w ? a.f_w->mean_std : std::nan(""),
                           active,
                           kMean,
                           a.modes ? a.modes->fraction_left : std::nan(""),
                           a.modes ? a.modes->fraction_right : std::nan(""),
                           a.modes ? a.modes->fraction_competitive : std::nan("")};
  std::ostringstream row;
  row.precision(10);
  row << replica << ',' << seed << ',' << (sleeping ? 1 : 0) << ',' << duration << ',' << wall << ','
      << (z.particle_steps ? static_cast<double>(z.asleep_particle_steps) / static_cast<double>(z.particle_steps) : 0.0)
      << ','
      << (run.simulation->stepCount() ? static_cast<double>(z.skipped_steps) / static_cast<double>(run.simulation->stepCount())
                                      : 0.0);
  for (const double v : values) row << ',' << v;
  return row.str();
}

struct Row {
  int replica;
  bool sleeping;
  double wall;
  std::map<std::string, double> v;
};

std::vector<Row> readRows(const fs::path& file) {
  std::vector<Row> rows;
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> names;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (names.empty()) {
      names = cells;
      continue;
    }
    if (cells.size() != names.size()) continue;  // a row cut by a kill: run again
    Row r;
    r.replica = std::stoi(cells[0]);
    r.sleeping = cells[2] == "1";
    r.wall = std::stod(cells[4]);
    for (std::size_t k = 5; k < cells.size(); ++k) r.v[names[k]] = std::stod(cells[k]);
    rows.push_back(r);
  }
  return rows;
}

struct Pooled {
  double mean = std::nan(""), se = std::nan("");
  int n = 0;
};
Pooled pool(const std::vector<double>& xs) {
  Pooled p;
  double s = 0, s2 = 0;
  for (double x : xs)
    if (std::isfinite(x)) {
      s += x;
      s2 += x * x;
      ++p.n;
    }
  if (p.n == 0) return p;
  p.mean = s / p.n;
  if (p.n > 1) p.se = std::sqrt(std::max(0.0, (s2 - p.n * p.mean * p.mean) / (p.n - 1)) / p.n);
  return p;
}

int runCommand(const Point& pt, int first, int replicas, const fs::path& dir, const std::string& cache,
               double duration, double transient) {
  fs::create_directories(dir);
  const fs::path file = dir / (pt.name + ".csv");
  std::set<std::pair<int, bool>> done;
  for (const Row& r : readRows(file)) done.insert({r.replica, r.sleeping});
  const bool fresh = !fs::exists(file) || fs::file_size(file) == 0;
  std::ofstream out(file, std::ios::app);
  if (fresh)
    out << "# sandpile-sleep-study point " << pt.name << ": w = " << pt.width << ", H = " << pt.height
        << ", T = " << pt.interval << ", paper parameters, seed 1000 + replica\n"
        << csvHeader() << "\n";
  for (int r = first; r < replicas; ++r)
    for (const bool sleeping : {false, true}) {
      if (done.count({r, sleeping})) continue;
      const std::string row = runReplica(pt, r, sleeping, duration, transient, cache);
      out << row << "\n" << std::flush;
      std::printf("%s replica %d %s: %s\n", pt.name.c_str(), r, sleeping ? "sleeping" : "awake", row.c_str());
      std::fflush(stdout);
    }
  return 0;
}

int reportCommand(const fs::path& dir, const fs::path& outFile) {
  std::ostringstream md;
  md << "<!-- generated by `sandpile-sleep-study report` from " << dir.string()
     << "/*.csv; do not edit -->\n"
     << "# Sleeping: what it costs in accuracy\n\n"
     << "Each point (w, H, T) runs replicas with the paper's parameters always awake and with\n"
     << "`scene.effects.sleeping` at its defaults (docs/model.md \"Sleeping\"), replica r with seed\n"
     << "1000 + r in both arms (so the same initial pile), 2000 time units after a transient of 500,\n"
     << "sampled every 0.1, one spectrum segment per replica, fit 5e-4 < f < 1e-2. Per quantity:\n"
     << "the mean over replicas and its standard error in each arm, their difference in units of\n"
     << "the combined standard error, and the verdict (agrees: |difference| < 2). `active` is the\n"
     << "fraction of samples with max(k_l, k_r) > k_a (what T_a is made of); `K_mean` the mean of\n"
     << "K = sign(k_r - k_l) (paper eq. K), which at rest is decided by whatever energy is left:\n"
     << "awake, residual energies of 1e-25 to 1e-23 m g d (quartiles at (20, 20, 80)) decide it at random; asleep, k_l =\n"
     << "k_r = 0 exactly and eq. K, which has no tie, gives -1 (K = 1 only if k_l < k_r). The paper's\n"
     << "K' (eq. newK) is 0 at a tie, \"needed in the case where T is large\": sleeping makes the rest\n"
     << "state the exact tie the paper describes, where awake runs have noise.\n\n"
     << "Reproduce (each run appends to docs/sleeping/POINT.csv and skips what is there):\n\n"
     << "    build/bin/sandpile-sleep-study run --point w20_T80 --replicas 10 --pile-cache var/piles\n"
     << "    build/bin/sandpile-sleep-study report --out docs/sleeping.md\n\n";
  md << "| point | quantity | awake (n) | sleeping (n) | difference / combined s.e. | verdict |\n";
  md << "|---|---|---|---|---|---|\n";
  char buf[512];
  std::ostringstream speed;
  std::vector<std::string> differs, agrees;
  std::map<std::string, std::vector<double>> zOf;  // per quantity, each point's z
  std::vector<std::string> combinedDiffers;
  for (const Point& pt : kPoints) {
    const fs::path file = dir / (pt.name + ".csv");
    if (!fs::exists(file) || pt.name == "tiny") continue;
    const std::vector<Row> rows = readRows(file);
    std::map<int, double> awakeWall, sleepWall;
    for (const Row& r : rows) (r.sleeping ? sleepWall : awakeWall)[r.replica] = r.wall;
    double aw = 0, sw = 0;
    int pairs = 0;
    for (const auto& [rep, w] : awakeWall)
      if (sleepWall.count(rep)) {
        aw += w;
        sw += sleepWall[rep];
        ++pairs;
      }
    std::vector<double> asleepShare, jumped;
    for (const Row& r : rows)
      if (r.sleeping) {
        asleepShare.push_back(r.v.at("asleep_fraction"));
        jumped.push_back(r.v.at("jumped_fraction"));
      }
    std::snprintf(buf, sizeof buf, "| %s | %d | %.0f | %.0f | %.2f | %.1f %% | %.1f %% |\n", pt.name.c_str(), pairs,
                  aw, sw, sw > 0 ? aw / sw : std::nan(""), 100 * pool(asleepShare).mean, 100 * pool(jumped).mean);
    speed << buf;
    for (const std::string& m : kMetrics) {
      std::vector<double> a, s;
      for (const Row& r : rows) (r.sleeping ? s : a).push_back(r.v.at(m));
      const Pooled pa = pool(a), ps = pool(s);
      const double se = std::sqrt(pa.se * pa.se + ps.se * ps.se);
      const double z = (ps.mean - pa.mean) / se;
      const char* verdict = !std::isfinite(z) ? "not enough data" : std::abs(z) < 2 ? "agrees" : "differs";
      if (std::isfinite(z)) {
        (std::abs(z) < 2 ? agrees : differs).push_back(pt.name + " " + m);
        zOf[m].push_back(z);
      }
      std::snprintf(buf, sizeof buf, "| %s | %s | %.4g ± %.2g (%d) | %.4g ± %.2g (%d) | %+.2f | %s |\n",
                    pt.name.c_str(), m.c_str(), pa.mean, pa.se, pa.n, ps.mean, ps.se, ps.n, z, verdict);
      md << buf;
    }
  }
  // One point's |z| > 2 happens by chance once in twenty comparisons; a shift of the same sign
  // at every point does not: Stouffer's combination, sum z / sqrt(n).
  md << "\nAcross the points (Stouffer's combined z = sum of the points' z / sqrt(points); with "
     << agrees.size() + differs.size() << " comparisons, about " << std::lround(0.05 * static_cast<double>(agrees.size() + differs.size()))
     << " single ones beyond 2 are expected by chance, a shift of the same sign at every point is not):\n\n"
     << "| quantity | z at each point | combined z | verdict |\n|---|---|---|---|\n";
  for (const std::string& m : kMetrics) {
    const auto it = zOf.find(m);
    if (it == zOf.end()) continue;
    double sum = 0;
    std::string each;
    for (const double z : it->second) {
      sum += z;
      std::snprintf(buf, sizeof buf, "%s%+.2f", each.empty() ? "" : ", ", z);
      each += buf;
    }
    const double combined = sum / std::sqrt(static_cast<double>(it->second.size()));
    std::snprintf(buf, sizeof buf, "| %s | %s | %+.2f | %s |\n", m.c_str(), each.c_str(), combined,
                  std::abs(combined) < 2 ? "agrees" : "differs");
    md << buf;
    if (std::abs(combined) >= 2) combinedDiffers.push_back(m);
  }
  md << "\n**Verdict.** " << agrees.size() << " of " << agrees.size() + differs.size()
     << " comparisons at single points agree within two combined standard errors";
  for (std::size_t k = 0; k < differs.size(); ++k) md << (k ? ", " : "; beyond: ") << differs[k];
  md << ". Combined across the points, ";
  if (combinedDiffers.empty()) md << "no quantity differs";
  for (std::size_t k = 0; k < combinedDiffers.size(); ++k) md << (k ? ", " : "") << combinedDiffers[k];
  md << (combinedDiffers.empty() ? "" : combinedDiffers.size() == 1 ? " differs" : " differ") << ". "
     << (differs.empty() && combinedDiffers.empty()
             ? "Sleeping changes none of the measured quantities beyond its error bars."
             : "Sleeping at its defaults is therefore not part of the `fast` preset (nor of any preset): a user "
               "who turns it on trades these quantities for speed, knowingly.")
     << " Quantities that are the same in every replica of both arms (mode fractions when the mode window of\n"
        "50 T is longer than the series) have no standard error: \"not enough data\".\n";
  if (std::find(combinedDiffers.begin(), combinedDiffers.end(), "T_a") != combinedDiffers.end())
    md << "\nA likely cause of shorter avalanches (not yet tested): a grain slower than `sleeping.speed` for\n"
          "`rest_time` falls asleep with its remaining energy removed, so an avalanche's slow tail ends\n"
          "sooner than awake; a run of this study with `speed` 0.001 or `rest_time` 3 would tell.\n";
  md << "\nWall time of the replicas run in both arms (one core each, the machine shared):\n\n"
     << "| point | replicas | awake [s] | sleeping [s] | speed-up | particle-time asleep | time jumped |\n"
     << "|---|---|---|---|---|---|---|\n"
     << speed.str();
  if (outFile.empty()) {
    std::fputs(md.str().c_str(), stdout);
  } else {
    std::ofstream(outFile) << md.str();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: sandpile-sleep-study run --point NAME [--replicas N] [--dir DIR] [--pile-cache DIR]\n"
                         "                            [--duration D] [--transient D] [--first R]\n"
                         "       sandpile-sleep-study report [--dir DIR] [--out FILE]\n");
    return 2;
  }
  const std::string command = argv[1];
  std::string point, cache = "var/piles";
  fs::path dir = "docs/sleeping", out;
  int replicas = 10, first = 0;  // replicas [first, replicas): two processes can share a point
  double duration = -1, transient = -1;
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
                        transient >= 0 ? transient : pt.transient);
  std::fprintf(stderr, "unknown point %s\n", point.c_str());
  return 2;
}
