// docs/model-sensitivity.md: what each of the model's readings of the paper does to each result
// (issue 29 item 4), from the committed results of the ms-READING-POINT parts. Each part is a
// sweep whose last grid axis is the reading's keyword, its default first; every other axis is
// the point's own. A part's children are split into arms by the keyword's value; each arm's
// results are measured as the report measures the paper's row, and each alternative is compared
// with the default by the report's own rule (study_stats.h `judge`, equality, with the effect
// of the row the result belongs to).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "study_parts.h"

namespace sandpile::study {
namespace {

using json = nlohmann::json;

// The text of a grid value as children.csv holds it, and whether a cell is that value (numbers
// compare as numbers: "1" and "1.0" are one value).
std::string valueText(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }
bool sameValue(const std::string& cell, const json& v) {
  if (cell == valueText(v)) return true;
  // children.csv writes a boolean as 1 or 0 (study_run.cpp).
  if (v.is_boolean()) return cell == (v.get<bool>() ? "1" : "0");
  if (!v.is_number()) return false;
  char* end = nullptr;
  const double x = std::strtod(cell.c_str(), &end);
  return end != cell.c_str() && *end == '\0' && x == v.get<double>();
}

// One value's children at one point of a part: the rows of children.csv (successful only).
struct Arm {
  std::vector<std::size_t> rows;
};

// A part's children by point (the values of every axis but the last, as "w = 20, T = 80") and
// by the reading's value (its index in the last axis's values).
struct Split {
  std::string field;              // the reading's keyword
  std::vector<json> values;       // the default first
  std::vector<std::string> pointFields;
  std::map<std::string, std::map<std::size_t, Arm>> arms;  // point -> value index -> arm
  std::map<std::string, std::vector<double>> pointValues;  // point -> its axes' values
  int unmatched = 0;              // successful children whose value is none of `values`
  std::string problem;            // why the part cannot be split ("" when it can)
};

Split split(const Part& p) {
  Split s;
  const json grid = atPath(p.part, "sweep.grid");
  if (!grid.is_array() || grid.empty()) {
    s.problem = "its part.json has no sweep.grid";
    return s;
  }
  for (const json& axis : grid)
    if (!axis.is_object() || !axis.contains("field") || !axis["field"].is_string() || !axis.contains("values") ||
        !axis["values"].is_array()) {
      s.problem = "its part.json has a grid axis that is not {\"field\": text, \"values\": [...]}";
      return s;
    }
  s.field = grid.back()["field"].get<std::string>();
  for (const json& v : grid.back()["values"]) s.values.push_back(v);
  for (std::size_t a = 0; a + 1 < grid.size(); ++a) s.pointFields.push_back(grid[a]["field"].get<std::string>());
  for (std::size_t r = 0; r < p.children.rows.size(); ++r) {
    if (p.children.text(r, "status") != "successful") continue;
    const std::string cell = p.textValue(p.children, r, s.field);
    std::size_t index = s.values.size();
    for (std::size_t i = 0; i < s.values.size(); ++i)
      if (sameValue(cell, s.values[i])) index = i;
    if (index == s.values.size()) {
      ++s.unmatched;
      continue;
    }
    // A point by its values: numbers as numbers (20 and 20.0 are one width), else the text.
    std::string point;
    std::vector<double> at;
    for (const std::string& f : s.pointFields) {
      const std::size_t dot = f.rfind('.');
      const std::string shortName = f == "scene.table_width" ? "w" : f == "scene.feed.interval" ? "T" : f.substr(dot + 1);
      const double value = p.value(p.children, r, f);
      point += (point.empty() ? "" : ", ") + shortName + " = " +
               (std::isfinite(value) ? num(value, 6) : p.textValue(p.children, r, f));
      at.push_back(value);
    }
    if (point.empty()) point = "-";
    s.arms[point][index].rows.push_back(r);
    s.pointValues[point] = at;
  }
  return s;
}

// A result measured on one arm: its estimate with the error between runs, and the paper row's
// verdict on it where the result is the row's own quantity.
struct Measured {
  RunEstimate estimate;
  std::string rowVerdict;  // "" when the result is no row's quantity
};

using Rows = std::vector<std::size_t>;              // rows of children.csv
using RowsByPoint = std::map<std::string, Rows>;    // one value's rows at each point

// A result: its name, the effect E of its row (study_parts.h, namespace effect), and how a
// value's rows measure it. A result of one point gets that point's rows alone; a result across
// the points (a ratio of widths, a slope over w) gets every point's.
struct Result {
  std::string name;
  double effect;
  bool acrossPoints;
  std::function<Measured(const Part&, const Split&, const RowsByPoint&)> measure;
};

const Rows& only(const RowsByPoint& rows) {
  static const Rows none;
  return rows.empty() ? none : rows.begin()->second;
}

// T_a pooled over the series (total active time over the runs), jackknifed over the series,
// as the report's T_a row; the row: "around 5.0". One series gives the value alone.
Measured tA(const Part& p, const Rows& rows) {
  std::vector<double> totals, runs;
  for (const std::size_t r : rows) {
    const double T_a = p.children.number(r, "T_a"), n = p.children.number(r, "T_a_runs");
    if (std::isfinite(T_a) && n > 0) totals.push_back(T_a * n), runs.push_back(n);
  }
  double D = 0, n = 0;
  for (std::size_t i = 0; i < totals.size(); ++i) D += totals[i], n += runs[i];
  Measured m;
  if (totals.empty()) return m;
  if (totals.size() == 1) return {{D / n, std::nan(""), 1}, ""};
  m.estimate = jackknife(totals.size(), D / n, [&](std::size_t k) { return (D - totals[k]) / (n - runs[k]); });
  m.rowVerdict = judge({true, m.estimate.value - effect::kT_aValue, m.estimate.se, m.estimate.runs, effect::kT_aEffect,
                        effect::kT_aTolerance}).text;
  return m;
}

// A per-child column's mean over the rows.
Measured childMean(const Part& p, const Rows& rows, const std::string& column) {
  std::vector<double> v;
  for (const std::size_t r : rows) v.push_back(p.children.number(r, column));
  return {runMean(v), ""};
}

// k_l's mean over each child's series: children.csv's k_l_mean where the part fetched it
// (fetch.k_l_summary), else the mean of its fetched series (series-K.csv is child row K's).
std::vector<double> seriesMeans(const Part& p, const Rows& rows) {
  std::vector<double> out;
  if (p.children.column("k_l_mean") >= 0) {
    for (const std::size_t r : rows)
      if (std::isfinite(p.children.number(r, "k_l_mean"))) out.push_back(p.children.number(r, "k_l_mean"));
    return out;
  }
  for (const std::size_t r : rows) {
    if (r >= p.series.size() || p.series[r].rows.empty()) continue;
    double sum = 0;
    for (std::size_t k = 0; k < p.series[r].rows.size(); ++k) sum += p.series[r].number(k, "k_l");
    out.push_back(sum / static_cast<double>(p.series[r].rows.size()));
  }
  return out;
}

// The mean over the series of log of each series' mean k_l.
Measured logMeanKl(const Part& p, const Rows& rows) {
  std::vector<double> logs;
  for (const double x : seriesMeans(p, rows)) logs.push_back(x > 0 ? std::log(x) : std::nan(""));
  return {runMean(logs), ""};
}

// The rows at the point of the given table width (a part whose one point axis is the width).
const Rows* rowsAtWidth(const Split& s, const RowsByPoint& rows, double w) {
  for (const auto& [point, at] : s.pointValues)
    if (s.pointFields.size() == 1 && s.pointFields[0] == "scene.table_width" && !at.empty() && at[0] == w)
      return rows.count(point) ? &rows.at(point) : nullptr;
  return nullptr;
}

// log(k_l(20) / k_l(160)): the klw row's quantity, each width's mean k_l over its series with
// the error between them; the row: "clearly smaller" (direction, E = log 2).
Measured klwRatio(const Part& p, const Split& s, const RowsByPoint& rows) {
  const Rows *r20 = rowsAtWidth(s, rows, 20), *r160 = rowsAtWidth(s, rows, 160);
  Measured m;
  if (!r20 || !r160) return m;
  const RunEstimate a = runMean(seriesMeans(p, *r20)), b = runMean(seriesMeans(p, *r160));
  if (!a.ok() || !b.ok() || !(a.value > 0) || !(b.value > 0)) return m;
  m.estimate = {std::log(a.value / b.value), std::hypot(a.se / a.value, b.se / b.value), std::min(a.runs, b.runs)};
  m.rowVerdict = judge({false, m.estimate.value, m.estimate.se, m.estimate.runs, std::log(effect::kKlwRatio)}).text;
  return m;
}

// The mode-memory counts of the rows' jobs: "SM2/C" -> per job count, "SM1", "SM2" -> totals.
std::map<std::string, std::vector<double>> memoryCounts(const Part& p, const Rows& rows) {
  std::map<std::string, std::vector<double>> out;
  std::vector<std::string> jobs;
  for (const std::size_t r : rows) jobs.push_back(p.children.text(r, "job"));
  for (const char* key : {"SM1", "SM2", "SM2/C"}) out[key].assign(jobs.size(), 0.0);
  if (!p.memory) return out;
  for (std::size_t r = 0; r < p.memory->rows.size(); ++r) {
    const auto at = std::find(jobs.begin(), jobs.end(), p.memory->text(r, "job"));
    if (at == jobs.end()) continue;
    const std::size_t j = static_cast<std::size_t>(at - jobs.begin());
    const std::string table = p.memory->text(r, "table"), after = p.memory->text(r, "after");
    const double count = p.memory->number(r, "count");
    if (table == "SM1" || table == "SM2") out[table][j] += count;
    if (table == "SM2" && after == "C") out["SM2/C"][j] += count;
  }
  return out;
}

// A fraction pooled over jobs (study_modes.cpp's pooledFraction); one job gives the value alone.
RunEstimate pooledShare(const std::vector<double>& counts, const std::vector<double>& totals) {
  double c = 0, n = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) c += counts[i], n += totals[i];
  if (counts.empty() || !(n > 0)) return {};
  if (counts.size() == 1) return {c / n, std::nan(""), 1};
  return pooledFraction(counts, totals);
}

// The slope of alpha against log10 w over the part's widths, one intercept per T, from each
// point's mean alpha with its error between replicas; the row: "tends to decrease with w".
Measured alphaSlope(const Part& p, const Split& s, const RowsByPoint& rows) {
  std::vector<double> x, y, se;
  std::vector<int> group;
  std::map<double, int> groups;
  int runs = 0;
  for (const auto& [point, at] : rows) {
    const std::vector<double>& values = s.pointValues.at(point);
    if (values.size() != 2) continue;
    const RunEstimate a = childMean(p, at, "alpha").estimate;
    if (!a.ok() || !(a.se > 0) || !(values[0] > 0) || !std::isfinite(values[1])) continue;
    x.push_back(std::log10(values[0])), y.push_back(a.value), se.push_back(a.se);
    group.push_back(groups.emplace(values[1], static_cast<int>(groups.size())).first->second);
    runs = runs == 0 ? a.runs : std::min(runs, a.runs);
  }
  Measured m;
  const SlopeFit f = fitSlope(x, y, se, group);
  if (!f.ok()) return m;
  m.estimate = {f.slope, f.slope_se, runs};
  m.rowVerdict = judge({false, -f.slope, f.slope_se, runs, effect::kAlphaPerDecadeW}).text;
  return m;
}

// The results of each point (the part name's last '-' field).
std::vector<Result> resultsOf(const std::string& point) {
  using namespace effect;
  const auto column = [](const char* name) {
    return [name](const Part& p, const Split&, const RowsByPoint& rows) { return childMean(p, only(rows), name); };
  };
  const auto ta = [](const Part& p, const Split&, const RowsByPoint& rows) { return tA(p, only(rows)); };
  if (point == "ta") return {{"T_a", kT_aEffect, false, ta}, {"alpha", kAlphaEqual, false, column("alpha")}};
  if (point == "feed") return {{"alpha", kAlphaEqual, false, column("alpha")}, {"T_a", kT_aEffect, false, ta}};
  if (point == "klw")
    return {{"log mean k_l", std::log(kKlwRatio), false,
             [](const Part& p, const Split&, const RowsByPoint& rows) { return logMeanKl(p, only(rows)); }},
            {"log(k_l(20) / k_l(160))", std::log(kKlwRatio), true, klwRatio}};
  if (point == "sm2") {
    const double paperSe = std::sqrt(0.72 * 0.28 / 211);  // the paper's binomial error (211 data)
    return {{"SM2: C after C", kSm2, false,
             [paperSe](const Part& p, const Split&, const RowsByPoint& rows) {
               auto c = memoryCounts(p, only(rows));
               Measured m{pooledShare(c["SM2/C"], c["SM2"]), ""};
               if (m.estimate.ok() && m.estimate.runs > 1)
                 m.rowVerdict = judge({true, m.estimate.value - 0.72, std::hypot(m.estimate.se, paperSe), m.estimate.runs,
                                       kSm2, 0, paperSe}).text;
               return m;
             }},
            {"C share before the stop", kCShare, false, [](const Part& p, const Split&, const RowsByPoint& rows) {
               auto c = memoryCounts(p, only(rows));
               std::vector<double> both(c["SM2"].size());
               for (std::size_t i = 0; i < both.size(); ++i) both[i] = c["SM2"][i] + c["SM1"][i];
               Measured m{pooledShare(c["SM2"], both), ""};
               if (m.estimate.ok() && m.estimate.runs > 1)
                 m.rowVerdict = judge({false, m.estimate.value - 0.5, m.estimate.se, m.estimate.runs, kCShare}).text;
               return m;
             }}};
  }
  if (point == "alpha")
    return {{"alpha", kAlphaEqual, false, column("alpha")}, {"d alpha / d log10 w", kAlphaPerDecadeW, true, alphaSlope}};
  return {};
}

// A value's rows (index v of the reading's values) at one point, or at every point.
RowsByPoint rowsOf(const Split& s, std::size_t v, const std::string* point) {
  RowsByPoint out;
  for (const auto& [at, byValue] : s.arms)
    if ((!point || at == *point) && byValue.count(v)) out[at] = byValue.at(v).rows;
  return out;
}

// Under "run_seeds": "per_replica" a replica's children share their seed at every point and
// value (common random numbers): the difference is taken replica by replica, jackknifed over
// the replicas both arms have at every point (each left out of both arms at once).
RunEstimate pairedDifference(const Part& p, const Split& s, const Result& r, const RowsByPoint& base,
                             const RowsByPoint& alt) {
  std::map<std::string, int> count;  // seed -> the arms and points that have it
  for (const RowsByPoint* arm : {&base, &alt})
    for (const auto& [point, rows] : *arm) {
      std::set<std::string> seen;
      for (const std::size_t row : rows) seen.insert(p.children.text(row, "seed"));
      for (const std::string& seed : seen) ++count[seed];
    }
  std::vector<std::string> seeds;
  for (const auto& [seed, n] : count)
    if (n == static_cast<int>(base.size() + alt.size())) seeds.push_back(seed);
  if (seeds.size() < 2) return {};
  const auto keep = [&](const RowsByPoint& arm, const std::string* out) {
    RowsByPoint kept;
    for (const auto& [point, rows] : arm)
      for (const std::size_t row : rows) {
        const std::string seed = p.children.text(row, "seed");
        if (std::binary_search(seeds.begin(), seeds.end(), seed) && (!out || seed != *out)) kept[point].push_back(row);
      }
    return kept;
  };
  const auto difference = [&](const std::string* out) {
    return r.measure(p, s, keep(alt, out)).estimate.value - r.measure(p, s, keep(base, out)).estimate.value;
  };
  return jackknife(seeds.size(), difference(nullptr), [&](std::size_t k) { return difference(&seeds[k]); });
}


// "moves", "does not move", "undecided (n runs would decide)", by the report's rule.
std::string movedText(const Verdict& v) {
  if (v.kind == VerdictKind::Differs) return "**moves**";
  if (v.kind == VerdictKind::Agrees) return "does not move";
  if (v.kind == VerdictKind::Untestable)
    return std::isfinite(v.needed) ? "undecided (" + num(v.needed, 3) + " runs per arm would decide)" : "undecided";
  return "n/a";
}

std::string est(const RunEstimate& e) { return e.ok() ? show({e.value, e.se}, 3) + " (" + std::to_string(e.runs) + ")" : "n/a"; }

}  // namespace

