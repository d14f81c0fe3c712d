// The report's avalanche time scales and surface states: T_a and f(w) at T = 80 (§5.1, Fig.
// SD), the pile's state at large T, and k_l of solid- and fluid-like surfaces (Figs. klw160,
// klw020). Parts: a2d-* (their T = 80 points), fw-* (long series for f(w)), pile-state-* (the
// same point from a lattice heap and from a fed pile), klw-T5.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include "sandpile/replicas.h"
#include "study_parts.h"
#include "svg_plot.h"

namespace sandpile::study {
namespace {

// A row's run.sample_interval: its grid value, else the base spec's, else the job spec's
// default, 0.1 (engine/include/sandpile/config.h, RunConfig).
double sampleInterval(const Part& p, const CsvTable& table, std::size_t row) {
  const double v = p.value(table, row, "run.sample_interval");
  return std::isfinite(v) ? v : 0.1;
}

// The largest |z| between any two of the measures; NaN when any pair has no z (an error missing).
double largestPairZ(const std::vector<Measure>& m) {
  double z = 0;
  for (std::size_t a = 0; a < m.size(); ++a)
    for (std::size_t b = a + 1; b < m.size(); ++b) {
      const double ab = std::abs(zScore(m[a], m[b]));
      if (!std::isfinite(ab)) return std::nan("");
      z = std::max(z, ab);
    }
  return z;
}

// The pooled mean duration sum(D) / sum(n) of series with n_i runs of total duration D_i, with
// its error between series, as the server pools a sweep point (pooledRatioStdError).
Measure pooledRuns(const std::vector<double>& totals, const std::vector<double>& runs) {
  double D = 0, n = 0;
  for (std::size_t i = 0; i < totals.size(); ++i) D += totals[i], n += runs[i];
  if (!(n > 0)) return {};
  return {D / n, pooledRatioStdError(totals, runs, D / n)};
}

// "depends on w (largest pairwise z = 3.1)", "no significant dependence on w (z = 0.8)", or
// "n/a (an error is missing)".
std::string dependence(double z, const std::string& on) {
  if (!std::isfinite(z)) return "n/a (an error is missing)";
  return (z > 2 ? "depends on " : "no significant dependence on ") + on + " (largest pairwise z = " + num(z, 2) + ")";
}

// Mean and standard error over the series of one width (NaN error with one series).
Measure overSeries(const std::vector<double>& v) {
  double sum = 0, sum2 = 0;
  for (const double x : v) sum += x, sum2 += x * x;
  const double n = static_cast<double>(v.size());
  if (v.empty()) return {};
  return {sum / n, v.size() > 1 ? std::sqrt(std::max(0.0, (sum2 - sum * sum / n) / (n - 1)) / n) : std::nan("")};
}

// The fed children at (w, 20, 80) of the a2d-*, pile-state-*, ta-* and replicate-* parts, by (dt_s, w);
// `names` gets the parts they came from.
struct MakeupAcc { std::vector<double> totals, runs, deflickered, runsPerGrain, activePerGrain, within; };
std::map<std::pair<double, double>, MakeupAcc> fedChildrenAt80(const std::map<std::string, Part>& parts,
                                                               std::set<std::string>& names) {
  std::map<std::pair<double, double>, MakeupAcc> byPoint;  // (dt_s, w)
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "a2d-") && !startsWith(name, "pile-state-") && !startsWith(name, "ta-") &&
        !startsWith(name, "replicate-"))
      continue;
    const double duration = seriesLength(p);
    for (std::size_t r = 0; r < p.children.rows.size(); ++r) {
      const double T = p.value(p.children, r, "scene.feed.interval"), H = p.value(p.children, r, "scene.feed.height");
      const double dt_s = sampleInterval(p, p.children, r);
      const std::string pile = p.textValue(p.children, r, "scene.pile.preparation");
      const double T_a = p.children.number(r, "T_a"), runs = p.children.number(r, "T_a_runs");
      const double w = p.value(p.children, r, "scene.table_width");
      if (T != 80 || H != 20 || pile != "fed" || !std::isfinite(T_a) || !(runs > 0) || !(duration > 0) || !(dt_s > 0) ||
          !std::isfinite(w))
        continue;
      MakeupAcc& a = byPoint[{dt_s, w}];
      const double grains = duration / T;
      a.totals.push_back(T_a * runs);
      a.runs.push_back(runs);
      a.within.push_back(runs * p.children.number(r, "T_a_stderr"));  // its total's error within the series
      a.deflickered.push_back(p.children.number(r, "T_a_deflickered"));
      a.runsPerGrain.push_back(runs / grains);
      a.activePerGrain.push_back(T_a * runs / grains);
      names.insert(name);
    }
  }
  return byPoint;
}

