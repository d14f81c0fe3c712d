// The study's parts as the report reads them back (study_report.cpp, study_figures.cpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "study.h"
#include "study_stats.h"

namespace sandpile::study {

struct Part {
  std::string name;
  nlohmann::json meta, part;      // meta.json, part.json
  CsvTable results, children;     // the sweep's table, one row per child
  std::optional<CsvTable> memory; // mode-memory.csv
  std::optional<CsvTable> f_w_length;  // f-w-length.csv (fetch.f_w_lengths)
  std::vector<CsvTable> series;   // series-K.csv, K = 0, 1, ...
  // A grid field's value in a results or children row, else the base spec's, else NaN.
  double value(const CsvTable& table, std::size_t row, const std::string& field) const;
  std::string textValue(const CsvTable& table, std::size_t row, const std::string& field) const;
  // "`a2d-w20`: 7 points x 10 replicas x 1e+04 [sqrt(d/g)], 0.41 core-h"
  std::string runs() const;
  // "7 points x 10 replicas x 1e+04 [sqrt(d/g)]"
  std::string shape() const;
  double coreHours() const;
  // The replicas of each point: part.json's sweep.replicas, else 1.
  int replicas() const;
};

// The runs behind a result, as Part::runs() joined by "; ", except that parts of one shape
// whose names differ only after their last '-' are one entry, the name's common part written
// once: "`a2d-w80-{T10,T20}`: 1 point x 10 replicas x 1e+04 [sqrt(d/g)] each, 1.55 core-h".
// Names in natural order (T5 before T10).
std::string runsOf(std::vector<const Part*> parts);

// Every part under dir with a meta.json, by name.
std::map<std::string, Part> loadParts(const std::string& dir);

// A mean with its standard error.
struct Measure {
  double v = std::nan(""), se = std::nan("");
  bool ok() const { return std::isfinite(v); }
};
// (a - b) / sqrt(se_a^2 + se_b^2); NaN without both.
double zScore(const Measure& a, const Measure& b);
std::string show(const Measure& m, int digits = 3);  // "-1.23 ± 0.05", "n/a"
std::string num(double v, int digits = 3);

// A file of the study's own read as any input: its text, or std::runtime_error naming the file
// when it cannot be read or is over `limit` bytes.
std::string readBoundedFile(const std::filesystem::path& path, std::uintmax_t limit);
// The bound of a part file and of a part's meta.json.
inline constexpr std::uintmax_t kMaxPartBytes = 1 << 20;

bool startsWith(const std::string& s, const std::string& prefix);
// Text for a markdown table cell: '|' escaped, newlines as spaces.
std::string cellText(const std::string& s);
// A fraction pooled over runs: sum of counts / sum of totals, jackknifed over the runs
// (study_modes.cpp; each run one unit).
RunEstimate pooledFraction(const std::vector<double>& counts, const std::vector<double>& totals);
// The value at a dotted path of a JSON object (e.g. "scene.feed.interval"), null when absent.
nlohmann::json atPath(const nlohmann::json& j, const std::string& dotted);

// f(w) of the fw-* parts (Fig. SD: long series at (20, 80)) by w, with the series' length
// [sqrt(d/g)] and the part.
struct LongFw {
  Measure f_w;
  double length = std::nan("");
  std::string part;
};
std::map<double, LongFw> longFw(const std::map<std::string, Part>& parts);
// A number of the part's base run spec (sweep.base.run.KEY); NaN when its part.json lacks it.
double baseRunNumber(const Part& p, const std::string& key);
// The part's run.duration, each series' length [sqrt(d/g)]; NaN when its part.json lacks it.
double seriesLength(const Part& p);

// A point of Fig. a2D: its w, T and what its sweep pooled. T_star = T_a / f(w) at T = 80 of the
// same w (the paper's T*): T_a from whichever a2d-* part holds that point, f(w) as the paper's,
// from the long series of the fw-* parts when every width has one (T_star_f_w_length says
// how long), else from the same T = 80 point's series of 1e4 for every width, so that the
// widths' T* are never of mixed lengths.
struct AlphaPoint {
  double w = std::nan(""), T = std::nan("");
  Measure alpha, T_a, f_w;
  double T_star = std::nan("");
  std::string part;
  Measure alpha_K;
  double T_star_f_w = std::nan(""), T_star_f_w_length = std::nan("");
  int runs = 0;  // the replicas behind the point (alpha's error is from their spread)
  // Per replica (children.csv; empty when the part has no children rows): alpha and alpha_K
  // of the replica's own periodogram, alpha's regression error there, T_a and its run count.
  std::vector<double> child_alpha, child_alpha_K, child_alpha_se, child_T_a, child_T_a_runs;
  // alpha's error within the runs: sqrt(sum child_alpha_se^2) / n; NaN without children.
  double alphaWithinSe() const;
};
// The points of every a2d-* part, by w then T; `runs` and `hours` sum up the parts.
std::vector<AlphaPoint> a2dPoints(const std::map<std::string, Part>& parts, std::string& runs, double& hours);

// One line of the report's summary table.
struct Finding {
  std::string result;   // the paper's figure or table and what it says
  std::string paper;    // the paper's number or trend
  std::string ours;     // ours, with error bars
  std::string runs;     // the parts behind it and their cost
  std::string verdict;  // agrees / differs / untestable (why) / not yet run (which part)
  // A comparison with the paper: its stable key (verdicts-before.csv) and verdict; rows not in
  // the paper have no key and VerdictKind::None.
  std::string key;
  VerdictKind kind = VerdictKind::None;
};
// " (within the runs 0.03)" when an error computed within the runs is off the error between
// them by more than a factor 1.25 either way, else "".
std::string withinText(double between, double within);
// A finding judged by the report's rules (study_stats.h): its verdict's kind and text.
Finding judged(std::string key, std::string result, std::string paper, std::string ours, std::string runs,
               const Verdict& v);

// The sizes of the effects the paper describes, from its text alone (docs/reproduction.md's
// header lists them with their reasons). The paper's figures are missing: its exponents are
// known in words; the prior paper has them rise to -1 as T falls, and a top that wanders as a
// random walk has -2, so alpha spans about 1 over the paper's T.
namespace effect {
inline constexpr double kAlphaSpan = 1.0;
inline constexpr double kAlphaEqual = kAlphaSpan / 2;       // "the same exponent", "smaller"
inline constexpr double kAlphaPerDecadeT = kAlphaSpan / 2;  // "rises as T falls", "drastically below 10": per decade of T
// "tends to decrease with w": by half the span over the paper's widths 20 to 160, per decade of w
inline constexpr double kAlphaPerDecadeW = kAlphaSpan / 2 / 0.90309;
inline constexpr double kT_aValue = 5.0, kT_aTolerance = 0.5, kT_aEffect = 1.0;  // "around 5.0"
inline constexpr double kFwPower = 1.0;      // "f(w) increases with w": d log f / d log w, f ~ w
inline constexpr double kKlwRatio = 2.0;     // "clearly smaller": by a factor 2
inline constexpr double kModeLength = 50.0;  // modes "long against T": Δt = 50 T, in T
// Tables SM1, SM2: the contrast each shows, same 58 % against contrary 2 %, C 72 % against L or R 28 %.
inline constexpr double kSm1 = 0.58 - 0.02, kSm2 = 0.72 - 0.28;
// "C appears more frequently than L or R": the paper's share of C before the stop over one half.
inline constexpr double kCShare = 211.0 / 350.0 - 0.5;
}  // namespace effect

// The findings of each group of parts, and the figures and CSVs they write into plotDir.
// Fig. a2D's rows and Fig. aTaTs' over the a2d-* points (study_a2d.cpp); writes a2d.csv and its
// figures into plotDir. `runs` and `hours` as a2dPoints gives them.
std::vector<Finding> a2dFindings(const std::vector<AlphaPoint>& points, const std::string& runs, double hours,
                                 const std::string& plotDir, std::string& sections);
// `sections` collects the markdown of each group's detail section.
std::vector<Finding> alphaFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                   std::string& sections);
std::vector<Finding> avalancheFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                       std::string& sections);
// f(w) against the series length (study_fw_length.cpp); writes fw-length.csv and .svg.
Finding fwLengthFinding(const std::map<std::string, Part>& parts, const std::string& plotDir, std::string& sections);
// docs/model-sensitivity.md (study_sensitivity.cpp): each ms-READING-POINT part's values
// compared with its default, result by result; `pending` names the parts not yet run.
std::string sensitivityReport(const std::map<std::string, Part>& parts,
                              const std::vector<std::pair<std::string, std::string>>& pending);

std::vector<Finding> modeFindings(const std::map<std::string, Part>& parts, const std::string& plotDir,
                                  std::string& sections);

}  // namespace sandpile::study
