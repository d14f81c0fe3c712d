// The report's exponents: Fig. a2D and Fig. aTaTs (study_a2d.cpp), the feed cases (Figs. dwdl1,
// dwdl2), alpha's error between independent sets at (80, 20, 80), and 3D (Fig. a3D). Parts: a2d-*
// (alpha against T per w), feed-T2 / feed-T80 (the feed position cases), pile-state-* and
// replicate-* (more sets at (80, 20, 80)), a3d-* (3D).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include "study_parts.h"
#include "svg_plot.h"

namespace sandpile::study {
namespace {

// alpha's error within the runs of the children whose `field` is `value`: each child's own
// regression error, combined (sqrt(sum se^2) / n); NaN with fewer than two.
double alphaWithin(const Part& p, const std::string& field, const std::string& value) {
  double ss = 0;
  int n = 0;
  for (std::size_t c = 0; c < p.children.rows.size(); ++c)
    if (p.textValue(p.children, c, field) == value && std::isfinite(p.children.number(c, "alpha_stderr")))
      ss += p.children.number(c, "alpha_stderr") * p.children.number(c, "alpha_stderr"), ++n;
  return n >= 2 ? std::sqrt(ss) / n : std::nan("");
}

Measure alphaOf(const Part& p, std::size_t row, const std::string& channel) {
  return {p.results.number(row, channel), p.results.number(row, channel + "_stderr")};
}

// The feed cases: x_f = 0 (centre), A (uniform), B (excluded) at T = 2 and 80. Each case its
// own runs: d = alpha_case - alpha_centre with the errors combined.
std::vector<Finding> feedFindings(const std::map<std::string, Part>& parts) {
  std::vector<Finding> out;
  for (const double T : {2.0, 80.0}) {
    // The cases may be one part (feed-T2) or one part each (feed-T2-centre, -uniform, -excluded).
    const std::string name = "feed-T" + num(T);
    Measure centre, uniform, excluded;
    double withinCentre = std::nan(""), withinUniform = std::nan(""), withinExcluded = std::nan("");
    int runs = 0;
    std::vector<const Part*> behind;
    for (const auto& [partName, p] : parts) {
      if (partName != name && !startsWith(partName, name + "-")) continue;
      behind.push_back(&p);
      runs = runs == 0 ? p.replicas() : std::min(runs, p.replicas());
      for (std::size_t r = 0; r < p.results.rows.size(); ++r) {
        const std::string pos = p.textValue(p.results, r, "scene.feed.position");
        (pos == "uniform" ? uniform : pos == "excluded" ? excluded : centre) = alphaOf(p, r, "alpha");
        (pos == "uniform" ? withinUniform : pos == "excluded" ? withinExcluded : withinCentre) =
            alphaWithin(p, "scene.feed.position", pos);
      }
    }
    const std::string runsText = runsOf(behind);
    const std::string where = "(80, 100, " + num(T) + ")";
    const double zA = zScore(uniform, centre), zB = zScore(excluded, centre);
    const Verdict missing{VerdictKind::None, {}, {}, "not yet run (parts " + name + "-*)"};
    out.push_back(judged("feed-A-T" + num(T), "Figs. dwdl1/dwdl2: case A (uniform x_f) has the exponent of x_f = 0 at " + where,
                         "equal",
                         centre.ok() ? "x_f = 0: " + show(centre) + withinText(centre.se, withinCentre) + "; A: " + show(uniform) +
                                           withinText(uniform.se, withinUniform) + " (z = " + num(zA, 2) + ")"
                                     : "-",
                         runsText,
                         !std::isfinite(zA) ? missing
                                            : judge({true, uniform.v - centre.v, std::hypot(uniform.se, centre.se), runs,
                                                     effect::kAlphaEqual})));
    const bool smaller = T == 2;
    out.push_back(judged("feed-B-T" + num(T),
                         std::string("Figs. dwdl1/dwdl2: case B (w_e = 10) ") +
                             (smaller ? "has a smaller exponent than" : "has the same exponent as") + " x_f = 0 at " + where,
                         smaller ? "smaller" : "equal",
                         centre.ok() ? "B: " + show(excluded) + withinText(excluded.se, withinExcluded) + " (z = " + num(zB, 2) + ")"
                                     : "-",
                         runsText,
                         !std::isfinite(zB) ? missing
                         : smaller ? judge({false, centre.v - excluded.v, std::hypot(excluded.se, centre.se), runs,
                                            effect::kAlphaEqual})
                                   : judge({true, excluded.v - centre.v, std::hypot(excluded.se, centre.se), runs,
                                            effect::kAlphaEqual})));
  }
  return out;
}

// 3D (§6, Fig. a3D): alpha_phi against T, and S_theta against S_phi at low f.
std::vector<Finding> threeDFindings(const std::map<std::string, Part>& parts) {
  struct Row {
    double T;
    Measure phi, theta;
    int runs;
    std::vector<double> paired;  // alpha_theta - alpha_phi of each replica (children.csv)
  };
  std::vector<Row> rows;
  std::vector<const Part*> behind;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "a3d-")) continue;
    behind.push_back(&p);
    for (std::size_t r = 0; r < p.results.rows.size(); ++r) {
      Row row{p.value(p.results, r, "scene.feed.interval"), alphaOf(p, r, "alpha_phi"), alphaOf(p, r, "alpha_theta"),
              p.replicas(), {}};
      for (std::size_t c = 0; c < p.children.rows.size(); ++c)
        if (p.value(p.children, c, "scene.feed.interval") == row.T) {
          const double d = p.children.number(c, "alpha_theta") - p.children.number(c, "alpha_phi");
          if (std::isfinite(d)) row.paired.push_back(d);
        }
      rows.push_back(row);
    }
  }
  const std::string runs = runsOf(behind);
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.T < b.T; });
  std::string phi, theta;
  std::vector<Verdict> parts3;
  std::vector<std::string> labels;
  std::vector<double> x, y, se;
  int fewest = 0;
  for (const Row& m : rows) {
    phi += (phi.empty() ? "" : "; ") + std::string("T = ") + num(m.T) + ": " + show(m.phi);
    RunEstimate d = runMean(m.paired);
    std::string how = "paired over " + std::to_string(d.runs) + " runs";
    if (d.runs < 2) d = {m.theta.v - m.phi.v, std::hypot(m.theta.se, m.phi.se), m.runs}, how = "unpaired";
    theta += (theta.empty() ? "" : "; ") + std::string("T = ") + num(m.T) + ": alpha_theta " + show(m.theta) +
             ", alpha_theta - alpha_phi " + show({d.value, d.se}, 2) + " (" + how + ")";
    parts3.push_back(judge({true, d.value, d.se, d.runs, effect::kAlphaEqual}));
    labels.push_back("T = " + num(m.T));
    if (m.phi.ok() && m.phi.se > 0) {
      x.push_back(std::log10(m.T)), y.push_back(m.phi.v), se.push_back(m.phi.se);
      fewest = fewest == 0 ? m.runs : std::min(fewest, m.runs);
    }
  }
  const SlopeFit rise = x.size() >= 2 ? fitSlope(x, y, se) : SlopeFit{};
  if (rise.ok()) phi += "; slope per decade of T " + show({rise.slope, rise.slope_se}, 2);
  const Verdict missing{VerdictKind::None, {}, {}, "not yet run (parts a3d-*)"};
  std::vector<Finding> out;
  out.push_back(judged("a3d-rise", "Fig. a3D: alpha_phi(T) at (w, H') = (30, 30) behaves as alpha in Fig. a2D",
                       "rises as T decreases", rows.empty() ? "-" : phi, runs,
                       rise.ok() ? judge({false, -rise.slope, rise.slope_se, fewest, effect::kAlphaPerDecadeT}) : missing));
  out.push_back(judged("a3d-theta", "§6: S_theta is proportional to S_phi at low f", "alpha_theta = alpha_phi",
                       rows.empty() ? "-" : theta, runs, rows.empty() ? missing : judgeAll(parts3, labels)));
  return out;
}