// T_a pooled over the runs of each (dt_s, w) with two series at least: by width, its intervals
// rising, and by interval, its widths rising.
struct PooledT_a {
  std::map<double, std::vector<std::pair<double, Measure>>> byWidth;     // w -> (dt_s, T_a)
  std::map<double, std::vector<std::pair<double, Measure>>> byInterval;  // dt_s -> (w, T_a)
};
PooledT_a pooledT_a(const std::map<std::pair<double, double>, MakeupAcc>& byPoint) {
  PooledT_a out;
  for (const auto& [key, a] : byPoint) {
    if (a.runs.size() < 2) continue;
    const Measure T_a = pooledRuns(a.totals, a.runs);
    out.byWidth[key.second].push_back({key.first, T_a});
    out.byInterval[key.first].push_back({key.second, T_a});
  }
  return out;
}

// T_a pooled over the runs of series i (total duration totals[i] over runs[i] runs): sum / sum,
// its error by the jackknife over the series (study_stats.h), and the error that treats every
// run as independent (within the series) beside it.
struct PooledLifetime {
  RunEstimate between;
  double within_se = std::nan("");
};
PooledLifetime jackknifedRuns(const MakeupAcc& a) {
  double D = 0, n = 0, within = 0;
  for (std::size_t i = 0; i < a.totals.size(); ++i) D += a.totals[i], n += a.runs[i];
  for (std::size_t i = 0; i < a.within.size(); ++i) within += a.within[i] * a.within[i];
  PooledLifetime out;
  if (!(n > 0)) return out;
  out.between = jackknife(a.totals.size(), D / n,
                          [&](std::size_t k) { return (D - a.totals[k]) / (n - a.runs[k]); });
  if (a.within.size() == a.totals.size()) out.within_se = std::sqrt(within) / n;
  return out;
}

