// sandpile-study report: docs/reproduction.md from the parts' committed results (study.h).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "study_parts.h"

namespace sandpile::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

json readJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  return json::parse(in);
}


// How a row is judged: the rules client/study_stats.cpp applies and the effects of
// study_parts.h (namespace effect), each written here once.
std::string rulesText() {
  using namespace effect;
  const auto fixed2 = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    return std::string(b);
  };
  const auto k = [&](int n) { return fixed2(twoErrorFactor(n - 1)); };
  return std::string(
    "## How a row is judged\n\n"
    "**Errors.** Every error is one standard error from the spread between independent runs (replicas). A "
    "per-run statistic's mean has the runs' standard deviation over sqrt(n). A statistic pooled over runs has the "
    "delete-one jackknife's error over the runs: T_a (avalanche runs pooled over series), the SM tables and the C "
    "share (stops pooled over runs). alpha of a pooled periodogram has the engine's error, the spread of the "
    "replicas' own slopes (one segment per replica) over sqrt(n): a jackknife of the pooled fit needs each "
    "replica's periodogram, which the committed results do not hold (a fetch of each child's periodogram would "
    "supply it; the calibration test, tests/study_stats_test.cpp, finds the spread conservative: it covers 0.72 "
    "of synthetic sets at one error where 0.66 is nominal, the jackknife 0.68). f(w) of a point is the mean over its "
    "replicas. alpha_K - alpha and alpha_theta - alpha_phi are paired: the mean over the runs of each run's own "
    "difference. An error computed within the runs (one run's regression, or every avalanche or stop taken as "
    "independent) is shown beside as \"within the runs\" where it is off the error between runs by more than a "
    "factor 1.25.\n\n"
    "**Two calibrated errors** are k se, with k the Student-t factor for the n - 1 degrees of freedom of an error "
    "from n runs that gives the normal's two-error coverage, 95.45 % (k = " + k(2) + " at n = 2, " + k(3) + " at 3, " + k(5) + " at 5, " +
    k(10) + " at 10, " + k(16) + " at 16, 2 as n grows); a comparison of two sets of runs takes the smaller n. **Slopes** are "
    "weighted least squares (weights 1 / se^2), their error from the points' errors, scaled by sqrt(chi2 / dof) "
    "when that is above 1; a trend over several T has one intercept per T and one slope.\n\n"
    "**Verdicts**, with f = " + num(kEffectFraction) + " and E the size of the effect the paper describes (below):\n\n"
    "- A claim of equality (\"the same\", \"about X\"), d = ours - the paper's (or one case - the other): "
    "*agrees* when |d|, less any tolerance the paper's wording gives, is within two calibrated errors and two "
    "calibrated errors are below f E; *differs* when it is beyond two calibrated errors; else *untestable*.\n"
    "- A claim of direction (\"smaller\", \"rises\", \"increases\"), d signed so that the paper says d > 0: "
    "*differs* when d plus two calibrated errors is below f E (even half the paper's effect is excluded: a "
    "significant opposite sign, or an effect significantly smaller than half the paper's); otherwise *agrees* when d "
    "is at least two calibrated errors; else *untestable*.\n"
    "- *Untestable* says how many runs would decide it: the fewest n' with k(n' - 1) se sqrt(n / n') below f E "
    "(equality) or f E / 2 (direction), holding fixed the part of the error our runs do not reduce (the paper's own "
    "counting error); where each run is one long series, the same factor in length would do.\n"
    "- A row of several parts (each width, each T) differs when any part differs, agrees when all agree, else is "
    "untestable, needing the most runs of its parts.\n"
    "- Two rows have rules of their own. Fig. a2D read as a range of T is ordinal: the largest T below 80 at which "
    "alpha is two calibrated errors off alpha(80), w = 160's against each smaller width's. Fig. aTaTs: chi2 of one "
    "quadratic over every width, bounded by dof + 2 sqrt(2 dof) times (n - 1) / (n - 3) (each point's error itself "
    "from n runs); agrees when chi2 against T / T* is within the bound and chi2 against T is not, differs when "
    "against T / T* it is beyond, untestable when both are within (n' = n (bound - dof') / (chi2_T - dof'), "
    "dof' = dof (n - 1) / (n - 3)).\n\n"
    "**The effects E**, from the paper's text alone (its figures are missing):\n\n"
    "- alpha spans about 1 over the paper's T: the prior paper (nlin/0506005) has it rise to -1 as T falls, a top "
    "that wanders as a random walk gives -2. \"The same exponent\" and \"smaller\" (Figs. dwdl1/dwdl2, "
    "alpha_theta = alpha_phi, alpha_K about alpha, the range at w = 160): E = " + num(kAlphaEqual) + ".\n"
    "- \"Rises as T decreases\" and \"drastically below T = 10\": E = " + num(kAlphaPerDecadeT) + " per decade of T, the span over the "
    "figure's two decades; \"drastically\" is the slope below T = 10 steeper than the slope above by that.\n"
    "- \"Tends to decrease with w\": alpha lower by " + num(kAlphaSpan / 2) + " from w = 20 to 160, E = " +
    num(kAlphaPerDecadeW, 2) + " per decade of w, every width and every T in one fit; at (160, 20, 5) against a width w, E = " +
    num(kAlphaPerDecadeW, 2) + " log10(160 / w).\n"
    "- T_a \"around 5.0\": a tolerance of " + num(kT_aTolerance) + " (" + num(100 * kT_aTolerance / kT_aValue) + " %) and E = " + num(kT_aEffect) + ", at every sample interval measured (the paper does "
    "not give its own).\n"
    "- f(w) \"increases with w\": d log f / d log w, E = " + num(kFwPower) + " (f proportional to w, an avalanche growing with the "
    "slope).\n"
    "- k_l at w = 160 \"clearly smaller\": log(k_l(20) / k_l(160)), E = log " + num(kKlwRatio) + ".\n"
    "- Modes \"long against T\": log10 of the mean L or R mode duration in units of T, E = log10 " + num(kModeLength) + " (the paper's "
    "Δt = 50 T, \"sufficiently large in comparison with T\").\n"
    "- Tables SM1 and SM2: each entry against the paper's with the paper's binomial error (139 and 211 data); E "
    "the contrast each table shows, 0.58 - 0.02 = " + num(kSm1, 2) + " (same against contrary) and 0.72 - 0.28 = " +
    num(kSm2, 2) + " (C staying "
    "C against turning L or R).\n"
    "- \"The competitive mode appears more frequently than the left or right mode\": the share of C before the "
    "stop - 1/2, E = 211 / 350 - 1/2 = " + fixed2(kCShare) + ".\n\n"
    "Rows not in the paper (the pile's state, what T_a is made of, f(w) against the length) keep their own z "
    "tests and are not counted.\n\n");
}

