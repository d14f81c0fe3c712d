// sandpile-sleep-study report: docs/sleeping.md from the committed CSVs (sleep_study.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sleep_study.h"

namespace fs = std::filesystem;

namespace sandpile::sleep_study {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
  return cells;
}

std::vector<Row> readRows(const fs::path& file) {
  std::vector<Row> rows;
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> names;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = splitCsv(line);
    if (names.empty()) {
      names = cells;
      continue;
    }
    if (cells.size() != names.size()) continue;  // a row cut by a kill: run again
    Row r;
    r.replica = std::stoi(cells[0]);
    const bool old = names[2] == "sleeping";
    r.setting = old && cells[2] == "1" ? "default" : old && cells[2] == "0" ? "awake" : cells[2];
    r.sleeping = r.setting != "awake";
    r.duration = std::stod(cells[3]);
    r.wall = std::stod(cells[4]);
    for (std::size_t k = 5; k < cells.size(); ++k) r.v[names[k]] = std::stod(cells[k]);
    rows.push_back(r);
  }
  return rows;
}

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

namespace {

// Standard deviation of the finite values (NaN with fewer than two).
double spread(const std::vector<double>& xs) {
  const Pooled p = pool(xs);
  return p.n > 1 ? p.se * std::sqrt(static_cast<double>(p.n)) : std::nan("");
}

// The shift each frontier quantity must be able to show (issue 30): 3 % of the awake mean for
// T_a, f(w) and the active fraction, 0.05 for the exponents and for K_mean.
double shiftToSee(const std::string& m, double awakeMean) {
  if (m == "alpha" || m == "alpha_K" || m == "K_mean" || m == "alpha_phi" || m == "alpha_theta") return 0.05;
  return 0.03 * std::abs(awakeMean);
}

// The mechanism runs (sandpile-sleep-drops --csv, docs/sleeping/drops/*.csv): per arm, the mean
// over drops of (arm - awake) on the same pile, its standard error over the drops, in % of the
// awake mean, and z.
std::string dropsSection(const fs::path& dir) {
  std::ostringstream md;
  if (!fs::exists(dir)) return "";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  char buf[512];
  for (const fs::path& f : files) {
    std::ifstream in(f);
    std::string line, title;
    std::vector<std::string> names;
    std::map<int, std::map<std::string, std::vector<double>>> byDrop;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (line[0] == '#') {
        if (title.empty()) title = line.substr(line.find_first_not_of("# "));
        continue;
      }
      const std::vector<std::string> cells = splitCsv(line);
      if (names.empty()) {
        names = cells;
        continue;
      }
      if (cells.size() != names.size()) continue;
      std::vector<double> v;
      for (std::size_t k = 2; k < cells.size(); ++k) v.push_back(std::stod(cells[k]));
      byDrop[std::stoi(cells[0])][cells[1]] = v;
    }
    std::set<std::string> arms;
    for (const auto& [k, a] : byDrop)
      for (const auto& [name, v] : a) arms.insert(name);
    std::vector<int> complete;
    for (const auto& [k, a] : byDrop)
      if (a.size() == arms.size() && a.count("awake")) complete.push_back(k);
    if (complete.size() < 2 || names.size() < 3) continue;
    md << "\n`" << f.filename().string() << "` (" << title << "), " << complete.size()
       << " drops; awake means:";
    for (std::size_t m = 2; m < names.size(); ++m) {
      double s = 0;
      for (const int k : complete) s += byDrop[k]["awake"][m - 2];
      std::snprintf(buf, sizeof buf, "%s %s %.4g", m == 2 ? "" : ",", names[m].c_str(), s / static_cast<double>(complete.size()));
      md << buf;
    }
    md << ". Arm - awake per drop, mean ± s.e. over the drops [% of the awake mean] (z):\n\n| arm |";
    for (std::size_t m = 2; m < names.size(); ++m) md << ' ' << names[m] << " |";
    md << "\n|---|";
    for (std::size_t m = 2; m < names.size(); ++m) md << "---|";
    md << '\n';
    for (const std::string& arm : arms) {
      if (arm == "awake") continue;
      md << "| " << arm << " |";
      for (std::size_t m = 2; m < names.size(); ++m) {
        std::vector<double> d;
        double ref = 0;
        for (const int k : complete) {
          d.push_back(byDrop[k][arm][m - 2] - byDrop[k]["awake"][m - 2]);
          ref += byDrop[k]["awake"][m - 2];
        }
        ref /= static_cast<double>(complete.size());
        const Pooled p = pool(d);
        std::snprintf(buf, sizeof buf, " %+.2g ± %.2g [%+.1f ± %.1f %%] (%+.1f) |", p.mean, p.se,
                      ref != 0 ? 100 * p.mean / ref : 0.0, ref != 0 ? 100 * p.se / std::abs(ref) : 0.0,
                      p.se > 0 ? p.mean / p.se : 0.0);
        md << buf;
      }
      md << '\n';
    }
  }
  return md.str();
}

