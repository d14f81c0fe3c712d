// The series a study part fetches (study_series.h).
#include "study_series.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "sandpile/avalanche.h"

namespace sandpile::study {

using json = nlohmann::json;

std::string thin(const std::string& csv, long every) {
  std::istringstream in(csv);
  std::string line, out;
  long data = -1, kept = 0;  // the first non-comment line is the header
  while (std::getline(in, line) && kept < kMaxSeriesRows) {
    if (!line.empty() && line[0] == '#') {
      out += line + "\n";
      continue;
    }
    if (data < 0) {
      out += line + "\n";
    } else if (data % every == 0) {
      std::istringstream fields(line);
      std::string field;
      bool first = true;
      while (std::getline(fields, field, ',')) {
        char* end = nullptr;
        const double v = std::strtod(field.c_str(), &end);
        char b[32];
        if (!field.empty() && end == field.c_str() + field.size()) std::snprintf(b, sizeof b, "%.6g", v);
        if (!first) out.push_back(',');
        out.append(!field.empty() && end == field.c_str() + field.size() ? b : field.c_str());
        first = false;
      }
      out += "\n";
      ++kept;
    }
    ++data;
  }
  return out;
}

std::vector<double> fwLengths(const json& part) {
  const json fetch = part.value("fetch", json::object());
  if (!fetch.is_object() || !fetch.contains("f_w_lengths")) return {};
  const json& v = fetch["f_w_lengths"];
  if (!v.is_array() || v.empty() || v.size() > kMaxFwLengths)
    throw std::runtime_error("fetch.f_w_lengths: an array of 1 to " + std::to_string(kMaxFwLengths) +
                             " series lengths [sqrt(d/g)], got " + v.dump().substr(0, 200));
  std::vector<double> out;
  for (const json& x : v) {
    if (!x.is_number() || !(x.get<double>() > 0) || !std::isfinite(x.get<double>()))
      throw std::runtime_error("fetch.f_w_lengths: " + x.dump().substr(0, 40) + " is not a length > 0 [sqrt(d/g)]");
    out.push_back(x.get<double>());
  }
  return out;
}


KlSummary klSummaryOf(const std::string& csv, double k_a) {
  std::istringstream in(csv);
  std::string line;
  int column = -1;
  double sum = 0, above = 0;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream cells(line);
    std::string c;
    if (column < 0) {
      for (int k = 0; std::getline(cells, c, ','); ++k)
        if (c == "k_l") column = k;
      if (column < 0) throw std::runtime_error("series without a k_l column: " + line.substr(0, 200));
      continue;
    }
    if (n >= kMaxNlrSamples) throw std::runtime_error("series over " + std::to_string(kMaxNlrSamples) + " samples");
    int read = 0;
    while (read <= column && std::getline(cells, c, ',')) ++read;
    if (read <= column) throw std::runtime_error("series: a row without its k_l cell: " + line.substr(0, 200));
    char* end = nullptr;
    const double v = std::strtod(c.c_str(), &end);
    if (end == c.c_str() || !std::isfinite(v)) throw std::runtime_error("series: k_l " + c.substr(0, 40) + " is not a number");
    sum += v, above += v > k_a, ++n;
  }
  KlSummary out;
  if (n > 0) out.mean = sum / static_cast<double>(n), out.active = above / static_cast<double>(n);
  return out;
}

NlrSeries parseNlr(const std::string& csv) {
  NlrSeries out;
  std::istringstream in(csv);
  std::string line;
  int ti = -1, li = -1, ri = -1;
  double t0 = std::nan(""), t1 = std::nan("");
  bool header = true;
  std::vector<double> fields;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream cells(line);
    std::string c;
    if (header) {
      for (int k = 0; std::getline(cells, c, ','); ++k) {
        if (!c.empty() && c.back() == '\r') c.pop_back();
        if (c == "t") ti = k;
        if (c == "N_l") li = k;
        if (c == "N_r") ri = k;
      }
      if (ti < 0 || li < 0 || ri < 0) throw std::runtime_error("series without columns t, N_l and N_r: " + line.substr(0, 200));
      header = false;
      continue;
    }
    if (out.n_l.size() >= kMaxNlrSamples) throw std::runtime_error("series over " + std::to_string(kMaxNlrSamples) + " samples");
    fields.clear();
    while (std::getline(cells, c, ',')) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      fields.push_back(end != c.c_str() ? v : std::nan(""));
    }
    const int need = std::max({ti, li, ri});
    if (static_cast<int>(fields.size()) <= need) throw std::runtime_error("series row with too few fields: " + line.substr(0, 200));
    if (out.n_l.size() == 0) t0 = fields[ti];
    if (out.n_l.size() == 1) t1 = fields[ti];
    out.n_l.push_back(fields[li]);
    out.n_r.push_back(fields[ri]);
  }
  out.dt = t1 - t0;
  return out;
}

std::string fwLengthRows(const std::string& prefix, const NlrSeries& s, const std::vector<double>& lengths) {
  std::string rows;
  if (!(s.dt > 0) || !std::isfinite(s.dt)) throw std::runtime_error("series without a sample interval");
  for (const double length : lengths) {
    const double samples = std::round(length / s.dt);
    if (!(samples >= 2) || samples > static_cast<double>(s.n_l.size())) continue;
    const WindowedSizeFluctuation w = windowedSizeFluctuation(s.n_l, s.n_r, static_cast<std::size_t>(samples));
    char b[160];
    std::snprintf(b, sizeof b, ",%.17g,%zu,%zu,%.17g,%.17g\n", length, w.window, w.windows, w.mean, w.sd);
    rows += prefix + b;
  }
  return rows;
}

}  // namespace sandpile::study
