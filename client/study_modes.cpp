// The report's modes: long-lived modes at small and large T (Fig. tklkr) and the mode memory
// of §4.3 (Tables SM1, SM2). Parts: modes-w80-T2, modes-w80-T80, mode-memory-w80-T2.
#include <fstream>
#include <string>

#include "study_parts.h"
#include "svg_plot.h"

namespace sandpile::study {
namespace {

Finding modeFinding(const std::map<std::string, Part>& parts, const std::string& name, double T, double gamma,
                    const std::string& plotDir, std::string& figures) {
  const std::string result = "Fig. tklkr: long-lived modes at (80, 20, " + num(T) + "), Δt = 50T, γ = " + num(gamma);
  const auto it = parts.find(name);
  if (it == parts.end()) return {result, "L and R modes lasting long against T", "-", "", "not yet run (part " + name + ")"};
  const Part& p = it->second;
  std::string ours;
  bool longLived = false;
  for (std::size_t r = 0; r < p.children.rows.size(); ++r) {
    const double window = p.children.number(r, "mode_window");
    ours += (ours.empty() ? "" : "; ") + std::string("L ") + num(p.children.number(r, "mode_left"), 2) + ", R " +
            num(p.children.number(r, "mode_right"), 2) + ", C " + num(p.children.number(r, "mode_competitive"), 2) +
            " of the time";
    for (const char* side : {"left", "right"}) {
      const double runs = p.children.number(r, std::string("mode_") + side + "_runs");
      const double mean = p.children.number(r, std::string("mode_") + side + "_mean");
      if (runs > 0) {
        ours += std::string(", ") + side + " modes: " + num(runs, 3) + " lasting " + num(mean / T, 3) + " T on average";
        if (mean >= window) longLived = true;
      }
    }
  }
  for (std::size_t k = 0; k < p.series.size(); ++k)
    for (const char* channel : {"k_l", "k_r"}) {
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
  return {result, "L and R modes lasting long against T", ours, p.runs(),
          longLived ? "agrees: an L or R mode lasts at least Δt on average" : "differs: no L or R mode lasting Δt on average"};
}

struct PaperFraction {
  const char* table;
  const char* after;
  double fraction;
};
constexpr PaperFraction kPaper[] = {{"SM1", "same", 0.58}, {"SM1", "C", 0.40}, {"SM1", "contrary", 0.02},
                                    {"SM2", "C", 0.72}, {"SM2", "L or R", 0.28}};
constexpr double kPaperTotal[] = {139, 211};  // SM1, SM2

std::vector<Finding> memoryFindings(const std::map<std::string, Part>& parts, std::string& sections) {
  const auto it = parts.find("mode-memory-w80-T2");
  const char* titles[] = {"Table SM1: the mode after the restart, L or R before the stop, at (80, 20, 2)",
                          "Table SM2: the mode after the restart, C before the stop, at (80, 20, 2)"};
  const char* paperText[] = {"same 58 %, C 40 %, contrary 2 % (139 data)", "C 72 %, L or R 28 % (211 data)"};
  if (it == parts.end() || !it->second.memory)
    return {{titles[0], paperText[0], "-", "", "not yet run (part mode-memory-w80-T2)"},
            {titles[1], paperText[1], "-", "", "not yet run (part mode-memory-w80-T2)"}};
  const Part& p = it->second;
  const CsvTable& m = *p.memory;
  std::map<std::string, double> count, total;  // "SM1/same" -> count; "SM1" -> total
  for (std::size_t r = 0; r < m.rows.size(); ++r) {
    count[m.text(r, "table") + "/" + m.text(r, "after")] += m.number(r, "count");
    total[m.text(r, "table")] += m.number(r, "count");
  }
  std::vector<Finding> out;
  sections += "## Tables SM1 and SM2\n\nPooled over the children of `mode-memory-w80-T2` (counts added); z is the difference "
              "from the paper over the combined binomial errors of both. Two readings of \"the mode before the stop and "
              "after the restart\": the last Δt fed before the stop and the first Δt fed after the restart (SM1, SM2), "
              "and the mode at the stop and restart samples themselves, each window centred there, half of it in the "
              "pause (SM1 centred, SM2 centred: the paper's mode at time t, §4.2).\n\n"
              "| table | after | ours | paper | z |\n|---|---|---|---|---|\n";
  for (const std::string reading : {"", " centred"}) {
    for (int t = 0; t < 2; ++t) {
      const std::string table = (t == 0 ? "SM1" : "SM2") + reading;
      const std::string title = std::string(titles[t]) + (reading.empty() ? "" : "; windows centred at the stop and restart");
      if (!total.count(table)) {  // collected before the centred reading was added
        out.push_back({title, paperText[t], "-", p.runs(), "not yet run (part mode-memory-w80-T2 run again)"});
        continue;
      }
      const double n = total[table];
      std::string ours, bad;
      for (const PaperFraction& f : kPaper) {
        if (table.rfind(f.table, 0) != 0) continue;
        const double c = count[table + "/" + f.after], q = n > 0 ? c / n : std::nan("");
        const double se = std::sqrt(q * (1 - q) / n + f.fraction * (1 - f.fraction) / kPaperTotal[t]);
        const double z = (q - f.fraction) / se;
        ours += (ours.empty() ? "" : ", ") + std::string(f.after) + " " + show({q, std::sqrt(q * (1 - q) / n)}, 2);
        sections += "| " + table + " | " + f.after + " | " + num(c, 4) + " / " + num(n, 4) + " = " + num(q, 2) + " | " +
                    num(f.fraction, 2) + " | " + num(z, 2) + " |\n";
        if (!(std::abs(z) < 2)) bad += (bad.empty() ? "" : ", ") + std::string(f.after);
      }
      ours += " (" + num(n, 4) + " data)";
      std::string verdict = bad.empty() ? "agrees" : "differs: " + bad + " more than 2 combined errors off";
      if (n < kPaperTotal[t]) verdict += "; fewer data than the paper's";
      out.push_back({title, paperText[t], ours, p.runs(), verdict});
    }
  }
  sections += "\n";
  return out;
}

}  // namespace

std::vector<Finding> modeFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                  std::string& sections) {
  std::string figures;
  std::vector<Finding> out = {modeFinding(parts, "modes-w80-T2", 2, 0.8, plotDir, figures),
                              modeFinding(parts, "modes-w80-T80", 80, 0.6, plotDir, figures)};
  if (!figures.empty()) sections += "## Fig. tklkr\n\n" + figures + "\n";
  for (Finding& f : memoryFindings(parts, sections)) out.push_back(std::move(f));
  return out;
}

}  // namespace sandpile::study
