// sandpile-sleep-study's shared parts (sleep_study_main.cpp runs replicas, sleep_study_report.cpp
// writes docs/sleeping.md from their CSVs): the points, the quantities, the frontier's settings
// and the CSV rows as the report reads them back.
#pragma once

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "sandpile/config.h"

namespace sandpile::sleep_study {

// A point (w, H, T); in 3D (w, H', T) with the 3D paper's parameters and freezing off (the
// sleeping arm then has nothing else to stand in for it; issue 30 item 5).
struct Point {
  std::string name;
  double width, height, interval, duration, transient;
  int dimension = 2;
};

inline const std::vector<Point> kPoints = {
    {"w20_T80", 20, 20, 80, 2000, 500},        {"w80_T80", 80, 20, 80, 2000, 500},
    {"w80_T2", 80, 20, 2, 2000, 500},          {"w160_T5", 160, 20, 5, 2000, 500},
    {"w30_T2_3d", 30, 30, 2, 2000, 500, 3},    {"w30_T80_3d", 30, 30, 80, 2000, 500, 3},
    {"tiny", 12, 20, 20, 300, 50},             {"tiny_3d", 8, 8, 20, 100, 20, 3},
};

// The measured quantities, in CSV order.
// active: the fraction of samples with max(k_l, k_r) > k_a (the avalanche activity T_a is
// made of); K_mean: the mean of K = sign(k_r - k_l) (paper eq. K), which at rest is decided by
// whatever energy is left (exactly none asleep).
inline const std::vector<std::string> kMetrics = {"alpha",     "alpha_K",   "T_a",        "f_w",
                                           "active",    "K_mean",    "mode_left",  "mode_right",
                                           "mode_competitive"};
// A 3D point's CSV has these after kMetrics: the exponents of the top's azimuth phi and polar
// angle theta (§6, Fig. a3D).
inline const std::vector<std::string> kMetrics3D = {"alpha_phi", "alpha_theta"};
inline std::vector<std::string> metricsOf(const Point& pt) {
  std::vector<std::string> m = kMetrics;
  if (pt.dimension == 3) m.insert(m.end(), kMetrics3D.begin(), kMetrics3D.end());
  return m;
}

// The frontier's settings (docs/sleeping.md "Frontier"), fixed before its runs: the old default,
// deeper wakes (three contacts; the whole touching group), stricter (a slower rest speed with
// the deeper wake) and looser (a faster rest speed, a shorter rest).
struct Setting {
  std::string name, what;
  void (*apply)(SleepingConfig&);
};
inline const std::vector<Setting> kSettings = {
    {"awake", "always awake", nullptr},
    {"default", "speed 0.01, rest_time 1, wake_force 1, wake_hops 1 (the defaults)", [](SleepingConfig&) {}},
    {"hops3", "the defaults with wake_hops 3", [](SleepingConfig& s) { s.wake_hops = 3; }},
    {"island", "the defaults with wake_hops 0 (the whole touching group)", [](SleepingConfig& s) { s.wake_hops = 0; }},
    {"strict", "speed 0.001, wake_hops 3",
     [](SleepingConfig& s) {
       s.speed = 1e-3;
       s.wake_hops = 3;
     }},
    {"loose", "speed 0.02, rest_time 0.5",
     [](SleepingConfig& s) {
       s.speed = 0.02;
       s.rest_time = 0.5;
     }},
    // The 3D rest criterion (docs/model.md "Sleeping", docs/performance.md: 26x at (30, 30, 80)).
    {"slip2", "rest_measure slip, force_steps 2 (the 3D rest criterion)",
     [](SleepingConfig& s) {
       s.rest_measure = RestMeasure::Slip;
       s.force_steps = 2;
     }},
};
inline const Setting* settingOf(const std::string& name) {
  for (const Setting& s : kSettings)
    if (s.name == name) return &s;
  return nullptr;
}

// A row of a point's CSV.
struct Row {
  int replica;
  std::string setting;  // the first study's 0/1 `sleeping`: "awake", "default"
  bool sleeping;
  double wall, duration;
  std::map<std::string, double> v;
};
std::vector<std::string> splitCsv(const std::string& line);
// The rows of a point's CSV; a row cut short by a kill is left out (its run is run again).
std::vector<Row> readRows(const std::filesystem::path& file);

// Mean and standard error of the finite values.
struct Pooled {
  double mean = std::nan(""), se = std::nan("");
  int n = 0;
};
Pooled pool(const std::vector<double>& xs);

// docs/sleeping.md from the CSVs under dir (frontier/, drops/ and the first study's); to
// outFile, or standard output when it is empty.
int reportCommand(const std::filesystem::path& dir, const std::filesystem::path& outFile);

}  // namespace sandpile::sleep_study