std::vector<Finding> timeScaleFindings(const std::map<std::string, Part>& parts) {
  std::string runs;
  double hours = 0;
  std::vector<AlphaPoint> at80;
  for (const AlphaPoint& q : a2dPoints(parts, runs, hours))
    if (q.T == 80) at80.push_back(q);
  std::vector<Finding> out;
  // T_a at (20, 80) at each sample interval measured: every fed child at that point (the a2d-*
  // T = 80 points, the pile-state-* fed rows, the ta-* and replicate-* parts), pooled over their runs with the
  // jackknife's error; at the a2d-* interval, an a2d-* point without children rows stands in
  // with its own error.
  {
    std::set<std::string> names;
    const auto byPoint = fedChildrenAt80(parts, names);
    std::set<std::string> a2dIntervals;
    for (const auto& [name, p] : parts)
      if (startsWith(name, "a2d-"))
        for (std::size_t r = 0; r < p.results.rows.size(); ++r) a2dIntervals.insert(num(sampleInterval(p, p.results, r), 3));
    std::map<double, std::map<double, std::pair<PooledLifetime, int>>> byInterval;  // dt_s -> w -> (T_a, series)
    for (const AlphaPoint& q : at80)
      if (q.T_a.ok() && a2dIntervals.size() == 1)
        byInterval[std::stod(*a2dIntervals.begin())][q.w] = {{RunEstimate{q.T_a.v, q.T_a.se, q.runs}, std::nan("")}, q.runs};
    for (const auto& [key, a] : byPoint)
      if (a.runs.size() >= 2) byInterval[key.first][key.second] = {jackknifedRuns(a), static_cast<int>(a.runs.size())};
    std::string from;
    for (const std::string& n : names) from += (from.empty() ? "`" : ", `") + n + "`";
    if (from.empty()) from = runs;
    // One row per interval measured; the a2d-* parts' 0.1 (the job spec's default) always,
    // "not yet run" when nothing is sampled so.
    std::set<double> intervals = {0.1};
    for (const auto& [dt_s, byW] : byInterval) intervals.insert(dt_s);
    for (const double dt_s : intervals) {
      const std::string key = dt_s == 0.1 ? "ta-5" : "ta-5-dt" + num(dt_s);
      const std::string title = "§5.1: T_a at (H, T) = (20, 80) is around 5.0 for every w (k_a = 0.05), sampled every " + num(dt_s);
      const auto it = byInterval.find(dt_s);
      if (it == byInterval.end()) {
        out.push_back(judged(key, title, "about 5.0, independent of w", "-", "",
                             {VerdictKind::None, {}, {}, "not yet run (fed T = 80 points sampled every " + num(dt_s) + ")"}));
        continue;
      }
      std::string ours;
      std::vector<Verdict> v;
      std::vector<std::string> labels;
      for (const auto& [w, m] : it->second) {
        const RunEstimate& t = m.first.between;
        ours += (ours.empty() ? "" : "; ") + std::string("w = ") + num(w, 4) + ": " + show({t.value, t.se}) +
                withinText(t.se, m.first.within_se) + " [" + std::to_string(m.second) + " series]";
        v.push_back(judge({true, t.value - effect::kT_aValue, t.se, t.runs, effect::kT_aEffect, effect::kT_aTolerance}));
        labels.push_back("w = " + num(w, 4));
      }
      out.push_back(judged(key, title, "about 5.0, independent of w (the paper does not give its sample interval)", ours, from,
                           judgeAll(v, labels)));
    }
  }
  {
    // f(w) grows with the series' length (N_l, N_r drift slowly), so widths are compared
    // within one source only: the long fw-* series when two widths have one, else the a2d-*
    // T = 80 points (series of 1e4). Both are listed, each value with its length. The trend:
    // the slope of log10 f against log10 w over the widths of that source.
    struct Source {
      std::vector<std::pair<double, Measure>> f;  // by w
      std::string text, runs;
      int replicas = 0;
    };
    Source fw, a2d;
    std::set<std::string> fwParts;
    std::vector<const Part*> fwBehind;
    for (const auto& [w, x] : longFw(parts)) {
      if (fwParts.insert(x.part).second) fwBehind.push_back(&parts.at(x.part));
      const int n = parts.at(x.part).replicas();
      fw.replicas = fw.replicas == 0 ? n : std::min(fw.replicas, n);
      fw.f.push_back({w, x.f_w});
      fw.text += (fw.text.empty() ? "" : "; ") + std::string("w = ") + num(w, 4) + ": " + show(x.f_w) + " [series of " +
                 num(x.length, 3) + "]";
    }
    fw.runs = runsOf(fwBehind);
    for (const AlphaPoint& q : at80) {
      a2d.f.push_back({q.w, q.f_w});
      a2d.replicas = a2d.replicas == 0 ? q.runs : std::min(a2d.replicas, q.runs);
      a2d.text += (a2d.text.empty() ? "" : "; ") + std::string("w = ") + num(q.w, 4) + ": " + show(q.f_w) +
                  " [series of " + num(seriesLength(parts.at(q.part)), 3) + "]";
    }
    a2d.runs = runs;
    const Source& used = fw.f.size() >= 2 ? fw : a2d;
    std::vector<double> x, y, se;
    for (const auto& [w, f] : used.f)
      if (f.ok() && f.v > 0 && f.se > 0)
        x.push_back(std::log10(w)), y.push_back(std::log10(f.v)), se.push_back(f.se / (f.v * std::log(10.0)));
    const SlopeFit fit = x.size() >= 2 ? fitSlope(x, y, se) : SlopeFit{};
    std::string ours = fw.text.empty() ? "" : "long series (fw-*): " + fw.text;
    if (!a2d.text.empty()) ours += (ours.empty() ? "" : "; ") + std::string("T = 80 points (a2d-*): ") + a2d.text;
    if (fit.ok())
      ours += " (d log f / d log w over the " + std::string(&used == &fw ? "long series" : "T = 80 points") + ": " +
              show({fit.slope, fit.slope_se}, 2) + ")";
    std::string source = fw.runs;
    if (!a2d.f.empty()) source += (source.empty() ? "" : "; ") + a2d.runs;
    out.push_back(judged("fw-increase", "Fig. SD: f(w), the standard deviation of N_l or N_r at (20, 80), increases with w",
                         "increasing (series of 2e6)", ours.empty() ? "-" : ours, source,
                         fit.ok() ? judge({false, fit.slope, fit.slope_se, used.replicas, effect::kFwPower})
                                  : Verdict{VerdictKind::None, {}, {}, "not yet run (parts fw-* or a2d-*)"}));
  }
  return out;
}

