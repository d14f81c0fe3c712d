// Avalanche statistics of the 2D pile (paper §4, §5): the side indicators K and K', the
// left/right/competitive modes, the avalanche lifetime T_a, the avalanche size f(w) and the
// time scales T_s = T f(w), T* = T_a / f(w). Pure functions over series sampled every dt_s;
// no I/O.
//
// Units: k_l, k_r in [m g d] (kinetic energy of the particles with x < -d, x > d); times in
// [sqrt(d/g)]; N_l, N_r in particles [1].
//
// Sampling convention: a sample stands for the interval dt_s that starts at it, so a run of
// m consecutive samples lasts m dt_s.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace sandpile {

// What "k_l or k_r is kept larger than k_a" (paper §5.1) is read as.
//   EitherSide: runs of max(k_l, k_r) > k_a, one run however the two sides overlap. The
//     paper's plain reading and the default.
//   EachSide: runs of k_l > k_a and runs of k_r > k_a counted separately and pooled (a
//     variant listed in physics notes §5; it gives shorter lifetimes).
enum class LifetimeSides { EitherSide, EachSide };

struct AvalancheConfig {
  // --- K' and modes (paper §4.2) ---
  // K' = 0, and K = -1, when |k_r - k_l| <= k_eq [m g d]. Exact equality never happens in floating point;
  // in a pile at rest both energies decay to round-off. 1e-8 is 1 % of the paper's rest
  // level k* = 1e-6 m g d (§4.3), so K' = 0 means "both sides at rest".
  double k_eq = 1.0e-8;
  // Δt, the length of the window [t - Δt/2, t + Δt/2] [sqrt(d/g)]. The paper uses Δt = 50 T
  // (T the feed interval); the default is 50 T for the engine's default T = 5
  // (FeedConfig::interval). Callers with another T should pass 50 T.
  double mode_window = 250.0;
  // Right (left) mode when K' = 1 (-1) holds for more than gamma of the window [1]; the
  // paper's 0.5 < gamma < 1, 0.8 for T = 2 and 0.6 for T = 80. Accepted: 0.5 <= gamma < 1.
  double gamma = 0.8;

  // --- T_a (paper §5.1) ---
  double k_a = 0.05;              // avalanche threshold [m g d], the paper's k_a
  LifetimeSides sides = LifetimeSides::EitherSide;
  // De-flickered T_a only (avalancheLifetimeDeflickered); the paper's definition ignores both.
  // Runs separated by a gap shorter than merge_gap are joined, the gap counted in the run
  // [sqrt(d/g)]; 0 disables merging. 1 time unit: the flicker at each impact splits one
  // avalanche into runs separated by gaps well below that (physics notes §5).
  double merge_gap = 1.0;
  // Hysteresis: a run starts when the energy exceeds k_a and ends at the first sample no
  // longer above k_a_low = hysteresis_factor * k_a [1], 0 < hysteresis_factor <= 1; 1
  // disables it.
  double hysteresis_factor = 1.0;
};

// K(t) = 1 if k_r - k_l > k_eq else -1 (paper eq. K, with the tie tolerance of K': a tie,
// |k_r - k_l| <= k_eq, is eq. K's "otherwise", -1). At rest both energies are round-off (1e-25
// to 1e-23 m g d awake, exactly 0 asleep), so without a tolerance the sign of round-off would
// decide K; k_eq = 0 is the literal comparison k_l < k_r.
std::vector<std::int8_t> modeSignK(std::span<const double> k_l, std::span<const double> k_r, double k_eq);
// K'(t) = 1 if k_r - k_l > k_eq, -1 if k_l - k_r > k_eq, else 0 (paper eq. newK with the
// tolerance k_eq).
std::vector<std::int8_t> modeSignKPrime(std::span<const double> k_l, std::span<const double> k_r,
                                        double k_eq);
// An indicator series as doubles, for averagedPeriodogram (the spectrum of K, paper §4.1).
std::vector<double> asSeries(std::span<const std::int8_t> indicator);

// Durations of the runs of one mode.
struct ModeDurations {
  // Durations [sqrt(d/g)] of the runs that begin and end inside the series, in time order.
  // Runs touching the first or the last sample are cut by the series ends and left out.
  std::vector<double> durations;
  double mean = 0.0;              // mean of durations, NaN when count == 0 [sqrt(d/g)]
  int count = 0;                  // durations.size()
  int censored = 0;               // runs left out because a series end cuts them
};