// alpha's error tested by repetition (issue 29 item 6): each independent set of runs at
// (80, 20, 80) from fed piles with the a2d-* analysis (series of 1e4 after 1000 sampled every
// 0.1: the a2d-* point, pile-state-*'s fed point, the replicate-* parts; each set its own piles
// and run seeds; ta-sample-interval's 5 runs at that interval are left out, fewer than the
// bound below wants) as one alpha with its error between its runs. Rule, fixed before the third
// set ran: chi2 of the sets about their weighted mean, dof = sets - 1, against dof + 2 sqrt(2
// dof), scaled by (n - 1) / (n - 3) because each set's error is itself estimated from n runs (n
// the fewest; chi2's mean is about dof times that); beyond it the errors are understated, by
// about sqrt(chi2 / its mean); within it they hold.
Finding alphaErrorFinding(const std::map<std::string, Part>& parts) {
  struct Set {
    std::string part;
    Measure alpha;
    double within;
    int runs;
  };
  std::vector<Set> sets;
  std::vector<const Part*> behind;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "a2d-") && !startsWith(name, "pile-state-") && !startsWith(name, "replicate-")) continue;
    const nlohmann::json grid = atPath(p.part, "sweep.grid");
    if (seriesLength(p) != 10000 || baseRunNumber(p, "transient") != 1000) continue;
    bool counted = false;
    for (std::size_t r = 0; r < p.results.rows.size(); ++r) {
      if (p.value(p.results, r, "scene.table_width") != 80 || p.value(p.results, r, "scene.feed.interval") != 80 ||
          p.textValue(p.results, r, "scene.pile.preparation") != "fed")
        continue;
      const double H = p.value(p.results, r, "scene.feed.height"), dt_s = p.value(p.results, r, "run.sample_interval");
      if ((std::isfinite(H) && H != 20) || (std::isfinite(dt_s) && dt_s != 0.1)) continue;
      const Measure a = alphaOf(p, r, "alpha");
      if (!a.ok() || !(a.se > 0)) continue;
      // Within the runs: the children at this row's grid value, where the grid has one axis.
      const std::string field = grid.is_array() && grid.size() == 1 && grid[0].contains("field") && grid[0]["field"].is_string()
                                    ? grid[0]["field"].get<std::string>()
                                    : "";
      // The runs behind it: the replicas that succeeded, where results.csv says.
      const double ok = p.results.number(r, "replicas_successful");
      sets.push_back({name, a, field.empty() ? std::nan("") : alphaWithin(p, field, p.textValue(p.results, r, field)),
                      std::isfinite(ok) && ok >= 0 ? static_cast<int>(ok) : p.replicas()});
      if (!counted) behind.push_back(&p), counted = true;
    }
  }
  std::string ours;
  double sw = 0, swy = 0;
  int fewest = 0;
  for (const Set& s : sets) {
    ours += (ours.empty() ? "" : "; ") + std::string("`") + s.part + "` " + show(s.alpha) + withinText(s.alpha.se, s.within) +
            " [" + std::to_string(s.runs) + " runs]";
    sw += 1 / (s.alpha.se * s.alpha.se), swy += s.alpha.v / (s.alpha.se * s.alpha.se);
    fewest = fewest == 0 ? s.runs : std::min(fewest, s.runs);
  }
  std::string verdict = "not yet run (two sets at least: a2d-w80-T80, pile-state-w80-T80, replicate-w80-T80)";
  if (sets.size() >= 2) {
    const double mean = swy / sw;
    double chi2 = 0, zMax = 0;
    for (std::size_t a = 0; a < sets.size(); ++a) {
      chi2 += std::pow((sets[a].alpha.v - mean) / sets[a].alpha.se, 2);
      for (std::size_t b = a + 1; b < sets.size(); ++b) zMax = std::max(zMax, std::abs(zScore(sets[a].alpha, sets[b].alpha)));
    }
    const int dof = static_cast<int>(sets.size()) - 1;
    const double bound = fewest > 3 ? (dof + 2 * std::sqrt(2.0 * dof)) * (fewest - 1.0) / (fewest - 3.0) : std::nan("");
    const double expected = fewest > 3 ? dof * (fewest - 1.0) / (fewest - 3.0) : std::nan("");
    const double scale = std::sqrt(std::max(1.0, chi2 / dof));  // understated: the mean's error from the sets' scatter
    ours += "; weighted mean " + show({mean, 1 / std::sqrt(sw)}) +
            (chi2 > bound ? " (± " + num(scale / std::sqrt(sw), 2) + " from the sets' scatter)" : std::string()) + ", chi2 " +
            num(chi2, 2) + " on " + std::to_string(dof) + " dof (largest pairwise |z| " + num(zMax, 2) + ")";
    verdict = !std::isfinite(bound) ? "n/a: a set's error comes from 3 runs or fewer"
              : chi2 > bound ? "understated: chi2 " + num(chi2, 2) + " beyond its bound " + num(bound, 2) +
                                   "; the sets scatter about " + num(std::sqrt(chi2 / expected), 2) +
                                   " times what their errors say (sqrt of chi2 over its mean " + num(expected, 2) + ")"
                             : "hold: chi2 " + num(chi2, 2) + " within its bound " + num(bound, 2) + " (" + std::to_string(sets.size()) +
                                   " sets)";
  }
  return {"alpha's error at (80, 20, 80): independent sets of fed piles agree within their errors (not in the paper)",
          "chi2 of the sets about their mean within dof + 2 sqrt(2 dof), times (n - 1) / (n - 3) for errors from n runs",
          ours.empty() ? "-" : ours, runsOf(behind), verdict, "", VerdictKind::None};
}

}  // namespace

std::vector<Finding> alphaFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                   std::string& sections) {
  std::string runs;
  double hours = 0;
  const std::vector<AlphaPoint> points = a2dPoints(parts, runs, hours);
  std::vector<Finding> out = a2dFindings(points, runs, hours, plotDir, sections);
  for (Finding& f : feedFindings(parts)) out.push_back(std::move(f));
  out.push_back(alphaErrorFinding(parts));
  for (Finding& f : threeDFindings(parts)) out.push_back(std::move(f));
  return out;
}

}  // namespace sandpile::study