// What T_a at (H, T) = (20, 80) is made of, per w and sample interval dt_s, from every child at
// that point that starts from a fed pile (the a2d-* T = 80 points, the pile-state-* fed rows,
// the ta-* and replicate-* parts): T_a is the active time (max(k_l, k_r) > k_a) per fed grain over the runs per
// fed grain, so a change of T_a with w is a change of one of the two; the de-flickered T_a
// (docs/analysis.md) joins runs split by flicker. T_a pooled over the children's runs, as the
// server pools a sweep point (with equal series, exactly active / runs); the rest means and
// errors over the children (replicas). The paper does not give its sample interval.
Finding lifetimeMakeup(const std::map<std::string, Part>& parts) {
  std::set<std::string> names;
  const std::map<std::pair<double, double>, MakeupAcc> byPoint = fedChildrenAt80(parts, names);
  std::string ours, from, verdict;
  std::map<double, std::vector<Measure>> activeAt, runsAt;  // by dt_s, over w
  const PooledT_a table = pooledT_a(byPoint);
  for (const auto& [key, a] : byPoint) {
    const auto [dt_s, w] = key;
    if (a.runs.size() < 2) continue;
    const Measure T_a = pooledRuns(a.totals, a.runs);
    ours += (ours.empty() ? "" : "; ") + std::string("w = ") + num(w, 4) + ", dt_s " + num(dt_s, 3) + " (" +
            std::to_string(a.runs.size()) + " series): T_a " + show(T_a) + " = active time per grain " +
            show(overSeries(a.activePerGrain)) + " / runs per grain " + show(overSeries(a.runsPerGrain)) +
            ", de-flickered T_a " + show(overSeries(a.deflickered));
    activeAt[dt_s].push_back(overSeries(a.activePerGrain));
    runsAt[dt_s].push_back(overSeries(a.runsPerGrain));
  }
  for (const std::string& n : names) from += (from.empty() ? "`" : ", `") + n + "`";
  for (const auto& [dt_s, active] : activeAt) {
    if (active.size() < 2) continue;
    const double za = largestPairZ(active), zr = largestPairZ(runsAt[dt_s]);
    std::vector<Measure> T_a;
    for (const auto& [w, m] : table.byInterval.at(dt_s)) T_a.push_back(m);
    verdict += (verdict.empty() ? "" : "; ") + std::string("at dt_s ") + num(dt_s, 3) + ": T_a: " +
               dependence(largestPairZ(T_a), "w") + "; active time per grain: " + dependence(za, "w") +
               ", runs per grain: " + dependence(zr, "w");
  }
  for (const auto& [w, byDt] : table.byWidth) {
    if (byDt.size() < 2) continue;
    verdict += (verdict.empty() ? "" : "; ") + std::string("w = ") + num(w, 4) + ": T_a from dt_s " + num(byDt.front().first, 3) +
               " to " + num(byDt.back().first, 3) + " goes " + show(byDt.front().second) + " to " + show(byDt.back().second) +
               " (z = " + num(zScore(byDt.back().second, byDt.front().second), 2) + ")";
  }
  if (verdict.empty()) verdict = "not yet run (fed T = 80 points of two widths or two sample intervals)";
  return {"§5.1: what T_a at (20, 80) is made of, by w and sample interval dt_s (not in the paper)",
          "T_a = active time per fed grain / runs per fed grain; the paper's dt_s is not given", ours.empty() ? "-" : ours, from,
          verdict, "", VerdictKind::None};
}

