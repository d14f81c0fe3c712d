// The report's statistics (issue 29): errors from the spread between independent runs, the
// calibrated two-error margin, weighted straight-line fits, and the three verdicts with the
// number of runs that would decide an undecided one. docs/reproduction.md's header states the
// rules these functions apply; each rule is written there once and applied here only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace sandpile::study {

// P(|t| < x) for Student's t with `dof` degrees of freedom (integer dof >= 1, closed form of
// Abramowitz & Stegun 26.7.3-4); the normal's erf(x / sqrt 2) for dof <= 0.
double studentTwoSided(double x, int dof);

// The factor k with P(|t_dof| < k) = P(|z| < 2) = 0.9545: "two calibrated errors" are k
// standard errors, k -> 2 as dof grows (k = 13.97 at dof 1, 4.53 at 2, 2.32 at 9, 2.13 at 15).
double twoErrorFactor(int dof);

// A statistic with its error between independent runs: se is one standard error, `runs` the
// independent runs it is computed from (its degrees of freedom are runs - 1).
struct RunEstimate {
  double value = std::numeric_limits<double>::quiet_NaN();
  double se = std::numeric_limits<double>::quiet_NaN();
  int runs = 0;
  bool ok() const { return value == value; }
};

// Mean and sd / sqrt(n) over the finite values, one per run.
RunEstimate runMean(const std::vector<double>& perRun);

// Delete-one jackknife over n runs: `without(i)` is the statistic with run i left out, `all`
// with every run. Error sqrt((n - 1) / n * sum (theta_i - mean theta_i)^2); the value is `all`.
RunEstimate jackknife(std::size_t n, double all, const std::function<double(std::size_t)>& without);

// Bootstrap over n runs: `of(sample)` is the statistic of a sample of run indices drawn with
// replacement; `resamples` samples from a splitmix64 stream seeded with `seed`, so the same
// call gives the same error on every machine. Error: the samples' standard deviation.
RunEstimate bootstrap(std::size_t n, double all, const std::function<double(const std::vector<std::size_t>&)>& of,
                      int resamples = 2000, std::uint64_t seed = 29);

// Weighted least squares y = a_g + b x with one intercept per group g (one group: a line) and
// a common slope b, weights 1 / se^2. slope_se from the points' errors, scaled by
// sqrt(chi2 / dof) when that exceeds 1 (the points scatter more than their errors say);
// coefficient[i]: b = sum coefficient[i] y[i], so that two slopes of shared points can be
// differenced with their covariance.
struct SlopeFit {
  double slope = std::numeric_limits<double>::quiet_NaN();
  double slope_se = std::numeric_limits<double>::quiet_NaN();  // scaled as above
  double slope_se_points = std::numeric_limits<double>::quiet_NaN();  // from the points' errors alone
  double chi2 = std::numeric_limits<double>::quiet_NaN();
  int dof = 0;
  std::vector<double> coefficient;
  bool ok() const { return slope == slope && slope_se == slope_se; }
};
SlopeFit fitSlope(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& se,
                  const std::vector<int>& group = {});

// The three verdicts (the header of docs/reproduction.md, "How a row is judged").
enum class VerdictKind { Agrees, Differs, Untestable, None };
const char* verdictName(VerdictKind k);

// The fraction of the paper's effect that two calibrated errors must be below for a row to
// agree, and that an absent effect must be excluded at for a row to differ.
inline constexpr double kEffectFraction = 0.5;

// One comparison. Equality ("the same", "about X"): d = ours - paper's, |d| beyond `tolerance`
// counts. Direction ("smaller", "rises", "increases"): d is signed so that the paper's claim is
// d > 0. se: one standard error of d; runs: the independent runs behind it (the fewer of the
// two sides'); effect: the size of the effect the paper describes (> 0); fixed_se: the part of
// se that more of our runs do not reduce (the paper's own counting error).
struct Comparison {
  bool equality = true;
  double d = std::numeric_limits<double>::quiet_NaN();
  double se = std::numeric_limits<double>::quiet_NaN();
  int runs = 0;
  double effect = std::numeric_limits<double>::quiet_NaN();
  double tolerance = 0;
  double fixed_se = 0;
};
struct Verdict {
  VerdictKind kind = VerdictKind::None;
  double margin = std::numeric_limits<double>::quiet_NaN();  // two calibrated errors, k(runs - 1) se
  double needed = std::numeric_limits<double>::quiet_NaN();  // runs that would decide it (untestable); inf: none would
  std::string text;  // "agrees", "differs: ...", "untestable: ..."
};
// Equality: agrees when max(0, |d| - tolerance) < margin and margin < f effect; differs when
// max(0, |d| - tolerance) >= margin (and > 0); else untestable. Direction: differs when
// d + margin < f effect (even the fraction f of the paper's effect is excluded: a significant
// opposite sign, or an effect significantly smaller than f of the paper's); else agrees when
// d >= margin (and d > 0); else untestable. `needed`: the fewest runs n' with
// k(n' - 1) se' < f effect (equality) or < f effect / 2 (direction), se'^2 = fixed_se^2 +
// (se^2 - fixed_se^2) runs / n': the margin that makes the undecided outcome impossible.
Verdict judge(const Comparison& c);

// A row made of several comparisons (each width, each T): differs when any differs, agrees
// when all agree, else untestable, needing the most runs of its undecided parts. `labels[i]`
// names part i in the text.
Verdict judgeAll(const std::vector<Verdict>& parts, const std::vector<std::string>& labels);

}  // namespace sandpile::study
