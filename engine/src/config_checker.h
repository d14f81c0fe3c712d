// The checker of the job configuration's ranges, shared by the files of validate()
// (config.cpp: the scene; config_run_checks.cpp: the run, the analysis, the observables and
// the stability limit). Internal to the engine.
#pragma once

#include "sandpile/config.h"
#include "sandpile/number_text.h"

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace sandpile::config_checks {

inline std::string formatNumber(double value) { return numberText(value); }

constexpr double kInf = std::numeric_limits<double>::infinity();

// An interval of allowed values; an infinite end is unbounded. Always finite values only.
struct Range {
  double lo = -kInf, hi = kInf;
  bool loOpen = false, hiOpen = false;

  bool contains(double v) const {
    if (!std::isfinite(v)) return false;
    const bool aboveLo = loOpen ? v > lo : v >= lo;
    const bool belowHi = hiOpen ? v < hi : v <= hi;
    return aboveLo && belowHi;
  }

  // "> 0", ">= 0", "<= 2", "[0.0001, 0.1]", "(0, 2]", "finite".
  std::string text() const {
    const bool hasLo = std::isfinite(lo), hasHi = std::isfinite(hi);
    if (hasLo && hasHi) {
      return std::string(loOpen ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) +
             (hiOpen ? ")" : "]");
    }
    if (hasLo) return std::string(loOpen ? "> " : ">= ") + formatNumber(lo);
    if (hasHi) return std::string(hiOpen ? "< " : "<= ") + formatNumber(hi);
    return "finite";
  }
};

inline Range greaterThan(double lo) { return {lo, kInf, true, false}; }
inline Range atLeast(double lo) { return {lo, kInf, false, false}; }
inline Range closed(double lo, double hi) { return {lo, hi, false, false}; }
inline Range leftOpen(double lo, double hi) { return {lo, hi, true, false}; }

// Collects every problem; never stops at the first.
class Checker {
 public:
  // Checks value against range; returns whether it is inside (so dependent checks can use it).
  bool check(const std::string& path, double value, const Range& range,
             const std::string& boundsNote = {}) {
    if (range.contains(value)) return true;
    std::string allowed = range.text();
    if (!boundsNote.empty()) allowed += " " + boundsNote;
    if (!std::isfinite(value) && (std::isfinite(range.lo) || std::isfinite(range.hi))) {
      allowed = "finite, " + allowed;
    }
    fail(path, formatNumber(value), allowed);
    return false;
  }

  void fail(std::string path, std::string value, std::string allowed) {
    errors_.push_back({std::move(path), std::move(value), std::move(allowed)});
  }

  std::vector<FieldError> take() { return std::move(errors_); }

 private:
  std::vector<FieldError> errors_;
};

// Table disks have diameter 1 = d, the largest diameter (physics notes §1).
constexpr double kMaxRadius = 0.5;

// ---- Upper bounds (docs/reliability.md "Input limits" gives each one's reason). They are physical
// limits far outside the paper's values, so that no value can overflow a step count, a
// position's rounding or an allocation; what a job may cost on a server is capped separately
// (cost_model.h, checkCaps).
// Times: 1e7 sqrt(d/g) is 1e10 steps at the paper's dt, 100 x the paper's longest runs.
constexpr double kMaxTime = 1e7;
// The smallest dt: 1e-3 / 1000; with kMaxTime, at most 1e13 steps (exact in a double).
constexpr double kMinDt = 1e-6;
// Contact stiffness and damping up to 1e4 x the paper's: still resolved at kMinDt.
constexpr double kMaxStiffness = 1e8, kMaxDamping = 1e6, kMaxFriction = 10.0;
// Lengths of the domain: drops, walls, removal depth [d]. A drop of 1000 d hits at 45
// sqrt(g d); far above it a disk's position no longer changes by its fall in one step
// (finding 4 of issue 13: H = 1e308 never lands and the spawn loop never ends).
constexpr double kMaxHeight = 1000.0, kMaxWallOffset = 1e4;
constexpr std::size_t kMaxWalls = 16;
// Samples per spectral segment: the FFT length is an int.
constexpr double kMaxSegmentSamples = 1e9;
// Frequencies: the Nyquist frequency at the smallest sample interval (kMinDt).
constexpr double kMaxFrequency = 0.5 / kMinDt;
// |n| - 1 tolerated for a wall normal: room for 16-digit decimal input, no more.
constexpr double kUnitNormalTolerance = 1e-9;

// The checks of config_run_checks.cpp, in the order validate() calls them.
bool checkRun(const RunConfig& r, Checker& check);  // returns whether run.sample_interval is valid
void checkInterval(const std::string& path, double interval, const RunConfig& r, bool dtOk,
                   Checker& check);
void checkAnalysis(const AnalysisConfig& a, const RunConfig& r, bool sampleOk, Checker& check);
void checkObservables(const JobConfig& config, Checker& check);
void checkFeedPausesRun(const JobConfig& config, Checker& check);
void checkStability(const JobConfig& config, Checker& check);
// scene.pile's preparation fields (pile_preparation.cpp, beside the preparation).
void checkPilePreparation(const JobConfig& config, Checker& check);

}  // namespace sandpile::config_checks