// Mode series and statistics. Mode values: 1 right, -1 left, 0 competitive.
struct ModeStats {
  std::vector<std::int8_t> mode;
  double fraction_left = 0.0, fraction_right = 0.0, fraction_competitive = 0.0;  // of samples [1]
  ModeDurations left, right, competitive;
  std::size_t window_samples = 0; // 2h + 1, h = round(mode_window / (2 dt_s)) [samples]
  double mode_window = 0.0, gamma = 0.0;  // as used
};

// Modes from a K' series (values -1, 0, 1). At sample i the window is the samples
// i-h .. i+h, h = round(mode_window / (2 dt_s)); the mode is right (left) when the count of
// K' = 1 (-1) in it exceeds gamma times the number of samples in it, competitive otherwise.
// Near the ends the window is truncated to the samples that exist and the fraction is taken
// of the truncated window. Running counts: O(n). Throws std::invalid_argument for dt_s or
// mode_window not positive and finite, gamma outside [0.5, 1), a K' value outside {-1, 0, 1}.
ModeStats classifyModes(std::span<const std::int8_t> k_prime, double dt_s, const AvalancheConfig& config);

// ---- Mode memory (paper §4.3, Tables SM1 and SM2; docs/analysis.md "Mode memory") ----
// Feeding stops and restarts (scene.feed.pauses); the mode of the last Δt fed before each stop
// is compared with the mode of the first Δt fed after the restart.

// Why a cycle is or is not in the tables.
enum class ModeMemoryStatus {
  Counted,     // both windows whole and fed, the pause ended at k_l, k_r <= k*
  Censored,    // the pause reached its longest time (scene.feed.pauses.max_pause)
  Incomplete,  // a window is cut by the series' ends or by another pause
  Unfinished,  // the series ends inside the pause
};
const char* toString(ModeMemoryStatus);

// One stop/restart cycle. Modes: 1 right, -1 left, 0 competitive (classifyModes).
struct ModeMemoryCycle {
  double stop_time = 0.0;     // the first paused sample [sqrt(d/g)]
  double restart_time = 0.0;  // the first fed sample after the pause, NaN when unfinished [sqrt(d/g)]
  bool before_known = false, after_known = false;  // whether the window was whole and fed
  std::int8_t before = 0, after = 0;               // modes (meaningful when known)
  ModeMemoryStatus status = ModeMemoryStatus::Counted;
  // The other reading: the mode at the stop sample and at the restart sample themselves, each
  // window centred there (the paper's mode at time t, §4.2), so half of each lies in the pause.
  // Known when the window lies inside the series.
  bool before_centred_known = false, after_centred_known = false;
  std::int8_t before_centred = 0, after_centred = 0;
};

// A count out of a total, its fraction p = count / total and the binomial standard error
// sqrt(p (1 - p) / total); both NaN when total is 0.
struct Proportion {
  std::size_t count = 0, total = 0;
  double fraction = 0.0, std_error = 0.0;  // [1]
};
Proportion proportion(std::size_t count, std::size_t total);

// The paper's two tables over the counted cycles.
struct ModeMemoryTables {
  // Table SM1, L or R before the stop: after it the same mode, C, or the contrary one.
  Proportion lr_same, lr_competitive, lr_contrary;
  // Table SM2, C before the stop: after it C, or L or R.
  Proportion c_competitive, c_lr;
};
// Over the cycles counted (status Counted); `centred`: their centred modes, over the cycles
// whose pause ended at k* (not censored, not unfinished) and whose centred windows are known.
ModeMemoryTables tabulateModeMemory(std::span<const ModeMemoryCycle> cycles, bool centred = false);

struct ModeMemory {
  std::vector<ModeMemoryCycle> cycles;  // in time order
  ModeMemoryTables tables;
  ModeMemoryTables tables_centred;      // the same with the modes at the stop and restart samples
  std::size_t window_samples = 0;       // 2h + 1, as classifyModes' window [samples]
  double mode_window = 0.0, gamma = 0.0, k_star = 0.0;  // as used
};

// The cycles of a series with its column `feeding` (1 fed, 0 paused) and K' = modeSignKPrime
// (k_l, k_r, k_eq). A stop is a sample with feeding 0 after one with 1, the restart the next
// sample with 1. The mode before is classifyModes' mode at the centre of the 2h + 1 samples
// just before the stop sample, the mode after the one at the centre of the 2h + 1 samples from
// the restart sample on (h = round(mode_window / (2 dt_s))); each window must be whole and fed.
// The centred modes are classifyModes' modes at the stop sample and at the restart sample.
// The pause ended at k* when k_l and k_r at the restart sample are both <= k_star, else it is
// censored. Throws std::invalid_argument for mismatched lengths and classifyModes' reasons.
ModeMemory modeMemory(std::span<const double> feeding, std::span<const double> t,
                      std::span<const std::int8_t> k_prime, std::span<const double> k_l,
                      std::span<const double> k_r, double dt_s, const AvalancheConfig& config,
                      double k_star);

