// The report's row on f(w) against the length of the series (Fig. SD's f(w) is of one length,
// the paper's 2e6), its figure and CSV, from the fw-* parts' f-w-length.csv (fetch.f_w_lengths).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "study_parts.h"
#include "svg_plot.h"

namespace sandpile::study {

// f(w) against the length of the series (Fig. SD's f(w) is of one length, 2e6): the fw-* parts'
// f-w-length.csv, each length's windows of every child pooled (mean over the windows, error
// from their spread, the windows taken as independent). Per w, f at the longest length L is
// compared with f at the longest length up to L / 4: still growing when above it by more than
// 2 combined errors (the two taken as independent, which overstates the error of the
// difference: a window of L holds the shorter ones). b = ln(f(L) / f(L')) / ln(L / L').
Finding fwLengthFinding(const std::map<std::string, Part>& parts, const std::string& plotDir, std::string& sections) {
  const std::string result = "Fig. SD: f(w) against the length of the series at (20, 80) (not in the paper)";
  const std::string paper = "one length, 2e6";
  struct Pool {
    double n = 0, sum = 0, ss = 0;  // windows, sum of n m, sum of (n - 1) s^2 + n m^2
    int children = 0;
  };
  std::map<double, std::map<double, Pool>> byW;  // w, length
  std::map<double, std::string> partOf;
  std::vector<const Part*> behind;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "fw-") || !p.f_w_length) continue;
    const CsvTable& t = *p.f_w_length;
    bool used = false;
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      const double w = p.value(t, r, "scene.table_width"), L = t.number(r, "length"), n = t.number(r, "windows"),
                   m = t.number(r, "f_w"), sd = t.number(r, "f_w_sd");
      if (!(std::isfinite(w) && L > 0 && n >= 1 && std::isfinite(m) && std::isfinite(sd))) continue;
      Pool& q = byW[w][L];
      q.n += n, q.sum += n * m, q.ss += (n - 1) * sd * sd + n * m * m;
      ++q.children;
      partOf[w] = name;
      used = true;
    }
    if (used) behind.push_back(&p);
  }
  if (byW.empty()) return {result, paper, "-", "", "not yet run (parts fw-* with fetch.f_w_lengths)", "", VerdictKind::None};
  std::ofstream csv(plotDir + "/fw-length.csv", std::ios::trunc);
  csv << "# f(w) at (20, 80) against the series length: windows of that length of the fw-* parts' series, pooled "
         "over their children\n# units: w=d length=sqrt(d/g) f_w=particles f_w_stderr=particles\n"
         "w,length,windows,children,f_w,f_w_stderr,part\n";
  PointsPlot plot;
  plot.title = "Fig. SD: f(w) against the length of the series, (H, T) = (20, 80)";
  plot.x_label = "length [sqrt(d/g)]";
  plot.y_label = "f(w) [particles]";
  plot.log_x = true;
  // growing: z > 2; level: not; within / beyond: f at the paper's 2e6 by b from our longest
  // length, f(L) (2e6 / L)^b, within one error of f(L) or beyond it (by how much).
  std::string ours, growing, level, within, beyond;
  const auto add = [](std::string& list, const std::string& item) { list += (list.empty() ? "" : ", ") + item; };
  for (const auto& [w, byL] : byW) {
    PointsLine line{"w = " + num(w, 4), {}, {}, {}};
    std::map<double, Measure> f;
    std::string text;
    for (const auto& [L, q] : byL) {
      const double mean = q.sum / q.n;
      const double se = q.n > 1 ? std::sqrt(std::max(0.0, q.ss - q.n * mean * mean) / (q.n - 1) / q.n) : std::nan("");
      f[L] = {mean, se};
      csv << num(w, 6) << "," << num(L, 6) << "," << num(q.n, 8) << "," << q.children << "," << num(mean, 6) << ","
          << num(se, 4) << "," << partOf[w] << "\n";
      line.x.push_back(L), line.y.push_back(mean), line.y_err.push_back(se);
      text += (text.empty() ? "" : ", ") + show(f[L]) + " [" + num(L, 3) + "]";
    }
    plot.lines.push_back(line);
    const auto longest = std::prev(f.end());
    const auto shorter = std::find_if(f.rbegin(), f.rend(), [&](const auto& e) { return e.first <= longest->first / 4; });
    if (shorter != f.rend()) {
      const Measure& fL = longest->second;
      const double z = zScore(fL, shorter->second);
      const double b = std::log(fL.v / shorter->second.v) / std::log(longest->first / shorter->first);
      const double at2e6 = fL.v * std::pow(2e6 / longest->first, b);
      text += "; from " + num(shorter->first, 3) + " to " + num(longest->first, 3) + ": z = " + num(z, 2) +
              ", as length^" + num(b, 2) + ", so about " + num(at2e6, 3) + " at 2e6";
      const std::string wText = "w = " + num(w, 4);
      add(z > 2 ? growing : level, wText);
      if (std::abs(at2e6 - fL.v) <= fL.se) add(within, wText);
      else add(beyond, wText + " (" + (at2e6 > fL.v ? "+" : "") + num(100 * (at2e6 / fL.v - 1), 2) + " %)");
    }
    ours += (ours.empty() ? "" : "; ") + std::string("w = ") + num(w, 4) + ": " + text;
  }
  std::ofstream(plotDir + "/fw-length.svg", std::ios::trunc) << pointsSvg(plot);
  sections += "## Fig. SD: f(w) against the length of the series\n\n![f(w) against the series length](reproduction/fw-length.svg)\n\n"
              "f(w) of windows of each length cut from the fw-* parts' series of N_l and N_r (as many whole windows as a "
              "series holds, pooled over its children; errors from the windows' spread): "
              "[reproduction/fw-length.csv](reproduction/fw-length.csv).\n\n";
  std::string verdict = "not in the paper";
  if (!growing.empty()) verdict += "; still growing over the last factor 4 of our length (z > 2) at " + growing;
  if (!level.empty()) verdict += "; no significant growth over the last factor 4 of our length at " + level;
  if (!within.empty()) verdict += "; f(w) at the paper's 2e6, by that growth, within our error at " + within;
  if (!beyond.empty()) verdict += "; beyond our error at " + beyond;
  return {result, paper, ours, runsOf(behind), verdict, "", VerdictKind::None};
}

}  // namespace sandpile::study
