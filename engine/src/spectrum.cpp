// Averaged periodogram and power-law fit (spectrum.h). The only file of the project that
// includes FFTW: a real-to-complex transform per segment, one plan per length, made once.
#include "sandpile/spectrum.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <numbers>
#include <stdexcept>

#include "sandpile/number_text.h"

namespace sandpile {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string str(double v) { return numberText(v); }

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(what); }

// 64-byte aligned scratch buffer. FFTW's new-array execute needs arrays aligned like those the
// plan was made with; every buffer here (the planning ones included) comes from this type.
template <class T>
class AlignedBuffer {
 public:
  explicit AlignedBuffer(std::size_t n) {
    std::size_t bytes = ((n * sizeof(T) + 63) / 64) * 64;
    data_ = static_cast<T*>(std::aligned_alloc(64, bytes == 0 ? 64 : bytes));
    if (data_ == nullptr) throw std::bad_alloc();
  }
  ~AlignedBuffer() { std::free(data_); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  T* get() const { return data_; }

 private:
  T* data_ = nullptr;
};

// One r2c plan per transform length, made under a mutex (the FFTW planner is not thread safe)
// and kept until the process exits, when the cache's destructor frees them (after main, when
// no analysis runs any more). FFTW_ESTIMATE: the planner neither times nor touches the
// arrays, so the plan, hence the result, does not depend on timing noise.
class PlanCache {
 public:
  ~PlanCache() {
    for (auto& [length, plan] : plans_) fftw_destroy_plan(plan);
  }
  fftw_plan r2c(int length) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = plans_.find(length);
    if (it != plans_.end()) return it->second;
    AlignedBuffer<double> in(static_cast<std::size_t>(length));
    AlignedBuffer<fftw_complex> out(static_cast<std::size_t>(length / 2 + 1));
    fftw_plan plan = fftw_plan_dft_r2c_1d(length, in.get(), out.get(), FFTW_ESTIMATE);
    if (plan == nullptr)
      throw std::runtime_error("FFTW could not plan an r2c transform of length " + std::to_string(length));
    plans_.emplace(length, plan);
    return plan;
  }

 private:
  std::mutex mutex_;
  std::map<int, fftw_plan> plans_;
};

fftw_plan r2cPlan(int length) {
  static PlanCache cache;
  return cache.r2c(length);
}

// Removes the mean, or the least-squares line a + b (j - jc), from y in place.
void detrend(double* y, std::size_t n, Detrend kind) {
  double mean = 0.0;
  for (std::size_t j = 0; j < n; ++j) mean += y[j];
  mean /= static_cast<double>(n);
  if (kind == Detrend::Mean) {
    for (std::size_t j = 0; j < n; ++j) y[j] -= mean;
    return;
  }
  const double jc = 0.5 * static_cast<double>(n - 1);
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const double u = static_cast<double>(j) - jc;
    sxy += u * (y[j] - mean);
    sxx += u * u;
  }
  const double b = sxx > 0.0 ? sxy / sxx : 0.0;
  for (std::size_t j = 0; j < n; ++j) y[j] -= mean + b * (static_cast<double>(j) - jc);
}

// Ordinary least squares y = a + b x.
struct LineFit {
  double slope = kNaN, intercept = kNaN, slope_stderr = kNaN;
  int n = 0;
};

LineFit fitLine(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit fit;
  fit.n = static_cast<int>(x.size());
  if (fit.n < 2) return fit;
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= fit.n;
  my /= fit.n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0.0)) return fit;
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  if (fit.n >= 3) {
    double ssr = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double r = y[i] - (fit.intercept + fit.slope * x[i]);
      ssr += r * r;
    }
    fit.slope_stderr = std::sqrt(ssr / (fit.n - 2) / sxx);
  }
  return fit;
}

// The fit points (log10 f, log10 S) of one periodogram over the indices in range.
// Bins: bin[i] is the log bin of index range[i], or empty for the unbinned fit.
void fitPoints(std::span<const double> f, std::span<const double> S,
               const std::vector<std::size_t>& range, const std::vector<int>& bin,
               std::vector<double>& lx, std::vector<double>& ly) {
  lx.clear();
  ly.clear();
  if (bin.empty()) {
    for (std::size_t k : range) {
      if (S[k] > 0.0) {
        lx.push_back(std::log10(f[k]));
        ly.push_back(std::log10(S[k]));
      }
    }
    return;
  }
  // range is sorted by f, so the members of a bin are contiguous.
  std::size_t i = 0;
  while (i < range.size()) {
    std::size_t j = i;
    double sum_lf = 0.0, sum_s = 0.0;
    int members = 0;
    while (j < range.size() && bin[j] == bin[i]) {
      sum_lf += std::log10(f[range[j]]);
      sum_s += S[range[j]];
      ++members;
      ++j;
    }
    const double mean_s = sum_s / members;
    if (mean_s > 0.0) {
      lx.push_back(sum_lf / members);
      ly.push_back(std::log10(mean_s));
    }
    i = j;
  }
}

}  // namespace

