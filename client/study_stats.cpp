// The report's statistics (study_stats.h).
#include "study_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sandpile::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

std::string g(double v, int digits = 2) {
  if (std::isinf(v)) return "inf";
  if (!std::isfinite(v)) return "n/a";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// splitmix64 (Steele, Lea & Flood 2014): a fixed, portable stream.
std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

double studentTwoSided(double x, int dof) {
  if (!(x >= 0)) return x < 0 ? 0.0 : kNaN;
  if (dof <= 0) return std::erf(x / std::sqrt(2.0));
  if (std::isinf(x)) return 1.0;
  const double theta = std::atan(x / std::sqrt(static_cast<double>(dof)));
  const double s = std::sin(theta), c = std::cos(theta);
  if (dof % 2 == 1) {  // A&S 26.7.3
    double sum = 0, term = c;
    if (dof > 1) {
      sum = c;
      for (int k = 3; k <= dof - 2; k += 2) {
        term *= c * c * static_cast<double>(k - 1) / static_cast<double>(k);
        sum += term;
      }
    }
    return 2 / kPi * (theta + s * sum);
  }
  double sum = 1, term = 1;  // A&S 26.7.4
  for (int k = 2; k <= dof - 2; k += 2) {
    term *= c * c * static_cast<double>(k - 1) / static_cast<double>(k);
    sum += term;
  }
  return s * sum;
}

double twoErrorFactor(int dof) {
  if (dof <= 0) return kInf;
  // Beyond 1000 degrees of freedom the closed form's sum is long and the first Cornish-Fisher
  // term, z + (z^3 + z) / (4 dof), is exact to 1e-6.
  if (dof > 1000) return 2.0 + (8.0 + 2.0) / (4.0 * dof);
  const double target = std::erf(2 / std::sqrt(2.0));
  double lo = 0, hi = 1e4;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (studentTwoSided(mid, dof) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

RunEstimate runMean(const std::vector<double>& perRun) {
  RunEstimate out;
  double sum = 0;
  for (const double v : perRun)
    if (std::isfinite(v)) sum += v, ++out.runs;
  if (out.runs == 0) return out;
  out.value = sum / out.runs;
  if (out.runs >= 2) {
    double ss = 0;
    for (const double v : perRun)
      if (std::isfinite(v)) ss += (v - out.value) * (v - out.value);
    out.se = std::sqrt(ss / (out.runs - 1) / out.runs);
  }
  return out;
}

RunEstimate jackknife(std::size_t n, double all, const std::function<double(std::size_t)>& without) {
  RunEstimate out;
  out.value = all;
  out.runs = static_cast<int>(n);
  if (n < 2) return out;
  std::vector<double> t(n);
  double mean = 0;
  for (std::size_t i = 0; i < n; ++i) mean += (t[i] = without(i));
  mean /= static_cast<double>(n);
  double ss = 0;
  for (const double v : t) ss += (v - mean) * (v - mean);
  out.se = std::sqrt(static_cast<double>(n - 1) / static_cast<double>(n) * ss);
  return out;
}

RunEstimate bootstrap(std::size_t n, double all, const std::function<double(const std::vector<std::size_t>&)>& of,
                      int resamples, std::uint64_t seed) {
  RunEstimate out;
  out.value = all;
  out.runs = static_cast<int>(n);
  if (n < 2 || resamples < 2) return out;
  std::uint64_t state = seed;
  std::vector<std::size_t> sample(n);
  double sum = 0, sum2 = 0;
  int used = 0;
  for (int b = 0; b < resamples; ++b) {
    // An index from the top 53 bits: exact and the same everywhere (no std distribution,
    // whose algorithm the standard leaves to the library).
    for (std::size_t& i : sample)
      i = static_cast<std::size_t>(static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53 * static_cast<double>(n));
    const double v = of(sample);
    if (!std::isfinite(v)) continue;
    sum += v, sum2 += v * v, ++used;
  }
  if (used >= 2) out.se = std::sqrt(std::max(0.0, (sum2 - sum * sum / used) / (used - 1)));
  return out;
}

SlopeFit fitSlope(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& se,
                  const std::vector<int>& group) {
  SlopeFit fit;
  const std::size_t n = x.size();
  if (y.size() != n || se.size() != n || (!group.empty() && group.size() != n)) return fit;
  const auto groupOf = [&](std::size_t i) { return group.empty() ? 0 : group[i]; };
  // Weighted means of x per group; b = sum w (x - xbar_g) y / sum w (x - xbar_g)^2.
  std::vector<int> ids;
  for (std::size_t i = 0; i < n; ++i)
    if (std::find(ids.begin(), ids.end(), groupOf(i)) == ids.end()) ids.push_back(groupOf(i));
  std::vector<double> w(n), dx(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(se[i] > 0) || !std::isfinite(se[i]) || !std::isfinite(x[i]) || !std::isfinite(y[i])) return fit;
    w[i] = 1 / (se[i] * se[i]);
  }
  for (const int gid : ids) {
    double sw = 0, swx = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (groupOf(i) == gid) sw += w[i], swx += w[i] * x[i];
    for (std::size_t i = 0; i < n; ++i)
      if (groupOf(i) == gid) dx[i] = x[i] - swx / sw;
  }
  double sxx = 0;
  for (std::size_t i = 0; i < n; ++i) sxx += w[i] * dx[i] * dx[i];
  fit.dof = static_cast<int>(n) - static_cast<int>(ids.size()) - 1;
  if (!(sxx > 0) || fit.dof < 0) return fit;
  fit.coefficient.resize(n);
  fit.slope = 0;
  for (std::size_t i = 0; i < n; ++i) fit.slope += (fit.coefficient[i] = w[i] * dx[i] / sxx) * y[i];
  fit.slope_se_points = 1 / std::sqrt(sxx);
  // chi2 of the fit: each group's intercept is its weighted mean of y - b x.
  fit.chi2 = 0;
  for (const int gid : ids) {
    double sw = 0, swr = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (groupOf(i) == gid) sw += w[i], swr += w[i] * (y[i] - fit.slope * x[i]);
    for (std::size_t i = 0; i < n; ++i)
      if (groupOf(i) == gid) {
        const double r = y[i] - fit.slope * x[i] - swr / sw;
        fit.chi2 += w[i] * r * r;
      }
  }
  const double scale = fit.dof > 0 ? std::max(1.0, std::sqrt(fit.chi2 / fit.dof)) : 1.0;
  fit.slope_se = fit.slope_se_points * scale;
  return fit;
}

const char* verdictName(VerdictKind k) {
  switch (k) {
    case VerdictKind::Agrees: return "agrees";
    case VerdictKind::Differs: return "differs";
    case VerdictKind::Untestable: return "untestable";
    case VerdictKind::None: break;
  }
  return "none";
}

namespace {

// The fewest runs n' >= runs whose margin k(n' - 1) se' is below `target`; inf when none is
// (the fixed part alone too large, or more than a million runs).
double runsToReach(const Comparison& c, double target) {
  const double var = c.se * c.se, fixed = c.fixed_se * c.fixed_se;
  if (2 * c.fixed_se >= target) return kInf;
  for (int n = std::max(2, c.runs); n <= 1000000; n = n < 64 ? n + 1 : static_cast<int>(n * 1.05) + 1) {
    const double se = std::sqrt(fixed + std::max(0.0, var - fixed) * c.runs / n);
    if (twoErrorFactor(n - 1) * se < target) return n;
  }
  return kInf;
}

std::string neededText(double n) {
  return std::isinf(n) ? "no number of our runs would decide it (the paper's own error, or too many)"
                       : "about " + g(n, 3) + " runs would decide it";
}

}  // namespace

Verdict judge(const Comparison& c) {
  Verdict v;
  if (!std::isfinite(c.d) || !std::isfinite(c.se) || !(c.effect > 0)) {
    v.text = "n/a (no error)";
    return v;
  }
  const double k = twoErrorFactor(c.runs - 1);
  v.margin = k * c.se;
  const double part = kEffectFraction * c.effect;
  const std::string m = "2 calibrated errors " + g(v.margin) + " (" + g(k, 3) + " x " + g(c.se) + ", " +
                        std::to_string(c.runs) + " runs)";
  const std::string half = (kEffectFraction == 0.5 ? std::string("half") : g(kEffectFraction) + " of") + " the paper's effect " + g(part);
  if (c.equality) {
    const double off = std::max(0.0, std::abs(c.d) - c.tolerance);
    const std::string what = c.tolerance > 0 ? "off by " + g(std::abs(c.d)) + ", beyond the tolerance " + g(c.tolerance) + " by " + g(off)
                                             : "off by " + g(off);
    if (off > 0 && off >= v.margin) {
      v.kind = VerdictKind::Differs;
      v.text = "differs: " + what + " beyond " + m;
    } else if (v.margin < part) {
      v.kind = VerdictKind::Agrees;
      v.text = "agrees: " + what + " within " + m + " < " + half;
    } else {
      v.kind = VerdictKind::Untestable;
      v.needed = runsToReach(c, part);
      v.text = "untestable: " + m + " not below " + half + "; " + neededText(v.needed);
    }
  } else if (c.d + v.margin < part) {
    v.kind = VerdictKind::Differs;
    v.text = "differs: " + g(c.d) + " + " + m + " below " + half;
  } else if (c.d > 0 && c.d >= v.margin) {
    v.kind = VerdictKind::Agrees;
    v.text = "agrees: " + g(c.d) + " beyond " + m;
  } else {
    v.kind = VerdictKind::Untestable;
    v.needed = runsToReach(c, part / 2);
    v.text = "untestable: " + g(c.d) + " within " + m + ", " + half + " not excluded; " + neededText(v.needed);
  }
  return v;
}

Verdict judgeAll(const std::vector<Verdict>& parts, const std::vector<std::string>& labels) {
  Verdict v;
  if (parts.empty()) return v;
  std::string differs, undecided, missing;
  double needed = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string label = i < labels.size() ? labels[i] : std::to_string(i);
    if (parts[i].kind == VerdictKind::Differs) differs += (differs.empty() ? "" : "; ") + label + ": " + parts[i].text.substr(9);
    if (parts[i].kind == VerdictKind::Untestable) {
      undecided += (undecided.empty() ? "" : ", ") + label;
      needed = std::max(needed, parts[i].needed);
    }
    if (parts[i].kind == VerdictKind::None) missing += (missing.empty() ? "" : ", ") + label;
  }
  if (!differs.empty()) {
    v.kind = VerdictKind::Differs;
    v.text = "differs: " + differs;
  } else if (!undecided.empty()) {
    v.kind = VerdictKind::Untestable;
    v.needed = needed;
    v.text = parts.size() == 1 ? parts[0].text
                               : "untestable at " + undecided + (missing.empty() ? "" : "; no error at " + missing) + "; " +
                                     neededText(needed);
  } else if (!missing.empty()) {
    v.text = parts.size() == 1 ? parts[0].text : "n/a: no error at " + missing;
  } else {
    v.kind = VerdictKind::Agrees;
    v.text = parts.size() == 1 ? parts[0].text : "agrees at all " + std::to_string(parts.size());
  }
  return v;
}

}  // namespace sandpile::study