// An avalanche lifetime and the definition it was measured with.
struct AvalancheLifetime {
  std::string definition;         // e.g. "runs of max(k_l, k_r) > k_a = 0.05; ..."
  double value = 0.0;             // mean run duration [sqrt(d/g)], NaN when count == 0
  double std_error = 0.0;         // sample std of durations / sqrt(count), NaN when count < 2
  int count = 0;                  // runs averaged
  int censored = 0;               // runs cut by a series end, left out
  std::vector<double> durations;  // the runs averaged, in time order [sqrt(d/g)]
  double k_a = 0.0, k_a_low = 0.0, merge_gap = 0.0;  // as used
};

// Sets count, value and std_error from durations (how every lifetime is summarised; pooling
// the runs of several series calls it on their durations together).
void summariseDurations(AvalancheLifetime& lifetime);

// T_a exactly as the paper defines it (§5.1): the mean duration of the runs where k_l or k_r
// (read per config.sides; default max(k_l, k_r)) is strictly above k_a. Runs that touch the
// first or last sample are cut by the series ends and left out. merge_gap and
// hysteresis_factor are ignored. Throws std::invalid_argument for mismatched lengths, a
// non-finite sample, dt_s or k_a not positive and finite.
AvalancheLifetime avalancheLifetime(std::span<const double> k_l, std::span<const double> k_r,
                                    double dt_s, const AvalancheConfig& config);
// The de-flickered T_a: runs start above k_a and end at the first sample not above
// k_a_low = hysteresis_factor k_a; runs separated by gaps shorter than merge_gap are merged
// (gap included); then runs cut by the series ends are left out. With merge_gap = 0 and hysteresis_factor = 1 it equals
// avalancheLifetime. Also throws for merge_gap < 0 or hysteresis_factor outside (0, 1].
AvalancheLifetime avalancheLifetimeDeflickered(std::span<const double> k_l, std::span<const double> k_r,
                                               double dt_s, const AvalancheConfig& config);

// f(w), the typical avalanche size (paper §5.1): the standard deviation of N_l(t) and of
// N_r(t). Population standard deviation (1/n): a descriptive statistic of the whole series.
struct SizeFluctuation {
  double std_left = 0.0, std_right = 0.0;  // [particles]
  double mean_std = 0.0;          // (std_left + std_right) / 2, the f(w) to use [particles]
  double mean_left = 0.0, mean_right = 0.0;  // time means of N_l, N_r [particles]
  std::size_t samples = 0;
};
// Throws std::invalid_argument for mismatched lengths, fewer than 2 samples, a non-finite one.
SizeFluctuation sizeFluctuation(std::span<const double> n_left, std::span<const double> n_right);

// f(w) of shorter series: N_l and N_r cut into consecutive windows of `window` samples (a
// remainder shorter than a window left out) and sizeFluctuation's mean_std taken of each. Its
// mean over the windows is f(w) of a series of that length; it grows with the length while
// N_l and N_r still drift on longer times (the slow left/right modes), so the length of the
// paper's series (2e6) is part of its f(w).
struct WindowedSizeFluctuation {
  std::size_t window = 0, windows = 0;  // samples per window; windows in the series
  double mean = 0.0;  // mean over the windows of mean_std [particles]
  double sd = 0.0;    // standard deviation of mean_std over the windows (1/(n-1); 0 for one) [particles]
};
// Throws std::invalid_argument as sizeFluctuation does, and for a window of fewer than 2
// samples or longer than the series.
WindowedSizeFluctuation windowedSizeFluctuation(std::span<const double> n_left, std::span<const double> n_right,
                                                std::size_t window);

// The paper's time scales (§5.1, eq. Tseq).
struct AvalancheTimeScales {
  double T_s = 0.0;               // T f(w), time to load an avalanche [sqrt(d/g)]
  double T_star = 0.0;            // T_a / f(w), the rescaling of T in Fig. aTaTs [sqrt(d/g)]
  double ratio = 0.0;             // T_s / T_a = T / T* [1]
};
// feed_interval T, lifetime T_a [sqrt(d/g)], size f(w) [particles]; all must be positive and
// finite (std::invalid_argument otherwise).
AvalancheTimeScales avalancheTimeScales(double feed_interval, double lifetime, double size_fluctuation);

}  // namespace sandpile