std::span<const double> Spectrum::segment(int i) const {
  if (i < 0 || i >= segments) invalid("segment index = " + std::to_string(i) + " is outside [0, " +
                                      std::to_string(segments) + ")");
  const std::size_t m = f.size();
  return std::span<const double>(segment_S).subspan(static_cast<std::size_t>(i) * m, m);
}

void averageSegments(Spectrum& out) {
  const std::size_t nf = out.f.size();
  const std::size_t nseg = static_cast<std::size_t>(std::max(out.segments, 0));
  // Mean and standard error of the mean across segments (two passes for accuracy).
  out.S.assign(nf, 0.0);
  out.S_stderr.assign(nf, kNaN);
  for (std::size_t s = 0; s < nseg; ++s)
    for (std::size_t k = 0; k < nf; ++k) out.S[k] += out.segment_S[s * nf + k];
  for (std::size_t k = 0; k < nf; ++k) out.S[k] /= static_cast<double>(nseg);
  if (nseg >= 2) {
    std::vector<double> ss(nf, 0.0);
    for (std::size_t s = 0; s < nseg; ++s)
      for (std::size_t k = 0; k < nf; ++k) {
        const double d = out.segment_S[s * nf + k] - out.S[k];
        ss[k] += d * d;
      }
    for (std::size_t k = 0; k < nf; ++k)
      out.S_stderr[k] = std::sqrt(ss[k] / static_cast<double>(nseg - 1) / static_cast<double>(nseg));
  }
}

Spectrum averagedPeriodogram(std::span<const double> x, double dt_s, const SpectrumConfig& config) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) invalid("dt_s = " + str(dt_s) + " must be positive and finite");
  if (!(config.segment_length > 0.0) || !std::isfinite(config.segment_length))
    invalid("segment_length = " + str(config.segment_length) + " must be positive and finite");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) invalid("x[" + std::to_string(i) + "] = " + str(x[i]) + " is not finite");
  const double samples = std::round(config.segment_length / dt_s);
  if (samples < 2.0)
    invalid("segment_length = " + str(config.segment_length) + " is " + str(samples) +
            " samples at dt_s = " + str(dt_s) + "; a segment needs at least 2");
  if (samples > static_cast<double>(x.size()))
    invalid("segment_length = " + str(config.segment_length) + " (" + str(samples) +
            " samples at dt_s = " + str(dt_s) + ") exceeds the series (" + std::to_string(x.size()) +
            " samples)");
  if (samples > static_cast<double>(std::numeric_limits<int>::max()))
    invalid("segment_length = " + str(config.segment_length) + " is too many samples for one transform");

  const std::size_t L = static_cast<std::size_t>(samples);
  const std::size_t nseg = x.size() / L;
  const std::size_t nf = L / 2;  // k = 1 .. floor(L/2)

  Spectrum out;
  out.segments = static_cast<int>(nseg);
  out.segment_samples = L;
  out.segment_length = static_cast<double>(L) * dt_s;
  out.dt = dt_s;
  out.df = 1.0 / out.segment_length;
  out.samples_unused = x.size() - nseg * L;
  out.detrend = config.detrend;
  out.window = config.window;
  out.f.resize(nf);
  for (std::size_t k = 0; k < nf; ++k) out.f[k] = static_cast<double>(k + 1) * out.df;
  out.segment_S.assign(nseg * nf, 0.0);

  std::vector<double> window;
  double U = 1.0;  // (1/L) sum w_j^2
  if (config.window == Window::Hann) {
    window.resize(L);
    double sum = 0.0;
    for (std::size_t j = 0; j < L; ++j) {
      window[j] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(j) / static_cast<double>(L)));
      sum += window[j] * window[j];
    }
    U = sum / static_cast<double>(L);
  }

  const fftw_plan plan = r2cPlan(static_cast<int>(L));
  AlignedBuffer<double> in(L);
  AlignedBuffer<fftw_complex> spec(L / 2 + 1);
  const double scale = dt_s / (static_cast<double>(L) * U);
  for (std::size_t s = 0; s < nseg; ++s) {
    double* y = in.get();
    std::memcpy(y, x.data() + s * L, L * sizeof(double));
    detrend(y, L, config.detrend);
    if (!window.empty())
      for (std::size_t j = 0; j < L; ++j) y[j] *= window[j];
    fftw_execute_dft_r2c(plan, y, spec.get());
    double* row = out.segment_S.data() + s * nf;
    for (std::size_t k = 1; k <= nf; ++k) {
      const double re = spec.get()[k][0], im = spec.get()[k][1];
      const double c = (2 * k == L) ? 1.0 : 2.0;  // the Nyquist bin of an even L has no twin
      row[k - 1] = c * scale * (re * re + im * im);
    }
  }

  averageSegments(out);
  return out;
}