// The same point from two initial piles: the lattice heap and a pile fed to its steady state
// (grid scene.pile.preparation), or two fed piles (any other grid field, e.g. the
// preparation's feed interval: the drift criterion's test).
std::vector<Finding> pileStateFindings(const std::map<std::string, Part>& parts, std::string& sections) {
  std::vector<Finding> out;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "pile-state-") || p.results.rows.size() < 2) continue;
    const nlohmann::json grid = atPath(p.part, "sweep.grid");
    if (!grid.is_array() || grid.empty() || !grid[0].contains("field")) continue;
    const std::string field = grid[0]["field"].get<std::string>();
    std::size_t a = 0, b = 1;
    std::string la, lb;
    if (field == "scene.pile.preparation") {
      std::map<std::string, std::size_t> row;
      for (std::size_t r = 0; r < p.results.rows.size(); ++r) row[p.textValue(p.results, r, field)] = r;
      if (!row.count("fed") || !row.count("lattice")) continue;
      a = row["lattice"], b = row["fed"], la = "lattice", lb = "fed";
    } else {
      const std::string leaf = field.substr(field.rfind('.', field.rfind('.') - 1) + 1);  // "pile.feed_interval"
      la = leaf + " " + p.textValue(p.results, a, field), lb = leaf + " " + p.textValue(p.results, b, field);
    }
    std::string ours, differ;
    for (const char* q : {"alpha", "T_a", "f_w"}) {
      const Measure ma{p.results.number(a, q), p.results.number(a, std::string(q) + "_stderr")};
      const Measure mb{p.results.number(b, q), p.results.number(b, std::string(q) + "_stderr")};
      const double z = zScore(mb, ma);
      ours += (ours.empty() ? "" : "; ") + std::string(q) + ": " + la + " " + show(ma) + ", " + lb + " " + show(mb) + " (z = " + num(z, 2) + ")";
      if (!(std::abs(z) < 2)) differ += (differ.empty() ? "" : ", ") + std::string(q);
    }
    const std::string where = "(" + num(p.value(p.results, b, "scene.table_width"), 4) + ", " +
                              num(p.value(p.results, b, "scene.feed.height"), 4) + ", " +
                              num(p.value(p.results, b, "scene.feed.interval"), 4) + ")";
    out.push_back({"Pile state: the statistics at " + where + " do not depend on how the initial pile was built (" + la + " vs " + lb + ")",
                   "(not in the paper: its runs start from fed piles)", ours, p.runs(),
                   differ.empty() ? "independent" : "depends on the pile for " + differ, "", VerdictKind::None});
  }
  if (!out.empty())
    sections += "## The pile's state at large T\n\nA lattice heap (`scene.pile.preparation: \"lattice\"`) and a pile fed "
                "to its steady state (`\"fed\"`, docs/model.md \"Initial pile\") as the start of the same point, or two "
                "fed piles (fed at different intervals until their count and slope stopped drifting); the fed pile's "
                "record (windows, count, slope) is in each child's results.json.\n\n";
  return out;
}


