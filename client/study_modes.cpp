// The report's modes: long-lived modes at small and large T (Fig. tklkr) and the mode memory
// of §4.3 (Tables SM1, SM2, and how often C is the mode before the stop). Parts: modes-w80-T2,
// modes-w80-T80 (and modes-w80-T80-long: series of 10 Δt), mode-memory-w80-T2 (and its
// continuations mode-memory-w80-T2-*, pooled with it).
#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include "study_parts.h"
#include "svg_plot.h"

namespace sandpile::study {

// A fraction pooled over runs: sum of counts / sum of totals, jackknifed over the runs.
RunEstimate pooledFraction(const std::vector<double>& counts, const std::vector<double>& totals) {
  double c = 0, n = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) c += counts[i], n += totals[i];
  if (!(n > 0)) return {};
  return jackknife(counts.size(), c / n, [&](std::size_t k) { return (c - counts[k]) / (n - totals[k]); });
}

namespace {

// Long-lived modes: each run's mean L or R mode duration (its left and right modes together),
// log10 of it in units of T, averaged over the runs with its error between them; the paper's
// effect: modes lasting Δt = 50 T, the window it calls sufficiently large against T. The
// window's share of each series says how many of the samples have truncated windows.
// `reading`: "" for the part of series of 1e4, else the row's key suffix and what its series are.
Finding modeFinding(const std::map<std::string, Part>& parts, const std::string& name, double T, double gamma,
                    const std::string& plotDir, std::string& figures, const std::string& reading = "",
                    const std::string& readingText = "") {
  const std::string key = "modes-T" + num(T) + reading;
  const std::string result =
      "Fig. tklkr: long-lived modes at (80, 20, " + num(T) + "), Δt = 50T, γ = " + num(gamma) + readingText;
  const std::string paper = "L and R modes lasting long against T";
  const auto it = parts.find(name);
  if (it == parts.end()) return judged(key, result, paper, "-", "", {VerdictKind::None, {}, {}, "not yet run (part " + name + ")"});
  const Part& p = it->second;
  std::string ours;
  std::vector<double> perRun;
  int without = 0;
  double window = std::nan("");
  for (std::size_t r = 0; r < p.children.rows.size(); ++r) {
    window = p.children.number(r, "mode_window");
    ours += (ours.empty() ? "" : "; ") + std::string("L ") + num(p.children.number(r, "mode_left"), 2) + ", R " +
            num(p.children.number(r, "mode_right"), 2) + ", C " + num(p.children.number(r, "mode_competitive"), 2) +
            " of the time";
    double modes = 0, time = 0;
    for (const char* side : {"left", "right"}) {
      const double runs = p.children.number(r, std::string("mode_") + side + "_runs");
      const double mean = p.children.number(r, std::string("mode_") + side + "_mean");
      if (runs > 0) {
        ours += std::string(", ") + side + " modes: " + num(runs, 3) + " lasting " + num(mean / T, 3) + " T on average";
        modes += runs, time += runs * mean;
      }
    }
    if (modes > 0) perRun.push_back(std::log10(time / modes / T));
    else ++without;
  }
  const RunEstimate m = runMean(perRun);
  const double length = seriesLength(p);
  ours += "; log10 of the mean L or R mode duration in T over the runs " + show({m.value, m.se}, 2);
  if (without > 0) ours += " (" + std::to_string(without) + " runs without an L or R mode left out)";
  if (std::isfinite(window) && length > 0)
    ours += "; Δt is " + num(100 * window / length, 2) + " % of each series, the share of its samples whose window is truncated";
  for (std::size_t k = 0; k < p.series.size(); ++k)
    for (const char* channel : {"k_l", "k_r"}) {
      if (p.series[k].rows.empty()) continue;  // a child without a series (it failed)
      SeriesPlot plot;
      plot.name = channel;
      plot.unit = "m g d";
      plot.title = std::string(channel) + " at (80, 20, " + num(T) + ")";
      for (std::size_t r = 0; r < p.series[k].rows.size(); ++r) {
        plot.t.push_back(p.series[k].number(r, "t"));
        plot.y.push_back(p.series[k].number(r, channel));
      }
      const std::string file = name + "-" + channel + ".svg";
      std::ofstream(plotDir + "/" + file, std::ios::trunc) << seriesSvg(plot);
      figures += "![" + std::string(channel) + " at T = " + num(T) + "](reproduction/" + file + ")\n";
    }
  return judged(key, result, paper, ours, p.runs(),
                m.ok() ? judge({false, m.value, m.se, m.runs, std::log10(effect::kModeLength)})
                       : Verdict{VerdictKind::None, {}, {}, "n/a: no run with an L or R mode"});
}

struct PaperFraction {
  const char* table;
  const char* after;
  double fraction;
};
constexpr PaperFraction kPaper[] = {{"SM1", "same", 0.58}, {"SM1", "C", 0.40}, {"SM1", "contrary", 0.02},
                                    {"SM2", "C", 0.72}, {"SM2", "L or R", 0.28}};
constexpr double kPaperTotal[] = {139, 211};  // SM1, SM2
// The effect each table shows: SM1 the same mode against the contrary one (58 % against 2 %),
// SM2 C staying C against turning L or R (72 % against 28 %).
constexpr double kPaperEffect[] = {effect::kSm1, effect::kSm2};


std::vector<Finding> memoryFindings(const std::map<std::string, Part>& parts, std::string& sections) {
  // mode-memory-w80-T2 and its continuations (mode-memory-w80-T2-SUFFIX, more replicas of the
  // same sweep by replica_offset), their stop tables joined row by row (each row names its job).
  // A continuation joins only when its sweep is the first's but for replica_offset, and its
  // table has the first's columns; one that does not is named in the section.
  std::vector<const Part*> behind;
  std::string leftOut;
  CsvTable m;
  const auto sweepOf = [](const Part& p) {
    nlohmann::json sweep = atPath(p.part, "sweep");
    if (sweep.is_object()) sweep.erase("replica_offset");
    return sweep;
  };
  const auto first = parts.find("mode-memory-w80-T2");
  if (first != parts.end() && first->second.memory) {
    m.header = first->second.memory->header;
    for (const auto& [name, part] : parts) {
      if (name != "mode-memory-w80-T2" && !startsWith(name, "mode-memory-w80-T2-")) continue;
      if (!part.memory || part.memory->header != m.header || sweepOf(part) != sweepOf(first->second)) {
        leftOut += (leftOut.empty() ? "" : ", ") + std::string("`") + name + "`";
        continue;
      }
      behind.push_back(&part);
      m.rows.insert(m.rows.end(), part.memory->rows.begin(), part.memory->rows.end());
    }
  }
  const std::string memoryRuns = runsOf(behind);
  const char* titles[] = {"Table SM1: the mode after the restart, L or R before the stop, at (80, 20, 2)",
                          "Table SM2: the mode after the restart, C before the stop, at (80, 20, 2)"};
  const char* keys[] = {"sm1", "sm2"};
  const char* paperText[] = {"same 58 %, C 40 %, contrary 2 % (139 data)", "C 72 %, L or R 28 % (211 data)"};
  const std::string shareTitle = "§4.3: the competitive mode appears more frequently than L or R (before the stop, at (80, 20, 2))";
  const std::string sharePaper = "C before the stop in 211 of 350 = 0.60";
  const Verdict missing{VerdictKind::None, {}, {}, "not yet run (part mode-memory-w80-T2)"};
  if (behind.empty())
    return {judged(keys[0], titles[0], paperText[0], "-", "", missing), judged(keys[1], titles[1], paperText[1], "-", "", missing),
            judged("c-share", shareTitle, sharePaper, "-", "", missing)};
  // Per run (job): "SM1/same" -> count, "SM1" -> total.
  std::vector<std::string> jobs;
  std::map<std::string, std::map<std::string, double>> byJob;
  for (std::size_t r = 0; r < m.rows.size(); ++r) {
    const std::string job = m.text(r, "job");
    if (!byJob.count(job)) jobs.push_back(job);
    byJob[job][m.text(r, "table") + "/" + m.text(r, "after")] += m.number(r, "count");
    byJob[job][m.text(r, "table")] += m.number(r, "count");
  }
  const auto perJob = [&](const std::string& what) {
    std::vector<double> v;
    for (const std::string& j : jobs) v.push_back(byJob[j].count(what) ? byJob[j][what] : 0.0);
    return v;
  };
  const auto sum = [](const std::vector<double>& v) {
    double s = 0;
    for (const double x : v) s += x;
    return s;
  };
  const int runs = static_cast<int>(jobs.size());
  std::vector<Finding> out;
  sections += "## Tables SM1 and SM2\n\nPooled over the " + std::to_string(runs) + " children of `mode-memory-w80-T2*` (counts added); "
              "the error of a fraction is the jackknife's over the children (each child's stops one unit), with the binomial "
              "error that treats every stop as independent beside it; z is the difference from the paper over that error "
              "and the paper's binomial one combined. Two readings of \"the mode before the stop and "
              "after the restart\": the last Δt fed before the stop and the first Δt fed after the restart (SM1, SM2), "
              "and the mode at the stop and restart samples themselves, each window centred there, half of it in the "
              "pause (SM1 centred, SM2 centred: the paper's mode at time t, §4.2)." +
              (leftOut.empty() ? std::string()
                               : " Left out, their sweep or their table's columns not `mode-memory-w80-T2`'s: " + leftOut + ".") +
              "\n\n"
              "| table | after | ours | between runs | binomial | paper | z |\n|---|---|---|---|---|---|---|\n";
  std::vector<Finding> shares;
  for (const std::string reading : {"", " centred"}) {
    for (int t = 0; t < 2; ++t) {
      const std::string table = (t == 0 ? "SM1" : "SM2") + reading;
      const std::string title = std::string(titles[t]) + (reading.empty() ? "" : "; windows centred at the stop and restart");
      const std::string key = std::string(keys[t]) + (reading.empty() ? "" : "-centred");
      const std::vector<double> totals = perJob(table);
      const double n = sum(totals);
      bool collected = false;
      for (const auto& [job, c] : byJob) collected = collected || c.count(table);
      if (!collected) {  // collected before the centred reading was added
        out.push_back(judged(key, title, paperText[t], "-", memoryRuns,
                             {VerdictKind::None, {}, {}, "not yet run (part mode-memory-w80-T2 run again)"}));
        continue;
      }
      std::string ours;
      std::vector<Verdict> v;
      std::vector<std::string> labels;
      for (const PaperFraction& f : kPaper) {
        if (table.rfind(f.table, 0) != 0) continue;
        const std::vector<double> counts = perJob(table + "/" + f.after);
        const RunEstimate q = pooledFraction(counts, totals);
        const double binomial = std::sqrt(q.value * (1 - q.value) / n);
        const double paperSe = std::sqrt(f.fraction * (1 - f.fraction) / kPaperTotal[t]);
        const double se = std::hypot(q.se, paperSe);
        ours += (ours.empty() ? "" : ", ") + std::string(f.after) + " " + show({q.value, q.se}, 2) + withinText(q.se, binomial);
        sections += "| " + table + " | " + f.after + " | " + num(sum(counts), 4) + " / " + num(n, 4) + " = " + num(q.value, 2) +
                    " | " + num(q.se, 2) + " | " + num(binomial, 2) + " | " + num(f.fraction, 2) + " | " +
                    num((q.value - f.fraction) / se, 2) + " |\n";
        v.push_back(judge({true, q.value - f.fraction, se, runs, kPaperEffect[t], 0, paperSe}));
        labels.push_back(f.after);
      }
      ours += " (" + num(n, 4) + " data, " + std::to_string(runs) + " runs)";
      out.push_back(judged(key, title, paperText[t], ours, memoryRuns, judgeAll(v, labels)));
    }
    // How often C is the mode before the stop: SM2's data over SM1's and SM2's, against one
    // half (C more frequent than L or R); the paper's effect 211 / 350 - 1/2.
    const std::vector<double> c = perJob("SM2" + reading), lr = perJob("SM1" + reading);
    std::vector<double> both(c.size());
    for (std::size_t i = 0; i < c.size(); ++i) both[i] = c[i] + lr[i];
    const RunEstimate share = pooledFraction(c, both);
    const double total = sum(both);
    const std::string key = std::string("c-share") + (reading.empty() ? "" : "-centred");
    const std::string title = shareTitle + (reading.empty() ? "" : "; windows centred at the stop");
    if (!(total > 0)) {
      shares.push_back(judged(key, title, sharePaper, "-", memoryRuns, {VerdictKind::None, {}, {}, "not yet run"}));
      continue;
    }
    shares.push_back(judged(key, title, sharePaper,
                            "C before the stop in " + num(sum(c), 4) + " of " + num(total, 4) + " = " + show({share.value, share.se}, 2) +
                                withinText(share.se, std::sqrt(share.value * (1 - share.value) / total)) + " (" +
                                std::to_string(runs) + " runs)",
                            memoryRuns, judge({false, share.value - 0.5, share.se, runs, effect::kCShare})));
  }
  for (Finding& f : shares) out.push_back(std::move(f));
  sections += "\n";
  return out;
}

}  // namespace

std::vector<Finding> modeFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                  std::string& sections) {
  std::string figures;
  std::vector<Finding> out = {modeFinding(parts, "modes-w80-T2", 2, 0.8, plotDir, figures),
                              modeFinding(parts, "modes-w80-T80", 80, 0.6, plotDir, figures)};
  // The T = 80 modes from series ten times Δt (issue 29 item 6), a row of their own once run.
  if (parts.count("modes-w80-T80-long"))
    out.push_back(modeFinding(parts, "modes-w80-T80-long", 80, 0.6, plotDir, figures, "-long", " (series of 10 Δt)"));
  if (!figures.empty()) sections += "## Fig. tklkr\n\n" + figures + "\n";
  for (Finding& f : memoryFindings(parts, sections)) out.push_back(std::move(f));
  return out;
}

}  // namespace sandpile::study
