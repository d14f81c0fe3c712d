// Pooling independent replicas of one scene (a sweep's grid point): the paper's sample
// average. Its spectra are the average of every segment's periodogram of every replica, so
// alpha and its error come from all segments at once, exactly as if the replicas' segments
// had been one series; the avalanche runs of all replicas are pooled into one T_a; f(w) and
// the time scales are averaged over replicas. Pure: no I/O.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "sandpile/analysis.h"

namespace sandpile {

// The segment average over every segment of the given spectra, which must share their
// frequencies, detrend and window (else std::invalid_argument naming the first that differs).
// S is the mean of all segment periodograms; S_stderr their standard error (NaN with one
// segment in all). Throws std::invalid_argument when spectra is empty.
Spectrum poolSpectra(std::span<const Spectrum> spectra);

// Mean and standard error across replicas of one number.
struct ReplicaMean {
  double mean = 0.0;
  double std_error = 0.0;  // sample std / sqrt(count); NaN when count < 2
  int count = 0;           // replicas with a finite value
};
// Non-finite values are left out; an empty or all-non-finite input gives count 0, mean NaN.
ReplicaMean replicaMean(std::span<const double> values);

// The standard error of the pooled mean run duration R = (sum of all durations) / (all runs)
// with the replicas as the independent units: sqrt(k / (k - 1) * sum_i (D_i - R n_i)^2) / sum_i n_i
// over k replicas with n_i runs of total duration D_i (the ratio estimator's cluster-robust
// error). The runs of one series are not independent: a long-lived state gives a series many
// long runs, and the run-by-run error understates the spread between seeds 1.5 to 6 times at
// (20, 20, T) (docs/sweeps.md). NaN when fewer than 2 replicas have a run, or for a non-finite
// mean (aggregateReplicas then keeps the run-by-run error and says so in its messages).
double pooledLifetimeStdError(std::span<const AvalancheLifetime* const> replicas, double pooled_mean);
// The same from each replica's total duration D_i and run count n_i (as a sweep's children.csv
// gives them: T_a x runs, runs).
double pooledRatioStdError(std::span<const double> totals, std::span<const double> counts, double pooled_mean);

struct ReplicaAggregate {
  int replicas = 0;                        // analyses pooled
  std::optional<Spectrum> x_top_spectrum;  // pooled S of x_top
  std::optional<PowerLawFit> alpha;        // its fit: std_error from the spread of all segments
  std::optional<Spectrum> K_spectrum;
  std::optional<PowerLawFit> alpha_K;
  std::optional<Spectrum> phi_spectrum, theta_spectrum;  // 3D: the top's azimuth, avalanche direction
  std::optional<PowerLawFit> alpha_phi, alpha_theta;
  std::optional<AvalancheLifetime> T_a;    // every replica's runs pooled (paper definition);
                                           // std_error between replicas (pooledLifetimeStdError)
  std::optional<ReplicaMean> f_w;          // f(w) = mean_std, averaged over replicas [particles]
  std::optional<AvalancheTimeScales> time_scales;  // from the pooled T_a and mean f(w)
  std::vector<std::string> messages;       // parts that could not be pooled, "part: why"
};

// Pools the analyses of replicas of one scene (same analysis settings and feed interval T).
// A part is pooled from the replicas that have it; one that no replica has is left empty with
// a message. Never throws for the analyses' contents.
ReplicaAggregate aggregateReplicas(std::span<const JobAnalysis> analyses,
                                   const AnalysisConfig& config, double feed_interval);

}  // namespace sandpile