// The closing note: the verdicts before these rules (verdicts-before.csv: key, verdict, rule)
// against the findings', counted, and each row whose verdict changed.
std::string closingNote(const std::vector<Finding>& findings, const std::string& beforeCsv) {
  if (!fs::exists(beforeCsv)) return "";
  const CsvTable before = readCsv(beforeCsv);
  std::map<std::string, std::pair<std::string, std::string>> was;  // key -> (verdict, rule)
  std::map<std::string, int> beforeCount, afterCount, afterOld;
  for (std::size_t r = 0; r < before.rows.size(); ++r) {
    was[before.text(r, "key")] = {before.text(r, "verdict"), before.text(r, "rule")};
    ++beforeCount[before.text(r, "verdict")];
  }
  std::string changed, added;
  int after = 0, old = 0;
  for (const Finding& f : findings) {
    if (f.key.empty() || f.kind == VerdictKind::None) continue;
    const std::string now = verdictName(f.kind);
    ++after, ++afterCount[now];
    const auto it = was.find(f.key);
    if (it == was.end()) {
      added += "- " + cellText(f.result) + ": **" + now + "** (new row). " + cellText(f.verdict) + "\n";
      continue;
    }
    ++old, ++afterOld[now];
    if (it->second.first != now)
      changed += "- " + cellText(f.result) + ": " + it->second.first + " → **" + now + "**. Before: " + it->second.second +
                 ". Now: " + cellText(f.verdict) + "\n";
  }
  const auto counts = [](std::map<std::string, int>& c, int of) {
    return std::to_string(c["agrees"]) + " agree, " + std::to_string(c["differs"]) + " differ, " +
           std::to_string(c["untestable"]) + " untestable, of " + std::to_string(of);
  };
  std::string md = "\n## Verdicts before and after (issue 29)\n\n";
  md += "Before (e4098b4: |z| < 2 whatever the error, trends on two ends, binomial errors for the stops): " +
        counts(beforeCount, static_cast<int>(before.rows.size())) + ". After, on the same rows: " + counts(afterOld, old) +
        "; with the rows added (alpha_K, the C share, T_a at every sample interval): " + counts(afterCount, after) + ".\n\n";
  md += changed.empty() ? "No verdict changed.\n" : "Rows whose verdict changed, and why:\n\n" + changed;
  if (!added.empty()) md += "\nRows added:\n\n" + added;
  return md;
}

}  // namespace

