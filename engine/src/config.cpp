// Range checks of the job configuration and the names of its enums. The paths in the errors
// are the job spec's (api/job-spec.schema.json); the bounds here and the schema's
// minimum/maximum are kept equal by tests/jobspec_test.cpp.
#include "sandpile/config.h"

#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace sandpile {
namespace {

// Shortest text that reads back as the same double ("0.1", "1e-300", "-1", "nan", "inf").
std::string formatNumber(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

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

Range greaterThan(double lo) { return {lo, kInf, true, false}; }
Range atLeast(double lo) { return {lo, kInf, false, false}; }
Range closed(double lo, double hi) { return {lo, hi, false, false}; }
Range leftOpen(double lo, double hi) { return {lo, hi, true, false}; }
Range anyFinite() { return {}; }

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
// |n| - 1 tolerated for a wall normal: room for 16-digit decimal input, no more.
constexpr double kUnitNormalTolerance = 1e-9;

void checkScene(const SceneConfig& s, Checker& check) {
  const bool widthOk = check.check("scene.table_width", s.table_width, closed(4.0, 2000.0));

  const bool rminOk = check.check("scene.radius_min", s.radius_min, leftOpen(0.0, kMaxRadius));
  const bool rmaxOk = check.check("scene.radius_max", s.radius_max, leftOpen(0.0, kMaxRadius));
  if (rminOk && rmaxOk && s.radius_min > s.radius_max) {
    check.fail("scene.radius_min", formatNumber(s.radius_min),
               "<= scene.radius_max (" + formatNumber(s.radius_max) + ")");
  }

  const ContactParams& c = s.contact;
  check.check("scene.contact.k_n", c.k_n, greaterThan(0.0));
  check.check("scene.contact.eta_n", c.eta_n, atLeast(0.0));
  check.check("scene.contact.k_t", c.k_t, atLeast(0.0));
  check.check("scene.contact.mu", c.mu, atLeast(0.0));

  const FeedConfig& f = s.feed;
  check.check("scene.feed.interval", f.interval, greaterThan(0.0));
  check.check("scene.feed.height", f.height, atLeast(0.0));
  // w_e only matters for case (B); there the drop range w_e < |x_f| < w/2 must not be empty.
  if (f.position == FeedPosition::Excluded && widthOk) {
    check.check("scene.feed.exclusion", f.exclusion, {0.0, s.table_width / 2, false, true},
                "(scene.table_width / 2, with feed.position \"excluded\")");
  } else {
    check.check("scene.feed.exclusion", f.exclusion, atLeast(0.0));
  }

  const PileConfig& p = s.pile;
  check.check("scene.pile.slope", p.slope, leftOpen(0.0, 2.0));
  // Neighbouring lattice sites must not overlap: spacing >= the largest diameter.
  if (rmaxOk) {
    check.check("scene.pile.lattice_spacing", p.lattice_spacing,
                closed(2 * s.radius_max, 2.0), "(lower bound 2 * scene.radius_max)");
  } else {
    check.check("scene.pile.lattice_spacing", p.lattice_spacing, leftOpen(0.0, 2.0));
  }
  check.check("scene.pile.settle_time", p.settle_time, atLeast(0.0));

  for (std::size_t i = 0; i < s.walls.size(); ++i) {
    const Wall& w = s.walls[i];
    const std::string prefix = "scene.walls[" + std::to_string(i) + "]";
    check.check(prefix + ".px", w.px, anyFinite());
    check.check(prefix + ".py", w.py, anyFinite());
    const bool nxOk = check.check(prefix + ".nx", w.nx, anyFinite());
    const bool nyOk = check.check(prefix + ".ny", w.ny, anyFinite());
    const double norm = std::hypot(w.nx, w.ny);
    if (nxOk && nyOk && !(std::abs(norm - 1.0) < kUnitNormalTolerance)) {
      check.fail(prefix,
                 "(nx, ny) = (" + formatNumber(w.nx) + ", " + formatNumber(w.ny) +
                     "), |n| = " + formatNumber(norm),
                 "unit normal: |(nx, ny)| = 1 within 1e-9");
    }
  }

  check.check("scene.removal_depth", s.removal_depth, greaterThan(0.0));
}

void checkRun(const RunConfig& r, Checker& check) {
  const bool dtOk = check.check("run.dt", r.dt, leftOpen(0.0, 0.1));
  const bool durationOk = check.check("run.duration", r.duration, atLeast(0.0));
  check.check("run.transient", r.transient, atLeast(0.0));
  // At least one step between samples; at least one sample in a non-empty run.
  Range sample = dtOk ? atLeast(r.dt) : greaterThan(0.0);
  std::string note = dtOk ? "(lower bound run.dt" : "";
  if (durationOk && r.duration > 0) {
    sample.hi = r.duration;
    note += note.empty() ? "(upper bound run.duration" : ", upper bound run.duration";
  }
  if (!note.empty()) note += ")";
  check.check("run.sample_interval", r.sample_interval, sample, note);
  check.check("run.skin", r.skin, leftOpen(0.0, 2.0));
}

}  // namespace

std::vector<FieldError> validate(const JobConfig& config) {
  Checker check;
  checkScene(config.scene, check);
  checkRun(config.run, check);
  return check.take();
}

const char* toString(FrictionLaw law) {
  switch (law) {
    case FrictionLaw::None: return "none";
    case FrictionLaw::ClippedSpring: return "clipped_spring";
  }
  return "invalid";
}

const char* toString(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::AdamsBashforth2: return "ab2";
    case IntegratorKind::VelocityVerlet: return "velocity_verlet";
    case IntegratorKind::SymplecticEuler: return "symplectic_euler";
  }
  return "invalid";
}

const char* toString(FeedPosition position) {
  switch (position) {
    case FeedPosition::Centre: return "centre";
    case FeedPosition::Uniform: return "uniform";
    case FeedPosition::Excluded: return "excluded";
  }
  return "invalid";
}

}  // namespace sandpile
