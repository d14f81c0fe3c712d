// The report's exponents: Fig. a2D and Fig. aTaTs (study_a2d.cpp), the feed cases (Figs. dwdl1,
// dwdl2) and 3D (Fig. a3D). Parts: a2d-* (alpha against T per w), feed-T2 / feed-T80 (the feed
// position cases), a3d-* (3D).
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

}  // namespace

std::vector<Finding> alphaFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                   std::string& sections) {
  std::string runs;
  double hours = 0;
  const std::vector<AlphaPoint> points = a2dPoints(parts, runs, hours);
  std::vector<Finding> out = a2dFindings(points, runs, hours, plotDir, sections);
  for (Finding& f : feedFindings(parts)) out.push_back(std::move(f));
  for (Finding& f : threeDFindings(parts)) out.push_back(std::move(f));
  return out;
}

}  // namespace sandpile::study
