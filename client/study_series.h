// The series a study part fetches from the server, read as any input (study_run.cpp's collect):
// thinned for the report's figures, reduced to a k_l summary, or read for N_l and N_r to take
// f(w) again at other lengths.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sandpile::study {

// Rows kept per series file.
inline constexpr long kMaxSeriesRows = 200000;
// Samples read from one series: 2e7, a series of 2e7 at 1, the paper's 2e6 at 0.1.
inline constexpr std::size_t kMaxNlrSamples = 20000000;
inline constexpr std::size_t kMaxFwLengths = 32;

// Keeps the header lines and every `every`-th data row, at most kMaxSeriesRows, each number
// with 6 significant digits: these series are for the report's figures (the analysis used
// the whole series on the server).
std::string thin(const std::string& csv, long every);

// fetch.f_w_lengths: the series lengths [sqrt(d/g)] at which f(w) is taken again from each
// child's N_l and N_r (f-w-length.csv); empty when the part does not ask. Throws
// std::runtime_error naming the field for anything but up to kMaxFwLengths positive numbers.
std::vector<double> fwLengths(const nlohmann::json& part);

// A child's samples of N_l and N_r and their interval, from its series CSV (GET
// /jobs/ID/series?channels=t,N_l,N_r: '#' lines, a header, then rows). Throws
// std::runtime_error for a series without those columns, a short row or over kMaxNlrSamples.
struct NlrSeries {
  std::vector<double> n_l, n_r;
  double dt = std::nan("");  // [sqrt(d/g)]
};
NlrSeries parseNlr(const std::string& csv);

// A k_l series (CSV with a k_l column) reduced to its mean and the share of its samples above
// k_a; NaN for a series without samples. At most kMaxNlrSamples samples; throws otherwise.
struct KlSummary {
  double mean = std::nan(""), active = std::nan("");
};
KlSummary klSummaryOf(const std::string& csv, double k_a);

// The rows of f-w-length.csv of one child: f(w) of windows of each length (as many whole
// windows as the series holds; lengths under 2 samples or over the series are left out).
std::string fwLengthRows(const std::string& prefix, const NlrSeries& s, const std::vector<double>& lengths);

}  // namespace sandpile::study