bool startsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

std::string cellText(const std::string& s) {
  std::string out;
  for (const char c : s) out += c == '|' ? std::string("\\|") : c == '\n' ? std::string(" ") : std::string(1, c);
  return out;
}

double Part::value(const CsvTable& table, std::size_t row, const std::string& field) const {
  if (table.column(field) >= 0) return table.number(row, field);
  const json v = atPath(part.value("sweep", json::object()).value("base", json::object()), field);
  return v.is_number() ? v.get<double>() : std::nan("");
}

std::string Part::textValue(const CsvTable& table, std::size_t row, const std::string& field) const {
  if (table.column(field) >= 0) return table.text(row, field);
  const json v = atPath(part.value("sweep", json::object()).value("base", json::object()), field);
  return v.is_string() ? v.get<std::string>() : v.is_null() ? "" : v.dump();
}

std::map<std::string, Part> loadParts(const std::string& dir) {
  std::map<std::string, Part> parts;
  if (!fs::is_directory(dir)) return parts;
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    if (!e.is_directory() || !fs::exists(e.path() / "meta.json")) continue;
    Part p;
    p.name = e.path().filename().string();
    p.meta = readJson(e.path() / "meta.json");
    p.part = readJson(e.path() / "part.json");
    p.results = readCsv((e.path() / "results.csv").string());
    p.children = readCsv((e.path() / "children.csv").string());
    if (fs::exists(e.path() / "mode-memory.csv")) p.memory = readCsv((e.path() / "mode-memory.csv").string());
    if (fs::exists(e.path() / "f-w-length.csv")) p.f_w_length = readCsv((e.path() / "f-w-length.csv").string());
    // series-K.csv is children.csv row K's; a child without one (it failed, or was not fetched)
    // leaves an empty table, so that the later children keep their own.
    std::size_t last = 0;
    for (std::size_t k = 0; k < p.children.rows.size(); ++k)
      if (fs::exists(e.path() / ("series-" + std::to_string(k) + ".csv"))) last = k + 1;
    for (std::size_t k = 0; k < last; ++k) {
      const fs::path file = e.path() / ("series-" + std::to_string(k) + ".csv");
      p.series.push_back(fs::exists(file) ? readCsv(file.string()) : CsvTable{});
    }
    parts.emplace(p.name, std::move(p));
  }
  return parts;
}

double baseRunNumber(const Part& p, const std::string& key) {
  const json v = atPath(p.part, "sweep.base.run." + key);
  return v.is_number() ? v.get<double>() : std::nan("");
}

double seriesLength(const Part& p) { return baseRunNumber(p, "duration"); }

