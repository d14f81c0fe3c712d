// Pooling replicas (replicas.h).
#include "sandpile/replicas.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "sandpile/number_text.h"

namespace sandpile {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The pooled spectrum of one channel and its fit, from the replicas that have it.
void poolChannel(std::span<const JobAnalysis> analyses, std::optional<Spectrum> JobAnalysis::*spectrum,
                 const PowerLawFitConfig& fit, const std::string& part, std::optional<Spectrum>& pooled,
                 std::optional<PowerLawFit>& fitted, std::vector<std::string>& messages) {
  std::vector<Spectrum> spectra;
  for (const JobAnalysis& a : analyses)
    if (a.*spectrum) spectra.push_back(*(a.*spectrum));
  if (spectra.empty()) {
    messages.push_back(part + ": skipped: no replica has this spectrum");
    return;
  }
  if (spectra.size() < analyses.size())
    messages.push_back(part + ": note: " + std::to_string(spectra.size()) + " of " +
                       std::to_string(analyses.size()) + " replicas have this spectrum");
  try {
    pooled = poolSpectra(spectra);
    fitted = fitPowerLaw(*pooled, fit);
  } catch (const std::invalid_argument& e) {
    messages.push_back(part + ": failed: " + e.what());
  }
}

}  // namespace

Spectrum poolSpectra(std::span<const Spectrum> spectra) {
  if (spectra.empty()) throw std::invalid_argument("poolSpectra: no spectra to pool");
  Spectrum out = spectra[0];
  out.segment_S.clear();
  out.segments = 0;
  out.samples_unused = 0;
  for (std::size_t i = 0; i < spectra.size(); ++i) {
    const Spectrum& s = spectra[i];
    const std::string which = "poolSpectra: spectrum " + std::to_string(i);
    if (s.f != out.f)
      throw std::invalid_argument(which + " has other frequencies (segment length " +
                                  numberText(s.segment_length) + " vs " + numberText(out.segment_length) +
                                  ", sample interval " + numberText(s.dt) + " vs " + numberText(out.dt) + ")");
    if (s.detrend != out.detrend || s.window != out.window)
      throw std::invalid_argument(which + " has another detrend or window");
    out.segment_S.insert(out.segment_S.end(), s.segment_S.begin(), s.segment_S.end());
    out.segments += s.segments;
    out.samples_unused += s.samples_unused;
  }
  averageSegments(out);
  return out;
}

double pooledRatioStdError(std::span<const double> totals, std::span<const double> counts, double pooled_mean) {
  double k = 0.0, n = 0.0, ss = 0.0;  // k: the replicas with a run (the others add 0 to ss)
  for (std::size_t i = 0; i < totals.size() && i < counts.size(); ++i) {
    k += counts[i] > 0;
    n += counts[i];
    ss += (totals[i] - pooled_mean * counts[i]) * (totals[i] - pooled_mean * counts[i]);
  }
  if (k < 2 || !std::isfinite(pooled_mean)) return kNaN;
  return std::sqrt(k / (k - 1) * ss) / n;
}

double pooledLifetimeStdError(std::span<const AvalancheLifetime* const> replicas, double pooled_mean) {
  std::vector<double> totals, counts;
  for (const AvalancheLifetime* r : replicas) {
    double total = 0.0;
    for (double d : r->durations) total += d;
    totals.push_back(total);
    counts.push_back(static_cast<double>(r->durations.size()));
  }
  return pooledRatioStdError(totals, counts, pooled_mean);
}

ReplicaMean replicaMean(std::span<const double> values) {
  ReplicaMean r;
  double sum = 0.0;
  for (double v : values)
    if (std::isfinite(v)) {
      sum += v;
      ++r.count;
    }
  r.mean = r.count ? sum / r.count : kNaN;
  r.std_error = kNaN;
  if (r.count >= 2) {
    double ss = 0.0;
    for (double v : values)
      if (std::isfinite(v)) ss += (v - r.mean) * (v - r.mean);
    r.std_error = std::sqrt(ss / (r.count - 1) / r.count);
  }
  return r;
}

ReplicaAggregate aggregateReplicas(std::span<const JobAnalysis> analyses,
                                   const AnalysisConfig& config, double feed_interval) {
  ReplicaAggregate out;
  out.replicas = static_cast<int>(analyses.size());
  if (analyses.empty()) {
    out.messages.push_back("replicas: none finished yet");
    return out;
  }
  poolChannel(analyses, &JobAnalysis::x_top_spectrum, config.fit, "alpha", out.x_top_spectrum,
              out.alpha, out.messages);
  poolChannel(analyses, &JobAnalysis::K_spectrum, config.fit, "alpha_K", out.K_spectrum,
              out.alpha_K, out.messages);
  // 3D scenes have alpha_phi and alpha_theta in place of alpha and alpha_K (and 2D the other
  // way round): pool the pair the replicas have, and say nothing of the other.
  const bool is3d = analyses[0].phi_spectrum || analyses[0].theta_spectrum;
  if (is3d) {
    out.messages.clear();
    poolChannel(analyses, &JobAnalysis::phi_spectrum, config.fit, "alpha_phi", out.phi_spectrum,
                out.alpha_phi, out.messages);
    poolChannel(analyses, &JobAnalysis::theta_spectrum, config.fit, "alpha_theta",
                out.theta_spectrum, out.alpha_theta, out.messages);
  }

  AvalancheLifetime pooled;
  std::vector<const AvalancheLifetime*> lifetimes;
  std::vector<double> sizes;
  for (const JobAnalysis& a : analyses) {
    if (a.T_a) {
      if (lifetimes.empty()) {
        pooled.definition = a.T_a->definition;
        pooled.k_a = a.T_a->k_a;
        pooled.k_a_low = a.T_a->k_a_low;
        pooled.merge_gap = a.T_a->merge_gap;
      }
      lifetimes.push_back(&*a.T_a);
      pooled.durations.insert(pooled.durations.end(), a.T_a->durations.begin(), a.T_a->durations.end());
      pooled.censored += a.T_a->censored;
    }
    if (a.f_w) sizes.push_back(a.f_w->mean_std);
  }
  if (!lifetimes.empty()) {
    summariseDurations(pooled);
    const double between = pooledLifetimeStdError(lifetimes, pooled.value);
    if (std::isfinite(between)) pooled.std_error = between;
    else if (pooled.count > 0)
      out.messages.push_back("T_a: error from the runs of one replica only (fewer than 2 replicas have a run): it "
                             "understates the spread between seeds");
    out.T_a = pooled;
  } else {
    out.messages.push_back("T_a: skipped: no replica has T_a");
  }
  if (!sizes.empty()) out.f_w = replicaMean(sizes);
  else out.messages.push_back("f_w: skipped: no replica has f_w");

  const std::string part = "T_s, T_star, Ts_over_Ta";
  if (!(feed_interval > 0) || !std::isfinite(feed_interval)) {
    out.messages.push_back(part + ": skipped: no feed interval (feeding is off)");
  } else if (!out.T_a || !out.f_w || !std::isfinite(out.T_a->value) || !(out.f_w->mean > 0)) {
    out.messages.push_back(part + ": skipped: they need a pooled T_a and f_w");
  } else {
    try {
      out.time_scales = avalancheTimeScales(feed_interval, out.T_a->value, out.f_w->mean);
    } catch (const std::invalid_argument& e) {
      out.messages.push_back(part + ": failed: " + e.what());
    }
  }
  return out;
}

}  // namespace sandpile
