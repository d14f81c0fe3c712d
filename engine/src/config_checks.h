// The range checks of validate() (config.cpp), shared with the sections that keep their
// bounds beside their code (the pile preparation, pile_preparation.cpp). Internal to the engine.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sandpile/config.h"
#include "sandpile/number_text.h"

namespace sandpile::checks {

inline std::string formatNumber(double value) { return numberText(value); }

inline constexpr double kInf = std::numeric_limits<double>::infinity();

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

// The pile preparation's fields (scene.pile.preparation and what "fed" reads), pile_preparation.cpp.
void checkPilePreparation(const JobConfig& config, Checker& check);

}  // namespace sandpile::checks