std::map<double, LongFw> longFw(const std::map<std::string, Part>& parts) {
  std::map<double, LongFw> out;
  for (const auto& [name, p] : parts) {
    if (!startsWith(name, "fw-")) continue;
    for (std::size_t r = 0; r < p.results.rows.size(); ++r) {
      const double w = p.value(p.results, r, "scene.table_width");
      if (std::isfinite(w))  // a NaN key would break the map's order
        out[w] = {{p.results.number(r, "f_w"), p.results.number(r, "f_w_stderr")}, seriesLength(p), name};
    }
  }
  return out;
}

double zScore(const Measure& a, const Measure& b) {
  const double se = std::sqrt(a.se * a.se + b.se * b.se);
  return a.ok() && b.ok() && se > 0 ? (a.v - b.v) / se : std::nan("");
}

std::string num(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

std::string show(const Measure& m, int digits) {
  if (!m.ok()) return "n/a";
  return std::isfinite(m.se) ? num(m.v, digits) + " ± " + num(m.se, 2) : num(m.v, digits);
}

double AlphaPoint::alphaWithinSe() const {
  double ss = 0;
  int n = 0;
  for (const double se : child_alpha_se)
    if (std::isfinite(se)) ss += se * se, ++n;
  return n >= 2 ? std::sqrt(ss) / n : std::nan("");
}

std::string withinText(double between, double within) {
  if (!(between > 0) || !(within > 0)) return "";
  const double r = within / between;
  return r > 1.25 || r < 0.8 ? " (within the runs " + num(within, 2) + ")" : "";
}

Finding judged(std::string key, std::string result, std::string paper, std::string ours, std::string runs,
               const Verdict& v) {
  Finding f{std::move(result), std::move(paper), std::move(ours), std::move(runs), v.text, std::move(key), v.kind};
  return f;
}

namespace {

int writeReportFrom(const ReportOptions& options, std::ostream& log) {
  std::map<std::string, Part> parts;
  try {
    parts = loadParts(options.out_dir);
  } catch (const std::exception& e) {
    log << "sandpile-study report: " << e.what() << "\n";
    return 2;
  }
  fs::create_directories(options.plot_dir);
  std::string sections;
  std::vector<Finding> findings = alphaFindings(parts, options.plot_dir, sections);
  for (Finding& f : avalancheFindings(parts, options.plot_dir, sections)) findings.push_back(std::move(f));
  for (Finding& f : modeFindings(parts, options.plot_dir, sections)) findings.push_back(std::move(f));

  std::ostringstream md;
  md << "<!-- generated by `sandpile-study report` from docs/reproduction/*/; do not edit -->\n"
     << "# Reproducing Urabe's sandpile paper, result by result\n\n"
     << "Each result of the paper (figures are referred to by their LaTeX labels) against ours, "
        "from the parts of the study run through the service's API (`sandpile-study run PART`: one "
        "sweep per part, docs/reproduction/parts/PART.json; its results committed under "
        "docs/reproduction/PART/). How each row is judged is below, once; the closing note counts the verdicts "
        "before and after these rules (issue 29). Reproduce:\n\n"
     << "    bash scripts/study.sh PART [PART ...]    # starts a server if none, runs, commits nothing\n"
     << "    build/bin/sandpile-study report          # this file and its figures\n"
     << "    build/bin/sandpile-study plan --server URL   # each part's estimate beside its cost\n\n"
     << rulesText()
     << "| result (paper) | paper | ours | runs | verdict |\n|---|---|---|---|---|\n";
  for (const Finding& f : findings)
    md << "| " << cellText(f.result) << " | " << cellText(f.paper) << " | " << cellText(f.ours) << " | "
       << cellText(f.runs) << " | " << cellText(f.verdict) << " |\n";
  md << "\n" << sections;
  md << "## Parts\n\nSleeping (`scene.effects.sleeping`) is used only where its measured accuracy cost "
        "(docs/sleeping.md) allows it for what the part measures; the 3D parts freeze the initial pile's resting "
        "spheres (`scene.effects.freezing`) as the paper's 3D runs did (§2); the column says where.\n\n"
        "| part | title | status | children | core-h | sleeping, freezing | label |\n|---|---|---|---|---|---|---|\n";
  double total = 0;
  for (const auto& [name, p] : parts) {
    total += p.coreHours();
    md << "| `" << name << "` | " << cellText(p.meta.value("title", "")) << " | " << p.meta.value("status", "")
       << " | " << p.meta.value("successful", 0) << " of " << p.meta.value("children", 0) << " | "
       << num(p.coreHours(), 3) << " | "
       << (atPath(p.part, "sweep.base.scene.effects.sleeping") == json(true)   ? "sleeping"
           : atPath(p.part, "sweep.base.scene.effects.freezing") == json(true) ? "freezing"
                                                                                : "off")
       << " | "
       << cellText(p.meta.value("label", "")) << " |\n";
  }
  md << "\nIn all " << num(total, 3)
     << " core-hours (the children's wall seconds, one core each; a child resumed from a checkpoint has "
        "its step loop scaled from its last attempt's steps to all its steps, as the store keeps no earlier "
        "attempt's time).\n";
  for (const auto& [name, p] : parts)
    if (p.meta.value("resumed_estimated", 0) > 0 || p.meta.value("resumed_last_attempt_only", 0) > 0)
      md << "- `" << name << "`: " << p.meta.value("resumed_estimated", 0) << " resumed children scaled, "
         << p.meta.value("resumed_last_attempt_only", 0) << " counted by their last attempt only (an older server, or resumed after its step loop)\n";
  // The parts defined but without results yet: what is left to run.
  std::vector<std::pair<std::string, std::string>> pending;
  if (fs::is_directory(options.parts_dir))
    for (const fs::directory_entry& e : fs::directory_iterator(options.parts_dir)) {
      const std::string name = e.path().stem().string();
      if (e.path().extension() != ".json" || parts.count(name)) continue;
      std::string title;
      try {
        title = readJson(e.path()).value("title", "");
      } catch (const std::exception& ex) {
        title = std::string("(unreadable: ") + ex.what() + ")";
      }
      pending.emplace_back(name, title);
    }
  std::sort(pending.begin(), pending.end());
  if (!pending.empty()) {
    md << "\nNot yet run (`bash scripts/study.sh --commit PART`):\n\n";
    for (const auto& [name, title] : pending) md << "- `" << name << "`: " << cellText(title) << "\n";
  }
  const std::string sensitivityPath = !options.sensitivity.empty() ? options.sensitivity
                                      : (fs::path(options.markdown).parent_path() / "model-sensitivity.md").string();
  // Both pages are built before either is written, so that a failure leaves neither half new.
  const std::string sensitivityText = sensitivityReport(parts, pending);
  md << closingNote(findings, (fs::path(options.out_dir) / "verdicts-before.csv").string());
  std::ofstream out(options.markdown, std::ios::trunc);
  out << md.str();
  out.close();
  if (!out) {
    log << "sandpile-study report: cannot write " << options.markdown << "\n";
    return 2;
  }
  std::ofstream sensitivity(sensitivityPath, std::ios::trunc);
  sensitivity << sensitivityText;
  sensitivity.close();
  if (!sensitivity) {
    log << "sandpile-study report: cannot write " << sensitivityPath << "\n";
    return 2;
  }
  log << "wrote " << options.markdown << " and " << sensitivityPath << " (" << findings.size() << " results from "
      << parts.size() << " parts)\n";
  return 0;
}

}  // namespace

// A committed file the report cannot read as it expects (a part.json whose fields have other
// types, a CSV cut short) ends the report with its message, exit 2, and writes nothing.
int writeReport(const ReportOptions& options, std::ostream& log) {
  try {
    return writeReportFrom(options, log);
  } catch (const std::exception& e) {
    log << "sandpile-study report: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace sandpile::study
