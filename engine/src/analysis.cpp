// The analysis of one job (analysis.h): the library's spectrum and avalanche functions applied
// to the series' columns, each part on its own so that one failure loses nothing else.
#include "sandpile/analysis.h"
#include "sandpile/number_text.h"

#include <charconv>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

namespace sandpile {
namespace {

std::string str(double value) { return numberText(value); }

// Runs one part; a std::invalid_argument from the library becomes a message.
template <class Compute>
void attempt(std::vector<std::string>& messages, const std::string& part, Compute&& compute) {
  try {
    compute();
  } catch (const std::invalid_argument& error) {
    messages.push_back(part + ": failed: " + error.what());
  }
}

std::span<const double> column(const Series& series, const char* name) {
  const SeriesColumn* c = series.find(name);
  return c ? std::span<const double>(c->values) : std::span<const double>();
}

// The averaged periodogram of x and its power-law fit; skipped when x holds no whole segment.
void spectrumAndFit(std::span<const double> x, double dt_s, const AnalysisConfig& config,
                    const std::string& part, std::optional<Spectrum>& spectrum,
                    std::optional<PowerLawFit>& fit, std::vector<std::string>& messages) {
  const double segmentSamples = std::round(config.spectrum.segment_length / dt_s);
  if (segmentSamples > static_cast<double>(x.size())) {
    messages.push_back(part + ": skipped: the series lasts " +
                       str(static_cast<double>(x.size()) * dt_s) + " (" +
                       std::to_string(x.size()) + " samples of " + str(dt_s) +
                       "), shorter than analysis.spectrum.segment_length = " +
                       str(config.spectrum.segment_length) +
                       "; lengthen run.duration or shorten the segment");
    return;
  }
  attempt(messages, part, [&] { spectrum = averagedPeriodogram(x, dt_s, config.spectrum); });
  if (spectrum) attempt(messages, part, [&] { fit = fitPowerLaw(*spectrum, config.fit); });
}

// The exponent `part` of the column `name` (x_top, or φ of the top in 3D), leading NaN
// samples dropped (analysis.h).
void analyseTop(std::span<const double> x, double dt_s, const AnalysisConfig& config,
                const std::string& part, const std::string& name, std::optional<Spectrum>& spectrum,
                std::optional<PowerLawFit>& fit, std::size_t& leadingNan, JobAnalysis& out) {
  std::size_t first = 0;
  while (first < x.size() && std::isnan(x[first])) ++first;
  if (first == x.size()) {
    out.messages.push_back(part + ": skipped: " + name +
                           " is NaN at every sample (no particle touches another)");
    return;
  }
  if (first > 0) {
    leadingNan = first;
    out.messages.push_back(part + ": note: the first " + std::to_string(first) + " samples of " +
                           name + " are NaN (no particle touches another yet) and are "
                           "left out; the spectrum starts at t = " + str(out.t[first]));
  }
  for (std::size_t i = first; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      out.messages.push_back(part + ": failed: " + name + " is " + str(x[i]) + " at sample " +
                             std::to_string(i) + " (t = " + str(out.t[i]) +
                             ") after finite samples; the spectrum needs a series without gaps");
      return;
    }
  }
  spectrumAndFit(x.subspan(first), dt_s, config, part, spectrum, fit, out.messages);
}

// alpha_K, T_a (both definitions) and the modes, from k_l and k_r.
void analyseSides(std::span<const double> k_l, std::span<const double> k_r, double dt_s,
                  const AnalysisConfig& config, JobAnalysis& out) {
  std::vector<std::string>& messages = out.messages;
  attempt(messages, "alpha_K", [&] { out.K = modeSignK(k_l, k_r, out.avalanche.k_eq); });
  if (!out.K.empty()) {
    const std::vector<double> K = asSeries(out.K);
    spectrumAndFit(K, dt_s, config, "alpha_K", out.K_spectrum, out.alpha_K, messages);
  }
  attempt(messages, "T_a", [&] { out.T_a = avalancheLifetime(k_l, k_r, dt_s, out.avalanche); });
  attempt(messages, "T_a_deflickered",
          [&] { out.T_a_deflickered = avalancheLifetimeDeflickered(k_l, k_r, dt_s, out.avalanche); });
  attempt(messages, "modes", [&] {
    out.K_prime = modeSignKPrime(k_l, k_r, out.avalanche.k_eq);
    out.modes = classifyModes(out.K_prime, dt_s, out.avalanche);
  });
  if (!out.modes) out.K_prime.clear();
}

// T_s, T*, T_s / T_a from the paper-definition T_a and f(w).
void analyseTimeScales(const JobConfig& config, JobAnalysis& out) {
  const std::string part = "T_s, T_star, Ts_over_Ta";
  if (!config.scene.effects.feeding) {
    out.messages.push_back(part + ": skipped: feeding is off (scene.effects.feeding), so T has no meaning");
  } else if (!out.T_a || !out.f_w) {
    out.messages.push_back(part + ": skipped: they need T_a and f_w");
  } else if (out.T_a->count == 0) {
    out.messages.push_back(part + ": skipped: T_a is undefined (no avalanche run lies inside the series)");
  } else {
    attempt(out.messages, part, [&] {
      out.time_scales = avalancheTimeScales(out.feed_interval, out.T_a->value, out.f_w->mean_std);
    });
  }
}

}  // namespace