std::string sensitivityReport(const std::map<std::string, Part>& parts,
                              const std::vector<std::pair<std::string, std::string>>& pending) {
  std::string md =
      "<!-- generated by `sandpile-study report` from docs/reproduction/ms-*/; do not edit -->\n"
      "# What each model choice does (issue 29 items 4 and 5)\n\n"
      "docs/model.md \"The readings and their keywords\" lists every reading the engine makes of the paper, its "
      "keyword, its default and its alternatives. Each part `ms-READING-POINT` is a sweep whose grid is the point's own "
      "axes times the reading's keyword (the default first): every value runs with the same base seed, piles prepared by "
      "the same rule, analysed alike. `scripts/model-sensitivity-parts.py docs/reproduction/parts` writes the parts; "
      "`bash scripts/study.sh PART ...` runs them; `build/bin/sandpile-study report` writes this page with "
      "docs/reproduction.md.\n\n"
      "## How a result is judged\n\n"
      "Written before any part's results were seen (committed 2026-12-25 10:53 UTC, while the first, `ms-theta-klw`, "
      "ran); the paired difference (below) was added at 11:11 UTC, after `ms-theta-klw` (unpaired) had run and before "
      "any paired part did.\n\n"
      "Each result is measured on each value's runs as docs/reproduction.md measures its row (T_a pooled over a "
      "point's series and jackknifed over them; alpha the mean over replicas of each replica's alpha; k_l the mean of "
      "log of each series' mean k_l; the SM2 fraction and the C share pooled over stops and jackknifed over runs; "
      "log(k_l(20) / k_l(160)) and alpha's slope in log10 w as the rows take them). d = this value's - the default's, "
      "its error the two errors combined, the runs the fewer of the two arms'; in a part whose sweep gives every point "
      "the same run seeds (`run_seeds` \"per_replica\", docs/sweeps.md: the readings of what is summed, `klre` and "
      "`klrc`, whose values are then one trajectory per replica, except where the feed pauses end on k_l and k_r "
      "(`sm2`): there the two values share their drops' random numbers and part ways at the first pause), d is taken "
      "replica by replica instead, its error the jackknife's over the replicas, each left out of both values at once "
      "(where two replicas at least are in both values at every point; otherwise unpaired, and the row says so). A "
      "paired error over 2 replicas has 1 degree of freedom; a paired slope over w needs 3 (each point's error from "
      "the replicas left). Unpaired, replica r of both values may start from the same fed pile (`pile_seeds` "
      "\"per_replica\"), which correlates the arms positively: combining their errors then overstates d's error, so "
      "an unpaired row errs towards undecided. The rule is the report's equality rule "
      "with E the effect of the result's own row (docs/reproduction.md, \"The effects E\") and f = " +
      num(kEffectFraction) +
      ": the reading **moves** a result when |d| is beyond two calibrated errors; it **does not move** it when |d| is "
      "within two calibrated errors and two calibrated errors are below f E; otherwise it is **undecided**, and the row "
      "says how many runs per arm would decide. The last column is the paper row's verdict on each value's own "
      "number (same rule as docs/reproduction.md), so that a reading that moves a result can be seen to change the "
      "row's verdict or not. A count in parentheses is the runs behind an estimate.\n\n";
  std::map<std::string, std::vector<std::string>> movedBy;  // reading -> results it moves
  std::string notes;  // parts or children left out, and why
  std::string table =
      "| part | point | result | value | default | this value | d | reading's effect | row's verdict: default; this value |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  int rows = 0;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "ms-") || startsWith(name, "ms-a3d-")) continue;
    const std::size_t dash = name.rfind('-');
    const std::string point = name.substr(dash + 1), reading = name.substr(3, dash - 3);
    const Split s = split(p);
    if (!s.problem.empty() || s.values.size() < 2) {
      notes += "- `" + name + "` is left out: " + (s.problem.empty() ? "its reading has fewer than two values" : s.problem) + ".\n";
      continue;
    }
    if (s.unmatched > 0)
      notes += "- `" + name + "`: " + std::to_string(s.unmatched) + " successful children have a value of `" + s.field +
               "` that is none of the part's values; they are left out.\n";
    const bool paired = atPath(p.part, "sweep.run_seeds") == json("per_replica");
    for (const Result& r : resultsOf(point)) {
      std::vector<std::string> points;
      if (r.acrossPoints) points.push_back("");
      else
        for (const auto& [at, byValue] : s.arms) points.push_back(at);
      for (const std::string& at : points) {
        const std::string* only = r.acrossPoints ? nullptr : &at;
        const RowsByPoint baseRows = rowsOf(s, 0, only);
        if (baseRows.empty()) continue;
        const Measured base = r.measure(p, s, baseRows);
        for (std::size_t v = 1; v < s.values.size(); ++v) {
          const RowsByPoint altRows = rowsOf(s, v, only);
          if (altRows.empty()) continue;
          const Measured alt = r.measure(p, s, altRows);
          if (!base.estimate.ok() && !alt.estimate.ok()) continue;  // e.g. a ratio of widths the part has not
          // The difference: replica by replica where the part pairs them, else the two arms'
          // estimates with their errors combined.
          RunEstimate d = paired ? pairedDifference(p, s, r, baseRows, altRows) : RunEstimate{};
          // Paired only where two replicas at least are in both values at every point (a
          // children.csv without seeds, or a replica missing from one value, falls back).
          const bool pairedHere = d.ok();
          if (!pairedHere && base.estimate.ok() && alt.estimate.ok())
            d = {alt.estimate.value - base.estimate.value, std::hypot(alt.estimate.se, base.estimate.se),
                 std::min(alt.estimate.runs, base.estimate.runs)};
          const Verdict verdict = d.ok() ? judge({true, d.value, d.se, d.runs, r.effect}) : Verdict{};
          const std::string where = r.acrossPoints ? "all points" : at;
          if (verdict.kind == VerdictKind::Differs)
            movedBy[reading].push_back(r.name + " at " + where + " (" + valueText(s.values[v]) + ")");
          table += "| `" + name + "` | " + cellText(where) + " | " + cellText(r.name) + " | " + cellText(valueText(s.values[v])) + " | " +
                   est(base.estimate) + " | " + est(alt.estimate) + " | " +
                   (verdict.kind == VerdictKind::None
                        ? std::string("n/a")
                        : show({d.value, d.se}, 3) + (d.se > 0 ? " (z " + num(d.value / d.se, 2) + ")" : "") +
                              (pairedHere ? ", paired over " + std::to_string(d.runs) + " replicas"
                               : paired   ? ", unpaired (too few replicas in both values)"
                                          : "")) +
                   " | " + movedText(verdict) + " | " +
                   (base.rowVerdict.empty() ? "-" : cellText(base.rowVerdict) + "; " + cellText(alt.rowVerdict)) + " |\n";
          ++rows;
        }
      }
    }
  }
  md += "## Results\n\n";
  if (rows == 0) {
    md += "No model-sensitivity part has results yet.\n\n";
  } else {
    md += "Which readings move a result beyond two calibrated errors:\n\n";
    std::set<std::string> readings;
    for (const auto& [name, p] : parts)
      if (startsWith(name, "ms-") && !startsWith(name, "ms-a3d-")) readings.insert(name.substr(3, name.rfind('-') - 3));
    for (const std::string& r : readings) {
      md += "- `" + r + "`: ";
      if (!movedBy.count(r)) md += "moves none of the results measured so far\n";
      else {
        std::string list;
        for (const std::string& m : movedBy[r]) list += (list.empty() ? "" : "; ") + m;
        md += list + "\n";
      }
    }
    md += "\n" + table + "\n";
  }
  if (!notes.empty()) md += "Left out:\n\n" + notes + "\n";
  md += "## Parts\n\n| part | title | status | children | core-h | runs |\n|---|---|---|---|---|---|\n";
  double hours = 0;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "ms-")) continue;
    hours += p.coreHours();
    md += "| `" + name + "` | " + cellText(atPath(p.part, "title").is_string() ? atPath(p.part, "title").get<std::string>() : "") +
          " | " + p.meta.value("status", "") + " | " + std::to_string(p.meta.value("successful", 0)) + " of " +
          std::to_string(p.meta.value("children", 0)) + " | " + num(p.coreHours(), 3) + " | " + cellText(p.shape()) + " |\n";
  }
  md += "\nIn all " + num(hours, 3) + " core-hours.\n";
  std::string left;
  for (const auto& [n, title] : pending)
    if (startsWith(n, "ms-")) left += "- `" + n + "`: " + cellText(title) + "\n";
  if (!left.empty()) md += "\nNot yet run (`bash scripts/study.sh --commit PART`; `build/bin/sandpile-study plan` estimates each):\n\n" + left;
  return md;
}

}  // namespace sandpile::study