PowerLawFit fitPowerLaw(const Spectrum& spectrum, const PowerLawFitConfig& config) {
  if (!(config.f_lo > 0.0) || !std::isfinite(config.f_lo))
    invalid("f_lo = " + str(config.f_lo) + " must be positive and finite");
  if (!(config.f_lo < config.f_hi) || !std::isfinite(config.f_hi))
    invalid("f_lo = " + str(config.f_lo) + " must be below f_hi = " + str(config.f_hi));
  if (config.bins_per_decade < 1)
    invalid("bins_per_decade = " + std::to_string(config.bins_per_decade) + " must be at least 1");
  if (config.min_points < 3)
    invalid("min_points = " + std::to_string(config.min_points) + " must be at least 3");
  if (spectrum.f.size() != spectrum.S.size() ||
      spectrum.segment_S.size() != spectrum.f.size() * static_cast<std::size_t>(std::max(spectrum.segments, 0)))
    invalid("spectrum: inconsistent array sizes (f " + std::to_string(spectrum.f.size()) + ", S " +
            std::to_string(spectrum.S.size()) + ", segment_S " + std::to_string(spectrum.segment_S.size()) + ")");

  // Open interval (f_lo, f_hi), with a relative 1e-9 margin against round-off of k Δf.
  const double lo = config.f_lo * (1.0 + 1e-9), hi = config.f_hi * (1.0 - 1e-9);
  std::vector<std::size_t> range;
  for (std::size_t k = 0; k < spectrum.f.size(); ++k)
    if (spectrum.f[k] > lo && spectrum.f[k] < hi) range.push_back(k);
  std::vector<int> bin;
  if (config.binning == FitBinning::LogBins) {
    bin.reserve(range.size());
    for (std::size_t k : range)
      bin.push_back(static_cast<int>(std::floor(config.bins_per_decade * std::log10(spectrum.f[k] / config.f_lo))));
  }

  PowerLawFit fit;
  fit.f_lo = config.f_lo;
  fit.f_hi = config.f_hi;
  fit.segments = spectrum.segments;
  fit.segment_length = spectrum.segment_length;
  fit.binning = config.binning == FitBinning::None
                    ? "none"
                    : "log10 bins, " + std::to_string(config.bins_per_decade) + " per decade";

  std::vector<double> lx, ly;
  fitPoints(spectrum.f, spectrum.S, range, bin, lx, ly);
  if (static_cast<int>(lx.size()) < config.min_points)
    invalid("fit range f_lo = " + str(config.f_lo) + " .. f_hi = " + str(config.f_hi) + " holds " +
            std::to_string(lx.size()) + " usable points (spectrum f = " +
            (spectrum.f.empty() ? std::string("none") : str(spectrum.f.front()) + " .. " + str(spectrum.f.back())) +
            " step " + str(spectrum.df) + "); need at least min_points = " + std::to_string(config.min_points));
  const LineFit mean_fit = fitLine(lx, ly);
  fit.value = mean_fit.slope;
  fit.intercept = mean_fit.intercept;
  fit.regression_std_error = mean_fit.slope_stderr;
  fit.points = mean_fit.n;

  // Per-segment slopes, each segment fitted exactly as the mean.
  std::vector<double> slopes;
  for (int s = 0; s < spectrum.segments; ++s) {
    fitPoints(spectrum.f, spectrum.segment(s), range, bin, lx, ly);
    if (static_cast<int>(lx.size()) < config.min_points) continue;
    const LineFit seg = fitLine(lx, ly);
    if (std::isfinite(seg.slope)) slopes.push_back(seg.slope);
  }
  fit.segments_fitted = static_cast<int>(slopes.size());
  fit.segment_slope_mean = kNaN;
  if (!slopes.empty()) {
    double m = 0.0;
    for (double v : slopes) m += v;
    m /= static_cast<double>(slopes.size());
    fit.segment_slope_mean = m;
    if (slopes.size() >= 2) {
      double ss = 0.0;
      for (double v : slopes) ss += (v - m) * (v - m);
      fit.std_error = std::sqrt(ss / static_cast<double>(slopes.size() - 1) / static_cast<double>(slopes.size()));
      fit.stderr_method = "segment_spread";
    }
  }
  if (slopes.size() < 2) {
    fit.std_error = fit.regression_std_error;
    fit.stderr_method = "regression";
  }

  fit.fit_S.assign(spectrum.f.size(), kNaN);
  for (std::size_t k : range) fit.fit_S[k] = std::pow(10.0, fit.intercept) * std::pow(spectrum.f[k], fit.value);
  return fit;
}

}  // namespace sandpile