// The frontier (docs/sleeping/frontier/POINT.csv): every setting against awake, per quantity, at
// the power the replicas give, with the rule stated in the section's header.
std::string frontierSection(const fs::path& dir) {
  std::ostringstream md, speed;
  if (!fs::exists(dir)) return "";
  char buf[768];
  const std::vector<std::string> quantities = {"alpha", "alpha_K", "T_a", "f_w", "active", "K_mean"};
  md << "| point | quantity | setting | awake (n) | setting (n) | shift [z] | shift to see | n per arm to see it | verdict |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  speed << "| point | setting | replicas in both | awake [s] | setting [s] | speed-up | particle-time asleep |\n"
        << "|---|---|---|---|---|---|---|\n";
  for (const Point& pt : kPoints) {
    const fs::path file = dir / (pt.name + ".csv");
    if (!fs::exists(file)) continue;
    const std::vector<Row> rows = readRows(file);
    std::map<std::string, std::map<int, const Row*>> by;
    for (const Row& r : rows) by[r.setting][r.replica] = &r;
    if (!by.count("awake")) continue;
    const auto& awake = by["awake"];
    for (const Setting& s : kSettings) {
      if (s.apply == nullptr || !by.count(s.name)) continue;
      const auto& mine = by[s.name];
      double aw = 0, sw = 0;
      int both = 0;
      std::vector<double> asleep;
      for (const auto& [rep, r] : mine) {
        asleep.push_back(r->v.at("asleep_fraction"));
        if (!awake.count(rep)) continue;
        aw += awake.at(rep)->wall;
        sw += r->wall;
        ++both;
      }
      std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.0f | %.0f | %.2f | %.1f %% |\n", pt.name.c_str(), s.name.c_str(),
                    both, aw, sw, sw > 0 ? aw / sw : std::nan(""), 100 * pool(asleep).mean);
      speed << buf;
      std::vector<std::string> measured = quantities;
      if (pt.dimension == 3) measured.insert(measured.end(), kMetrics3D.begin(), kMetrics3D.end());
      for (const std::string& m : measured) {
        std::vector<double> a, x;
        for (const auto& [rep, r] : awake) a.push_back(r->v.at(m));
        for (const auto& [rep, r] : mine) x.push_back(r->v.at(m));
        const Pooled pa = pool(a), px = pool(x);
        const double se = std::sqrt(pa.se * pa.se + px.se * px.se), z = (px.mean - pa.mean) / se;
        const double delta = shiftToSee(m, pa.mean);
        const double sa = spread(a), sx = spread(x);
        const double need = std::ceil(8 * (sa * sa + sx * sx) / 2 / (delta * delta));
        const bool power = 2 * se <= delta;
        const char* verdict = !std::isfinite(z)      ? "not enough data"
                              : std::abs(z) >= 2     ? "shifts"
                              : power && std::abs(z) < 1 ? "free"
                              : power                ? "undecided (between 1 and 2)"
                                                     : "undecided (power short)";
        std::snprintf(buf, sizeof buf, "| %s | %s | %s | %.4g ± %.2g (%d) | %.4g ± %.2g (%d) | %+.3g [%+.2f] | %.2g | %.0f | %s |\n",
                      pt.name.c_str(), m.c_str(), s.name.c_str(), pa.mean, pa.se, pa.n, px.mean, px.se, px.n,
                      px.mean - pa.mean, z, delta, need, verdict);
        md << buf;
      }
    }
  }
  return md.str() +
         "\nSpeed (wall time of the replicas run in both, one core each, the machine shared; the rows\n"
         "written before 2026-12-25 10:20 UTC, all of w20_T80, w80_T80 and w160_T5's replica 0, have\n"
         "the replica's pile build in the awake arm's time where the pile cache was cold, a settle of\n"
         "150 time units against 4500 run, so their speed-ups read up to about 5 % high):\n\n" +
         speed.str();
}

}  // namespace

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
     << "state the exact tie the paper describes, where awake runs have noise. (This first study's\n"
     << "K_mean is from before K took the tie tolerance k_eq, docs/analysis.md; the frontier's is\n"
     << "with it: there awake K_mean still differs, because an awake pile creeps with energies\n"
     << "above k_eq between drops, the slow tail of \"Mechanism\", which sleeping stops.)\n\n"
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
    if (!fs::exists(file) || pt.name.rfind("tiny", 0) == 0) continue;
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
    md << "\nWhere the shorter avalanches come from is measured drop by drop in \"Mechanism\" below, and\n"
          "what each setting costs with more replicas of twice the length in \"Frontier\".\n";
  md << "\nWall time of the replicas run in both arms (one core each, the machine shared):\n\n"
     << "| point | replicas | awake [s] | sleeping [s] | speed-up | particle-time asleep | time jumped |\n"
     << "|---|---|---|---|---|---|---|\n"
     << speed.str();
  md << "\n## Mechanism: single drops on the same pile\n\n"
     << "`sandpile-sleep-drops` copies an awake pile before each of K drops into one run per arm,\n"
     << "gives each the same drop at t = T and pairs the arms drop by drop over [T, 2T): `active`,\n"
     << "the time with max(k_l, k_r) > k_a (what T_a and the active fraction are made of); `runs`,\n"
     << "its active runs; `energy`, the integral of k_l + k_r; `tail`, the last time max(k_l,\n"
     << "k_r) is above 1e-3 k_a (the slow tail); `moved`, grains displaced by more than 0.05 d;\n"
     << "`removed`, grains fallen off. The arms: `default` (wake_hops 1), `hops3`, `hops10`,\n"
     << "`island` (wake_hops 0), `slow` (speed 0.001), `long` (rest_time 4), `force`/`force01`\n"
     << "(wake_force 0.05/0.01), and their combinations named so. Reproduce:\n\n"
     << "    build/bin/sandpile-sleep-drops --scene w20_T80 --drops 600 --warmup 3 --pile-cache var/piles \\\n"
     << "        --arm default --arm island ... --csv docs/sleeping/drops/FILE.csv\n"
     << dropsSection(dir / "drops")
     << "\nHow to read them (the hypotheses of issue 30, each with the arm that would remove it):\n\n"
     << "- *The slow tail falls asleep* (a grain slower than `speed` for `rest_time` stops): `slow`,\n"
     << "  `long`. The `tail` column is where it shows: every arm at speed 0.01 ends the energy above\n"
     << "  1e-3 k_a sooner, a creep of many grains below the rest speed that goes on for tens of time\n"
     << "  units after the avalanche proper; speed 0.001 shortens the cut but does not remove it.\n"
     << "  The creep is below k_a: `active` (what T_a and the active fraction are made of) barely\n"
     << "  sees it, K does (at rest awake K is decided by the creep's side, asleep it is -1).\n"
     << "- *A sleeper pushed by a slower grain is not woken and acts as a wall*: `force`, `force01`\n"
     << "  (a force change of 0.05 or 0.01 m g wakes). A more sensitive force test brings `active`,\n"
     << "  `energy` and `removed` no closer to awake (at w = 20 further), so the force threshold is\n"
     << "  not the cause.\n"
     << "- *Waking only the touching sleepers truncates a chain*: `hops3`, `hops10`, `island`. The\n"
     << "  `moved` column is where it shows: the one-hop default moves fewer grains per drop than\n"
     << "  awake, the deeper wakes less so (at w = 80 with errors as large as the gain), and with\n"
     << "  speed 0.001 and three hops (`slow_hops3`) the count is the awake one within its error at\n"
     << "  both widths.\n\n"
     << "The cost side of each arm (the drops do not time it) is in the frontier's speed table and\n"
     << "docs/performance.md; speed 0.001 keeps three to five times more of the pile awake at\n"
     << "(160, 20, 5), which is why it is the frontier's `strict` setting and not its default.\n";
  const std::string frontier = frontierSection(dir / "frontier");
  if (!frontier.empty())
    md << "\n## Frontier\n\n"
       << "Settings fixed before the runs (sandpile-sleep-study's table): `default` (speed 0.01,\n"
       << "rest_time 1, wake_force 1, wake_hops 1), `hops3` (wake_hops 3), `island` (wake_hops 0),\n"
       << "`strict` (speed 0.001, wake_hops 3), `loose` (speed 0.02, rest_time 0.5), `slip2`\n"
       << "(rest_measure slip, force_steps 2: the 3D rest criterion; the 3D points w30_T2_3d and\n"
       << "w30_T80_3d are (w, H', T) with the 3D paper's parameters and freezing off in both arms, and\n"
       << "add alpha_phi and alpha_theta, 0.05 to see, to the quantities); replica r has seed\n"
       << "1000 + r in every setting (the same initial pile); errors are standard errors over the\n"
       << "replicas. The rule, fixed before the data: the shift to see is 3 % of the awake mean for\n"
       << "T_a, f_w and active, 0.05 for alpha, alpha_K and K_mean (K with the tie tolerance k_eq,\n"
       << "docs/analysis.md); the test has the power when two combined errors are at most that\n"
       << "shift; a setting is *free* for a quantity when it has the power and the shift is within\n"
       << "one combined error, *shifts* when it is beyond two, else *undecided*. `n per arm to see\n"
       << "it` is 8 s^2 / shift^2 (s^2 the mean of the two arms' variances between replicas): the\n"
       << "replicas per arm at which two combined errors equal the shift. Reproduce (resumable):\n\n"
       << "    build/bin/sandpile-sleep-study run --point w20_T80 --replicas 30 --duration 4000 \\\n"
       << "        --dir docs/sleeping/frontier --setting default --setting hops3 ... --pile-cache var/piles\n\n"
       << frontier;
  if (outFile.empty()) {
    std::fputs(md.str().c_str(), stdout);
  } else {
    std::ofstream(outFile) << md.str();
  }
  return 0;
}

}  // namespace sandpile::sleep_study
