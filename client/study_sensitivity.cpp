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
};

Split split(const Part& p) {
  Split s;
  const json grid = atPath(p.part, "sweep.grid");
  if (!grid.is_array() || grid.empty()) return s;
  const json& last = grid.back();
  s.field = last.value("field", "");
  if (last.contains("values") && last["values"].is_array())
    for (const json& v : last["values"]) s.values.push_back(v);
  for (std::size_t a = 0; a + 1 < grid.size(); ++a) s.pointFields.push_back(grid[a].value("field", ""));
  for (std::size_t r = 0; r < p.children.rows.size(); ++r) {
    if (p.children.text(r, "status") != "successful") continue;
    const std::string cell = p.textValue(p.children, r, s.field);
    std::size_t index = s.values.size();
    for (std::size_t i = 0; i < s.values.size(); ++i)
      if (sameValue(cell, s.values[i])) index = i;
    if (index == s.values.size()) continue;
    std::string point;
    std::vector<double> at;
    for (const std::string& f : s.pointFields) {
      const std::size_t dot = f.rfind('.');
      const std::string shortName = f == "scene.table_width" ? "w" : f == "scene.feed.interval" ? "T" : f.substr(dot + 1);
      point += (point.empty() ? "" : ", ") + shortName + " = " + p.textValue(p.children, r, f);
      at.push_back(p.value(p.children, r, f));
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

// A result of a point: its name, the effect E of its row (study_parts.h, namespace effect),
// and how an arm measures it. `arms` are the arms of every point of the part at one value, so
// that a result across points (a ratio of widths, a slope over w) can be measured too.
struct Result {
  std::string name;
  double effect;
  std::function<Measured(const Part&, const Split&, std::size_t value, const std::string& point)> measure;
};

// T_a pooled over the arm's series (total active time over the runs), jackknifed over the
// series, as the report's T_a row; the row: "around 5.0".
Measured tA(const Part& p, const Split& s, std::size_t value, const std::string& point) {
  std::vector<double> totals, runs;
  for (const std::size_t r : s.arms.at(point).at(value).rows) {
    const double T_a = p.children.number(r, "T_a"), n = p.children.number(r, "T_a_runs");
    if (std::isfinite(T_a) && n > 0) totals.push_back(T_a * n), runs.push_back(n);
  }
  double D = 0, n = 0;
  for (std::size_t i = 0; i < totals.size(); ++i) D += totals[i], n += runs[i];
  Measured m;
  if (totals.size() < 2 || !(n > 0)) return m;
  m.estimate = jackknife(totals.size(), D / n, [&](std::size_t k) { return (D - totals[k]) / (n - runs[k]); });
  m.rowVerdict = judge({true, m.estimate.value - effect::kT_aValue, m.estimate.se, m.estimate.runs, effect::kT_aEffect,
                        effect::kT_aTolerance}).text;
  return m;
}

// A per-child column's mean over the arm's children.
Measured childMean(const Part& p, const Split& s, std::size_t value, const std::string& point, const std::string& column) {
  std::vector<double> v;
  for (const std::size_t r : s.arms.at(point).at(value).rows) v.push_back(p.children.number(r, column));
  return {runMean(v), ""};
}

// k_l's mean over each fetched series (series-K.csv is child row K's), over the arm's series.
std::vector<double> seriesMeans(const Part& p, const Arm& arm) {
  std::vector<double> out;
  for (const std::size_t r : arm.rows) {
    if (r >= p.series.size() || p.series[r].rows.empty()) continue;
    double sum = 0;
    for (std::size_t k = 0; k < p.series[r].rows.size(); ++k) sum += p.series[r].number(k, "k_l");
    out.push_back(sum / static_cast<double>(p.series[r].rows.size()));
  }
  return out;
}

// The point of the part with the given table width, "" when none.
std::string pointAtWidth(const Split& s, double w) {
  for (const auto& [point, at] : s.pointValues)
    if (s.pointFields.size() == 1 && s.pointFields[0] == "scene.table_width" && !at.empty() && at[0] == w) return point;
  return "";
}

// log(k_l(20) / k_l(160)) of one value: the klw row's quantity, its error from the series'
// spread at each width; the row: "clearly smaller" (direction, E = log 2).
Measured klwRatio(const Part& p, const Split& s, std::size_t value) {
  const std::string p20 = pointAtWidth(s, 20), p160 = pointAtWidth(s, 160);
  Measured m;
  if (p20.empty() || p160.empty() || !s.arms.at(p20).count(value) || !s.arms.at(p160).count(value)) return m;
  const RunEstimate a = runMean(seriesMeans(p, s.arms.at(p20).at(value)));
  const RunEstimate b = runMean(seriesMeans(p, s.arms.at(p160).at(value)));
  if (!a.ok() || !b.ok() || !(a.value > 0) || !(b.value > 0)) return m;
  m.estimate = {std::log(a.value / b.value), std::hypot(a.se / a.value, b.se / b.value), std::min(a.runs, b.runs)};
  m.rowVerdict = judge({false, m.estimate.value, m.estimate.se, m.estimate.runs, std::log(effect::kKlwRatio)}).text;
  return m;
}

// The mode-memory counts of the arm's jobs: "SM2/C" -> per job count, "SM2" -> per job total.
std::map<std::string, std::vector<double>> memoryCounts(const Part& p, const Arm& arm) {
  std::map<std::string, std::vector<double>> out;
  if (!p.memory) return out;
  std::vector<std::string> jobs;
  for (const std::size_t r : arm.rows) jobs.push_back(p.children.text(r, "job"));
  for (const char* key : {"SM1", "SM2", "SM2/C"}) out[key].assign(jobs.size(), 0.0);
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

// A fraction pooled over jobs (sum of counts over sum of totals), jackknifed over them.
RunEstimate pooledShare(const std::vector<double>& counts, const std::vector<double>& totals) {
  double c = 0, n = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) c += counts[i], n += totals[i];
  if (counts.size() < 2 || !(n > 0)) return {};
  return jackknife(counts.size(), c / n, [&](std::size_t k) { return (c - counts[k]) / (n - totals[k]); });
}

// The slope of alpha against log10 w over the part's widths, one intercept per T, from each
// arm's mean alpha with its error between replicas; the row: "tends to decrease with w".
Measured alphaSlope(const Part& p, const Split& s, std::size_t value) {
  std::vector<double> x, y, se;
  std::vector<int> group;
  std::map<double, int> groups;
  int runs = 0;
  for (const auto& [point, byValue] : s.arms) {
    if (!byValue.count(value) || s.pointFields.size() != 2) continue;
    const RunEstimate a = childMean(p, s, value, point, "alpha").estimate;
    const std::vector<double>& at = s.pointValues.at(point);
    if (!a.ok() || !(a.se > 0) || !(at[0] > 0)) continue;
    x.push_back(std::log10(at[0])), y.push_back(a.value), se.push_back(a.se);
    group.push_back(groups.emplace(at[1], static_cast<int>(groups.size())).first->second);
    runs = runs == 0 ? a.runs : std::min(runs, a.runs);
  }
  Measured m;
  const SlopeFit f = fitSlope(x, y, se, group);
  if (!f.ok()) return m;
  m.estimate = {f.slope, f.slope_se, runs};
  m.rowVerdict = judge({false, -f.slope, f.slope_se, runs, effect::kAlphaPerDecadeW}).text;
  return m;
}

// The results of each point (the part name's last '-' field), each with its row's effect.
std::vector<Result> resultsOf(const std::string& point) {
  using namespace effect;
  const auto column = [](const char* name) {
    return [name](const Part& p, const Split& s, std::size_t v, const std::string& at) { return childMean(p, s, v, at, name); };
  };
  if (point == "ta")
    return {{"T_a", kT_aEffect, tA}, {"alpha", kAlphaEqual, column("alpha")}};
  if (point == "feed")
    return {{"alpha", kAlphaEqual, column("alpha")}, {"T_a", kT_aEffect, tA}};
  if (point == "klw")
    return {{"log mean k_l", std::log(kKlwRatio),
             [](const Part& p, const Split& s, std::size_t v, const std::string& at) {
               Measured m;
               std::vector<double> logs;
               for (const double x : seriesMeans(p, s.arms.at(at).at(v))) logs.push_back(x > 0 ? std::log(x) : std::nan(""));
               m.estimate = runMean(logs);
               return m;
             }}};
  if (point == "sm2")
    return {{"SM2: C after C", kSm2,
             [](const Part& p, const Split& s, std::size_t v, const std::string& at) {
               auto c = memoryCounts(p, s.arms.at(at).at(v));
               Measured m{pooledShare(c["SM2/C"], c["SM2"]), ""};
               if (m.estimate.ok())
                 m.rowVerdict = judge({true, m.estimate.value - 0.72, std::hypot(m.estimate.se, std::sqrt(0.72 * 0.28 / 211)),
                                       m.estimate.runs, kSm2, 0, std::sqrt(0.72 * 0.28 / 211)}).text;
               return m;
             }},
            {"C share before the stop", kCShare, [](const Part& p, const Split& s, std::size_t v, const std::string& at) {
               auto c = memoryCounts(p, s.arms.at(at).at(v));
               std::vector<double> both(c["SM2"].size());
               for (std::size_t i = 0; i < both.size(); ++i) both[i] = c["SM2"][i] + c["SM1"][i];
               Measured m{pooledShare(c["SM2"], both), ""};
               if (m.estimate.ok())
                 m.rowVerdict = judge({false, m.estimate.value - 0.5, m.estimate.se, m.estimate.runs, kCShare}).text;
               return m;
             }}};
  if (point == "alpha") return {{"alpha", kAlphaEqual, column("alpha")}};
  return {};
}

// Results of a whole part at one value (across its points): klw's ratio, alpha's slope in w.
std::vector<std::pair<std::string, double>> partResultsOf(const std::string& point) {
  if (point == "klw") return {{"log(k_l(20) / k_l(160))", std::log(effect::kKlwRatio)}};
  if (point == "alpha") return {{"d alpha / d log10 w", effect::kAlphaPerDecadeW}};
  return {};
}
Measured partMeasure(const std::string& point, const Part& p, const Split& s, std::size_t value) {
  return point == "klw" ? klwRatio(p, s, value) : point == "alpha" ? alphaSlope(p, s, value) : Measured{};
}

std::string cell(const std::string& s) {
  std::string out;
  for (const char c : s) out += c == '|' ? std::string("\\|") : c == '\n' ? std::string(" ") : std::string(1, c);
  return out;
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
      "## How a result is judged (written before any part ran)\n\n"
      "Each result is measured on each value's runs as docs/reproduction.md measures its row (T_a pooled over a "
      "point's series and jackknifed over them; alpha the mean over replicas of each replica's alpha; k_l the mean of "
      "log of each series' mean k_l; the SM2 fraction and the C share pooled over stops and jackknifed over runs; "
      "log(k_l(20) / k_l(160)) and alpha's slope in log10 w as the rows take them). d = this value's - the default's, "
      "its error the two errors combined, the runs the fewer of the two arms'. The rule is the report's equality rule "
      "with E the effect of the result's own row (docs/reproduction.md, \"The effects E\") and f = " +
      num(kEffectFraction) +
      ": the reading **moves** a result when |d| is beyond two calibrated errors; it **does not move** it when |d| is "
      "within two calibrated errors and two calibrated errors are below f E; otherwise it is **undecided**, and the row "
      "says how many runs per arm would decide. The last column is the paper row's verdict on each value's own "
      "number (same rule as docs/reproduction.md), so that a reading that moves a result can be seen to change the "
      "row's verdict or not. A count in parentheses is the runs behind an estimate.\n\n";
  std::map<std::string, std::vector<std::string>> movedBy;  // reading -> results it moves
  std::string table =
      "| part | point | result | value | default | this value | d | reading's effect | row's verdict: default; this value |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  int rows = 0;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "ms-") || startsWith(name, "ms-a3d-")) continue;
    const std::size_t dash = name.rfind('-');
    const std::string point = name.substr(dash + 1), reading = name.substr(3, dash - 3);
    const Split s = split(p);
    if (s.values.size() < 2) continue;
    const auto compare = [&](const std::string& at, const std::string& result, double E, const Measured& base,
                             const Measured& alt, std::size_t v) {
      const double d = alt.estimate.value - base.estimate.value;
      const double se = std::hypot(alt.estimate.se, base.estimate.se);
      const Verdict verdict = base.estimate.ok() && alt.estimate.ok()
                                  ? judge({true, d, se, std::min(alt.estimate.runs, base.estimate.runs), E})
                                  : Verdict{};
      if (verdict.kind == VerdictKind::Differs) movedBy[reading].push_back(result + " at " + at + " (" + valueText(s.values[v]) + ")");
      table += "| `" + name + "` | " + cell(at) + " | " + cell(result) + " | " + cell(valueText(s.values[v])) + " | " +
               est(base.estimate) + " | " + est(alt.estimate) + " | " +
               (verdict.kind == VerdictKind::None ? "n/a" : show({d, se}, 3) + (se > 0 ? " (z " + num(d / se, 2) + ")" : "")) + " | " +
               movedText(verdict) + " | " +
               (base.rowVerdict.empty() ? "-" : cell(base.rowVerdict) + "; " + cell(alt.rowVerdict)) + " |\n";
      ++rows;
    };
    for (const Result& r : resultsOf(point))
      for (const auto& [at, byValue] : s.arms) {
        if (!byValue.count(0)) continue;
        const Measured base = r.measure(p, s, 0, at);
        for (std::size_t v = 1; v < s.values.size(); ++v)
          if (byValue.count(v)) compare(at, r.name, r.effect, base, r.measure(p, s, v, at), v);
      }
    for (const auto& [result, E] : partResultsOf(point)) {
      const Measured base = partMeasure(point, p, s, 0);
      for (std::size_t v = 1; v < s.values.size(); ++v) compare("all points", result, E, base, partMeasure(point, p, s, v), v);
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
      if (!movedBy.count(r)) md += "none of its results measured so far\n";
      else {
        std::string list;
        for (const std::string& m : movedBy[r]) list += (list.empty() ? "" : "; ") + m;
        md += list + "\n";
      }
    }
    md += "\n" + table + "\n";
  }
  md += "## Parts\n\n| part | title | status | children | core-h | runs |\n|---|---|---|---|---|---|\n";
  double hours = 0;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "ms-")) continue;
    hours += p.coreHours();
    md += "| `" + name + "` | " + cell(atPath(p.part, "title").is_string() ? atPath(p.part, "title").get<std::string>() : "") +
          " | " + p.meta.value("status", "") + " | " + std::to_string(p.meta.value("successful", 0)) + " of " +
          std::to_string(p.meta.value("children", 0)) + " | " + num(p.coreHours(), 3) + " | " + cell(p.shape()) + " |\n";
  }
  md += "\nIn all " + num(hours, 3) + " core-hours.\n";
  std::string left;
  for (const auto& [n, title] : pending)
    if (startsWith(n, "ms-")) left += "- `" + n + "`: " + cell(title) + "\n";
  if (!left.empty()) md += "\nNot yet run (`bash scripts/study.sh --commit PART`; `build/bin/sandpile-study plan` estimates each):\n\n" + left;
  return md;
}

}  // namespace sandpile::study
