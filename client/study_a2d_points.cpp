// The points of Fig. a2D as the report reads them from the a2d-* parts (study_parts.h,
// AlphaPoint): each point's pooled alpha, T_a and f(w), its replicas' own values, and T* from
// the same width's T = 80 point.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "study_parts.h"

namespace sandpile::study {

std::vector<AlphaPoint> a2dPoints(const std::map<std::string, Part>& parts, std::string& runs, double& hours) {
  std::vector<AlphaPoint> points;
  std::vector<const Part*> behind;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "a2d-")) continue;
    behind.push_back(&p);
    hours += p.coreHours();
    for (std::size_t r = 0; r < p.results.rows.size(); ++r) {
      AlphaPoint q;
      q.w = p.value(p.results, r, "scene.table_width");
      q.T = p.value(p.results, r, "scene.feed.interval");
      q.alpha = {p.results.number(r, "alpha"), p.results.number(r, "alpha_stderr")};
      q.T_a = {p.results.number(r, "T_a"), p.results.number(r, "T_a_stderr")};
      q.f_w = {p.results.number(r, "f_w"), p.results.number(r, "f_w_stderr")};
      q.part = name;
      q.alpha_K = {p.results.number(r, "alpha_K"), p.results.number(r, "alpha_K_stderr")};
      q.runs = p.replicas();
      for (std::size_t c = 0; c < p.children.rows.size(); ++c) {
        if (p.value(p.children, c, "scene.table_width") != q.w || p.value(p.children, c, "scene.feed.interval") != q.T ||
            p.children.text(c, "status") != "successful")
          continue;
        q.child_alpha.push_back(p.children.number(c, "alpha"));
        q.child_alpha_K.push_back(p.children.number(c, "alpha_K"));
        q.child_alpha_se.push_back(p.children.number(c, "alpha_stderr"));
        q.child_T_a.push_back(p.children.number(c, "T_a"));
        q.child_T_a_runs.push_back(p.children.number(c, "T_a_runs"));
      }
      points.push_back(std::move(q));
    }
  }
  // The parts that prepared the piles of a width measured here (piles-w160) are runs behind
  // these points too.
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "piles-w")) continue;
    const double w = p.value(p.results, 0, "scene.table_width");
    if (std::any_of(points.begin(), points.end(), [&](const AlphaPoint& q) { return q.w == w; })) {
      behind.push_back(&p);
      hours += p.coreHours();
    }
  }
  if (!behind.empty()) runs += (runs.empty() ? "" : "; ") + runsOf(behind);
  std::sort(points.begin(), points.end(), [](const AlphaPoint& a, const AlphaPoint& b) {
    return a.w != b.w ? a.w < b.w : a.T < b.T;
  });
  // The paper's T* = T_a / f(w) at T = 80 of the same w, whichever part holds that point; f(w)
  // from the fw-* series when every width has one (the paper's f(w) is of series of 2e6).
  const std::map<double, LongFw> fw = longFw(parts);
  const bool useLong = !points.empty() && std::all_of(points.begin(), points.end(), [&](const AlphaPoint& q) {
    const auto it = fw.find(q.w);
    return it != fw.end() && it->second.f_w.ok() && it->second.f_w.v > 0;
  });
  for (AlphaPoint& q : points)
    for (const AlphaPoint& ref : points)
      if (ref.w == q.w && ref.T == 80 && ref.T_a.ok()) {
        const double f = useLong ? fw.at(q.w).f_w.v : ref.f_w.v;
        if (!(std::isfinite(f) && f > 0)) continue;
        q.T_star = ref.T_a.v / f;
        q.T_star_f_w = f;
        q.T_star_f_w_length = useLong ? fw.at(q.w).length : seriesLength(parts.at(ref.part));
      }
  return points;
}

}  // namespace sandpile::study