JobAnalysis analyseSeries(const Series& series, const JobConfig& config,
                          const CancelToken* cancel) {
  JobAnalysis out;
  const AnalysisConfig& a = config.analysis;
  out.feed_interval = config.scene.feed.interval;
  out.avalanche = a.avalanche.forFeedInterval(out.feed_interval);
  out.samples = series.rows();
  if (!a.enabled) {
    out.messages.push_back("analysis: skipped: analysis.enabled is false");
    return out;
  }
  const std::span<const double> t = column(series, "t");
  if (t.size() < 2) {
    out.messages.push_back("analysis: skipped: the series has " + std::to_string(t.size()) +
                           " samples; at least 2 are needed");
    return out;
  }
  out.t.assign(t.begin(), t.end());
  // The engine samples every round(sample_interval / dt) steps: take the interval it used.
  out.sample_interval = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  const double dt_s = out.sample_interval;

  throwIfCancelled(cancel);
  if (config.scene.dimension == 3) {
    // 3D (paper §6): α_φ of the top's azimuth and α_θ of the avalanche direction.
    const std::span<const double> phi = column(series, "phi_top"), theta = column(series, "theta");
    if (phi.empty())
      out.messages.push_back("alpha_phi: skipped: observables.x_top is off");
    else
      analyseTop(phi, dt_s, a, "alpha_phi", "phi_top", out.phi_spectrum, out.alpha_phi,
                 out.phi_leading_nan, out);
    throwIfCancelled(cancel);
    if (theta.empty())
      out.messages.push_back("alpha_theta: skipped: observables.theta is off");
    else
      spectrumAndFit(theta, dt_s, a, "alpha_theta", out.theta_spectrum, out.alpha_theta,
                     out.messages);
    out.messages.push_back("alpha: skipped: a 3D scene has alpha_phi and alpha_theta instead");
  } else {
    const std::span<const double> x_top = column(series, "x_top");
    if (x_top.empty()) {
      out.messages.push_back("alpha: skipped: observables.x_top is off");
    } else {
      analyseTop(x_top, dt_s, a, "alpha", "x_top", out.x_top_spectrum, out.alpha,
                 out.x_top_leading_nan, out);
    }
  }

  throwIfCancelled(cancel);
  const std::span<const double> k_l = column(series, "k_l"), k_r = column(series, "k_r");
  if (k_l.empty() || k_r.empty()) {
    for (const char* part : {"alpha_K", "T_a", "T_a_deflickered", "modes"})
      out.messages.push_back(std::string(part) + ": skipped: observables.k_lr is off");
  } else {
    analyseSides(k_l, k_r, dt_s, a, out);
  }

  throwIfCancelled(cancel);
  const std::span<const double> feeding = column(series, "feeding");
  if (!feeding.empty()) {
    out.mode_memory_cycles_planned = config.scene.feed.pauses.cycles;
    if (!out.modes)
      out.messages.push_back("mode_memory: skipped: it needs the modes (K' from k_l, k_r)");
    else
      attempt(out.messages, "mode_memory", [&] {
        out.mode_memory = modeMemory(feeding, t, out.K_prime, k_l, k_r, dt_s, out.avalanche,
                                     config.scene.feed.pauses.k_star);
      });
  }

  throwIfCancelled(cancel);
  const std::span<const double> n_l = column(series, "N_l"), n_r = column(series, "N_r");
  if (n_l.empty() || n_r.empty()) {
    out.messages.push_back("f_w: skipped: observables.n_lr is off");
  } else {
    attempt(out.messages, "f_w", [&] { out.f_w = sizeFluctuation(n_l, n_r); });
  }

  analyseTimeScales(config, out);
  return out;
}

}  // namespace sandpile
