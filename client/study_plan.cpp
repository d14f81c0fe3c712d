// sandpile-study plan: each part's estimate from the server beside what it took (study.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "http_client.h"
#include "study_parts.h"

namespace sandpile::study {

namespace fs = std::filesystem;
using json = nlohmann::json;
using client::HttpClient;
using client::HttpResponse;

namespace {

// A part's planning row: what the server estimates for its sweep, what it cost when it ran.
struct PlanRow {
  std::string name, status = "not run", note;
  double children = std::nan("");
  double estimate = std::nan(""), ran = std::nan("");  // [core-h]
  bool bounded = false;  // sleeping or freezing children: the estimate counts every particle awake
  // Children whose cost is only their last attempt's (meta.json resumed_last_attempt_only: an
  // older server, or resumed after its step loop): `ran` is a lower bound, not a ratio to go by.
  double undercounted = 0;
};

std::string hours(double h) {
  if (!std::isfinite(h)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", h);
  return b;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// A number of a server's answer, read as any input: NaN unless a finite number in [lo, hi].
double numberIn(const json& j, const char* key, double lo, double hi) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nan("");
  const double v = j[key].get<double>();
  return std::isfinite(v) && v >= lo && v <= hi ? v : std::nan("");
}

// Text from a server or a file for the terminal: control bytes as spaces, at most `limit` bytes.
std::string printable(std::string text, std::size_t limit = 200) {
  if (text.size() > limit) text = text.substr(0, limit) + "...";
  for (char& c : text)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  return text;
}

// `text` padded to `width` (left-aligned with left, else right-aligned); never cut.
std::string column(const std::string& text, std::size_t width, bool left = false) {
  const std::string pad(text.size() < width ? width - text.size() : 0, ' ');
  return left ? text + pad : pad + text;
}

}  // namespace

int planParts(std::vector<std::string> names, const RunOptions& options, std::ostream& out) {
  if (names.empty()) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(options.parts_dir, ec))
      if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
    if (ec) {
      out << "sandpile-study: " << options.parts_dir << ": " << ec.message() << "\n";
      return 2;
    }
    std::sort(names.begin(), names.end());
  }
  HttpClient http(options.server, options.token);
  std::vector<PlanRow> rows;
  std::string rate;
  for (const std::string& name : names) {
    PlanRow row;
    row.name = name;
    json part;
    try {
      part = json::parse(readBoundedFile(fs::path(options.parts_dir) / (name + ".json"), kMaxPartBytes));
      if (!part.is_object() || !part.contains("sweep")) throw std::runtime_error("no \"sweep\" object");
    } catch (const std::exception& e) {
      out << "sandpile-study: " << name << ".json: " << e.what() << "\n";
      return 2;
    }
    std::string submitted;  // the sweep a part done was submitted as
    try {
      const fs::path meta = fs::path(options.out_dir) / name / "meta.json";
      if (fs::exists(meta)) {
        const json m = json::parse(readBoundedFile(meta, kMaxPartBytes));
        row.status = m.contains("status") && m["status"].is_string() ? printable(m["status"].get<std::string>(), 40) : "?";
        row.ran = numberIn(m, "cpu_seconds", 0, 1e12) / 3600.0;
        if (m.contains("sweep") && m["sweep"].is_string()) submitted = m["sweep"].get<std::string>();
        const double under = numberIn(m, "resumed_last_attempt_only", 0, 1e9);
        if (under > 0) {
          row.undercounted = under;
          row.note = "ran is a lower bound (" + std::to_string(static_cast<long long>(under)) + (under == 1 ? " child counted by its" : " children counted by their") + " last attempt only)";
        }
      }
    } catch (const std::exception&) {
      row.status = "unreadable meta.json";
    }
    const HttpResponse r = http.post("/sweeps?dry_run=true", part["sweep"].dump(), "application/json");
    if (!r.reached) {
      out << "sandpile-study: server unreachable: " << printable(r.error) << "\n";
      return 3;
    }
    const json answer = json::parse(r.body, nullptr, false);
    const json none;
    const json& e = answer.is_object() && answer.contains("estimate") ? answer["estimate"] : none;
    const double particleSteps = numberIn(e, "particle_steps", 0, 1e30), perWorker = numberIn(e, "rate", 1e-3, 1e15);
    if (r.status != 200 || !e.is_object()) {
      row.note += (row.note.empty() ? "" : "; ") + std::string("refused: HTTP ") + std::to_string(r.status) + " " + printable(r.body);
    } else if (!std::isfinite(particleSteps) || !std::isfinite(perWorker)) {
      row.note += (row.note.empty() ? "" : "; ") + std::string("unreadable estimate");
    } else {
      row.children = numberIn(e, "children", 0, 1e9);
      row.estimate = particleSteps / perWorker / 3600.0;
      const double quiet = numberIn(e, "sleeping_children", 0, 1e9) + numberIn(e, "freezing_children", 0, 1e9);
      row.bounded = !(quiet == 0);  // a count missing or unreadable: not known to be awake
      if (row.bounded) row.note += (row.note.empty() ? "" : "; ") + std::string("upper bound: ") + hours(quiet) + " children sleep or freeze";
      if (rate.empty())
        rate = hours(perWorker) + " particle-steps/s per worker (" +
               printable(e.contains("rate_source") && e["rate_source"].is_string() ? e["rate_source"].get<std::string>()
                                                                                    : "?") +
               ")";
      // A part done is judged by the estimate it was submitted with (its particle-steps, at
      // this rate) when that one knew the pile cache (it has cached_piles): today's counts the
      // piles it built as cached already. An older one counted every pile, cached or not.
      if (submitted.size() == 32 && submitted.find_first_not_of("0123456789abcdef") == std::string::npos) {
        const HttpResponse sweep = http.get("/sweeps/" + submitted);
        const json doc = sweep.reached && sweep.status == 200 ? json::parse(sweep.body, nullptr, false) : json();
        const json& then = doc.is_object() && doc.contains("estimate") ? doc["estimate"] : none;
        const double steps = numberIn(then, "particle_steps", 0, 1e30);
        const bool knewCache = then.is_object() && then.contains("cached_piles");
        if (std::isfinite(steps) && knewCache) row.estimate = steps / perWorker / 3600.0;
        else
          row.note += (row.note.empty() ? "" : "; ") +
                      std::string(std::isfinite(steps) ? "estimate of today (submitted before the estimate knew the pile cache)"
                                                       : "estimate of today (its sweep is not on this server)");
      }
    }
    rows.push_back(row);
  }
  out << "estimates of " << printable(options.server) << ", at " << (rate.empty() ? "no rate" : rate)
      << "; a part done: the estimate it was submitted with, at this rate, if that knew the pile cache\n";
  // How the parts done compared with their estimates, by group and by family, and over all the
  // awake parts. A family is the name up to its first '-' (a2d, fw, feed, ...: parts of one
  // family share their physics, and so their estimate's error); a group, within it, the name up
  // to its last '-' when that is longer (a2d-w160 of a2d-w160-T80: one width). A part's expected
  // cost is its estimate times the median ran/estimate of its group's parts done, else of its
  // family's, else (awake parts) of the awake parts'. A sleeping or freezing part of a family not
  // yet done has none: its estimate is only an upper bound. A part whose cost is a lower bound
  // (children counted by their last attempt only) gives no ratio. The ratio also varies with T within
  // a group, which neither sees: a2d-w80 ran 0.445 of its estimate at T = 1, 1.26 at T = 80.
  const auto family = [](const std::string& name) { return name.substr(0, name.find('-')); };
  const auto group = [](const std::string& name) {
    const std::size_t last = name.rfind('-');
    return last == std::string::npos || last == name.find('-') ? std::string() : name.substr(0, last);
  };
  std::map<std::string, std::vector<double>> byFamily, byGroup;
  std::vector<double> awakeRatios;
  for (const PlanRow& row : rows) {
    const double ratio = row.ran / row.estimate;
    if (row.status != "successful" || !std::isfinite(ratio) || !(ratio > 0) || row.undercounted > 0) continue;
    byFamily[family(row.name)].push_back(ratio);
    if (const std::string g = group(row.name); !g.empty()) byGroup[g].push_back(ratio);
    if (!row.bounded) awakeRatios.push_back(ratio);
  }
  const double awakeScale = median(awakeRatios);
  const auto expected = [&](const PlanRow& row) {
    if (const auto it = byGroup.find(group(row.name)); it != byGroup.end()) return row.estimate * median(it->second);
    if (const auto it = byFamily.find(family(row.name)); it != byFamily.end()) return row.estimate * median(it->second);
    return row.bounded ? std::nan("") : row.estimate * awakeScale;
  };
  const auto line = [&](const std::vector<std::string>& cells, const std::string& rest) {
    out << column(cells[0], 22, true);
    out << column(cells[1], 9);
    for (std::size_t i = 2; i < cells.size(); ++i) out << column(cells[i], 11);
    out << (rest.empty() ? "" : "  " + rest) << "\n";
  };
  line({"part", "children", "estimate", "expected", "ran", "ran/est"}, "status");
  line({"", "", "[core-h]", "[core-h]", "[core-h]", ""}, "");
  int left = 0, unknown = 0, refused = 0;
  double estimatedLeft = 0, expectedLeft = 0, unknownHours = 0;
  for (const PlanRow& row : rows) {
    const double e = expected(row);
    line({row.name, hours(row.children), hours(row.estimate), hours(e), hours(row.ran), hours(row.ran / row.estimate)},
         row.status + (row.note.empty() ? "" : "; " + row.note));
    if (row.status == "successful") continue;
    if (!std::isfinite(row.estimate)) ++refused;
    else if (std::isfinite(e)) ++left, estimatedLeft += row.estimate, expectedLeft += e;
    else ++unknown, unknownHours += row.estimate;
  }
  out << "still to run: " << left << " part" << (left == 1 ? "" : "s") << ", " << hours(estimatedLeft)
      << " core-h as estimated, " << hours(expectedLeft)
      << " as expected (each by the median ran/estimate of its group's parts done, else its family's, else the "
      << awakeRatios.size() << " awake parts done's, " << hours(awakeScale) << "; a pile not yet cached is counted in every part that uses it)";
  if (unknown > 0)
    out << "; " << unknown << " part" << (unknown == 1 ? "" : "s")
        << " sleeping or freezing with none of its family done, at most " << hours(unknownHours) << " core-h";
  if (refused > 0) out << "; " << refused << " part" << (refused == 1 ? "" : "s") << " without an estimate (refused or unreadable)";
  out << "\n";
  return 0;
}

}  // namespace sandpile::study