// One finding per klw-T5* part (the pile it starts from in the title): k_l's mean over each
// series and the fraction of samples above k_a, averaged over the series of each width.
Finding surfaceFinding(const Part& p, const std::string& plotDir, std::string& figures) {
  std::map<double, std::vector<double>> means, active;
  // Each child's mean and share above k_a from children.csv where the part fetched them
  // (fetch.k_l_summary: series too long to commit), else from its series below.
  const bool summarised = p.children.column("k_l_mean") >= 0;
  if (summarised)
    for (std::size_t r = 0; r < p.children.rows.size(); ++r) {
      const double m = p.children.number(r, "k_l_mean"), a = p.children.number(r, "k_l_active");
      if (!std::isfinite(m) || !std::isfinite(a)) continue;
      means[p.value(p.children, r, "scene.table_width")].push_back(m);
      active[p.value(p.children, r, "scene.table_width")].push_back(a);
    }
  for (std::size_t k = 0; k < p.series.size() && k < p.children.rows.size(); ++k) {
    const double w = p.value(p.children, k, "scene.table_width");
    const CsvTable& s = p.series[k];
    SeriesPlot plot;
    plot.name = "k_l";
    plot.unit = "m g d";
    plot.title = "k_l at (" + num(w, 4) + ", 20, 5), " + p.name + " series " + std::to_string(k);
    double sum = 0, above = 0;
    for (std::size_t r = 0; r < s.rows.size(); ++r) {
      const double v = s.number(r, "k_l");
      plot.t.push_back(s.number(r, "t"));
      plot.y.push_back(v);
      sum += v, above += v > 0.05;
    }
    if (s.rows.empty()) continue;
    if (!summarised) {
      means[w].push_back(sum / static_cast<double>(s.rows.size()));
      active[w].push_back(above / static_cast<double>(s.rows.size()));
    }
    const std::string file = p.name + "-" + std::to_string(k) + ".svg";
    std::ofstream(plotDir + "/" + file, std::ios::trunc) << seriesSvg(plot);
    figures += "![k_l, w = " + num(w, 4) + "](reproduction/" + file + ")\n";
  }
  const bool both = means.count(20) && means.count(160);
  const Measure m160 = both ? overSeries(means[160]) : Measure{}, m20 = both ? overSeries(means[20]) : Measure{};
  const std::string pile = p.textValue(p.children, 0, "scene.pile.preparation");
  const std::string ours =
      both ? "mean k_l over a series: w = 160 " + show(m160) + ", w = 20 " + show(m20) + " (ratio " + num(m160.v / m20.v, 2) +
                 "); fraction of samples with k_l > k_a: " + show(overSeries(active[160]), 2) + " and " +
                 show(overSeries(active[20]), 2) + " [" + (pile.empty() ? "lattice" : pile) + " piles]"
           : "-";
  // "Clearly smaller": the log of the ratio of the mean k_l of w = 20 to w = 160's, each mean over
  // its series with its error between them, positive by at least log 2.
  const int n = both ? static_cast<int>(std::min(means[20].size(), means[160].size())) : 0;
  const double d = both ? std::log(m20.v / m160.v) : std::nan("");
  const double se = both ? std::hypot(m20.se / m20.v, m160.se / m160.v) : std::nan("");
  // klw-T5: lattice piles; klw-T5-SUFFIX: "klw-SUFFIX" (klw-T5-fed, klw-T5-fed10).
  return judged(p.name == "klw-T5" ? "klw-lattice" : "klw-" + p.name.substr(std::string("klw-T5-").size()),
                "Figs. klw160/klw020: k_l at (160, 20, 5) is clearly smaller than at (20, 20, 5) (" +
                    (pile.empty() ? std::string("lattice") : pile) + " piles)",
                "solid-like vs fluid-like", both ? ours + "; log(k_l(20) / k_l(160)) " + show({d, se}, 2) : ours, p.runs(),
                !both ? Verdict{VerdictKind::None, {}, {}, "not yet run (part " + p.name + " lacks a width)"}
                      : judge({false, d, se, n, std::log(effect::kKlwRatio)}));
}

std::vector<Finding> surfaceFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                     std::string& sections) {
  std::vector<Finding> out;
  std::string figures;
  for (const auto& [name, p] : parts)
    if (startsWith(name, "klw-T5")) out.push_back(surfaceFinding(p, plotDir, figures));
  if (out.empty())
    return {judged("klw-lattice", "Figs. klw160/klw020: k_l at (160, 20, 5) is clearly smaller than at (20, 20, 5)",
                   "solid-like vs fluid-like", "-", "", {VerdictKind::None, {}, {}, "not yet run (part klw-T5)"})};
  sections += "## Figs. klw160 and klw020\n\n" + figures + "\n";
  return out;
}

}  // namespace

std::vector<Finding> avalancheFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                       std::string& sections) {
  std::vector<Finding> out = timeScaleFindings(parts);
  out.push_back(fwLengthFinding(parts, plotDir, sections));
  out.push_back(lifetimeMakeup(parts));
  for (Finding& f : pileStateFindings(parts, sections)) out.push_back(std::move(f));
  for (Finding& f : surfaceFindings(parts, plotDir, sections)) out.push_back(std::move(f));
  return out;
}

}  // namespace sandpile::study
