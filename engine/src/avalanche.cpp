// Avalanche statistics (avalanche.h): K, K', modes, T_a, f(w) and the derived time scales.
#include "sandpile/avalanche.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sandpile/number_text.h"

namespace sandpile {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string str(double v) { return numberText(v); }

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(what); }

void requirePositive(const char* name, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) invalid(std::string(name) + " = " + str(v) + " must be positive and finite");
}

void requireFinite(const char* name, std::span<const double> x) {
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i])) invalid(std::string(name) + "[" + std::to_string(i) + "] = " + str(x[i]) + " is not finite");
}

void requireSameLength(const char* a, std::size_t na, const char* b, std::size_t nb) {
  if (na != nb)
    invalid(std::string(a) + " has " + std::to_string(na) + " samples but " + b + " has " + std::to_string(nb));
}

// A run of samples [begin, end).
struct Run {
  std::size_t begin, end;
};

// Runs where a value is active: it becomes active above `enter` and stays active while it is
// above `stay` (stay <= enter; stay == enter is a plain threshold).
template <class Value>
std::vector<Run> thresholdRuns(std::size_t n, Value value, double enter, double stay) {
  std::vector<Run> runs;
  bool active = false;
  std::size_t begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = value(i);
    if (!active && v > enter) {
      active = true;
      begin = i;
    } else if (active && !(v > stay)) {
      active = false;
      runs.push_back({begin, i});
    }
  }
  if (active) runs.push_back({begin, n});
  return runs;
}

// Joins runs whose gap (in time) is shorter than merge_gap; the gap becomes part of the run.
std::vector<Run> mergeRuns(const std::vector<Run>& runs, double dt_s, double merge_gap) {
  std::vector<Run> out;
  for (const Run& r : runs) {
    if (!out.empty() && static_cast<double>(r.begin - out.back().end) * dt_s < merge_gap)
      out.back().end = r.end;
    else
      out.push_back(r);
  }
  return out;
}

// Averages the runs that no series end cuts.
void summarise(const std::vector<Run>& runs, std::size_t n, double dt_s, AvalancheLifetime& out) {
  for (const Run& r : runs) {
    if (r.begin == 0 || r.end == n) {
      ++out.censored;
      continue;
    }
    out.durations.push_back(static_cast<double>(r.end - r.begin) * dt_s);
  }
  summariseDurations(out);
}

}  // namespace

void summariseDurations(AvalancheLifetime& out) {
  out.count = static_cast<int>(out.durations.size());
  out.value = kNaN;
  out.std_error = kNaN;
  if (out.count == 0) return;
  double m = 0.0;
  for (double d : out.durations) m += d;
  m /= out.count;
  out.value = m;
  if (out.count < 2) return;
  double ss = 0.0;
  for (double d : out.durations) ss += (d - m) * (d - m);
  out.std_error = std::sqrt(ss / (out.count - 1) / out.count);
}

namespace {

AvalancheLifetime lifetime(std::span<const double> k_l, std::span<const double> k_r, double dt_s,
                           const AvalancheConfig& config, bool deflicker) {
  requireSameLength("k_l", k_l.size(), "k_r", k_r.size());
  requirePositive("dt_s", dt_s);
  requirePositive("k_a", config.k_a);
  requireFinite("k_l", k_l);
  requireFinite("k_r", k_r);
  double stay = config.k_a, gap = 0.0;
  if (deflicker) {
    if (!(config.hysteresis_factor > 0.0 && config.hysteresis_factor <= 1.0))
      invalid("hysteresis_factor = " + str(config.hysteresis_factor) + " must be in (0, 1]");
    if (!(config.merge_gap >= 0.0) || !std::isfinite(config.merge_gap))
      invalid("merge_gap = " + str(config.merge_gap) + " must be non-negative and finite");
    stay = config.hysteresis_factor * config.k_a;
    gap = config.merge_gap;
  }
  const std::size_t n = k_l.size();
  std::vector<Run> runs;
  if (config.sides == LifetimeSides::EitherSide) {
    runs = mergeRuns(thresholdRuns(n, [&](std::size_t i) { return std::max(k_l[i], k_r[i]); }, config.k_a, stay),
                     dt_s, gap);
  } else {
    runs = mergeRuns(thresholdRuns(n, [&](std::size_t i) { return k_l[i]; }, config.k_a, stay), dt_s, gap);
    const auto right = mergeRuns(thresholdRuns(n, [&](std::size_t i) { return k_r[i]; }, config.k_a, stay), dt_s, gap);
    runs.insert(runs.end(), right.begin(), right.end());
    std::stable_sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.begin < b.begin; });
  }

  AvalancheLifetime out;
  out.k_a = config.k_a;
  out.k_a_low = stay;
  out.merge_gap = gap;
  const std::string signal =
      config.sides == LifetimeSides::EitherSide ? "max(k_l, k_r)" : "k_l and of k_r separately (pooled)";
  std::ostringstream def;
  if (!deflicker) {
    def << "paper: runs of " << signal << " > k_a = " << config.k_a;
  } else {
    def << "de-flickered: runs of " << signal << " starting above k_a = " << config.k_a
        << ", ending at the first sample not above k_a_low = " << stay << ", merged across gaps < merge_gap = "
        << gap;
  }
  def << "; duration = samples x dt; runs cut by the series ends excluded";
  out.definition = def.str();
  summarise(runs, n, dt_s, out);
  return out;
}

double stdPopulation(std::span<const double> x, double& mean) {
  mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(x.size()));
}

}  // namespace

std::vector<std::int8_t> modeSignK(std::span<const double> k_l, std::span<const double> k_r, double k_eq) {
  requireSameLength("k_l", k_l.size(), "k_r", k_r.size());
  if (!(k_eq >= 0.0) || !std::isfinite(k_eq)) invalid("k_eq = " + str(k_eq) + " must be non-negative and finite");
  std::vector<std::int8_t> K(k_l.size());
  for (std::size_t i = 0; i < K.size(); ++i) K[i] = k_r[i] - k_l[i] > k_eq ? 1 : -1;
  return K;
}

std::vector<std::int8_t> modeSignKPrime(std::span<const double> k_l, std::span<const double> k_r, double k_eq) {
  requireSameLength("k_l", k_l.size(), "k_r", k_r.size());
  if (!(k_eq >= 0.0) || !std::isfinite(k_eq)) invalid("k_eq = " + str(k_eq) + " must be non-negative and finite");
  requireFinite("k_l", k_l);
  requireFinite("k_r", k_r);
  std::vector<std::int8_t> K(k_l.size());
  for (std::size_t i = 0; i < K.size(); ++i) {
    const double d = k_r[i] - k_l[i];
    K[i] = d > k_eq ? 1 : (-d > k_eq ? -1 : 0);
  }
  return K;
}

std::vector<double> asSeries(std::span<const std::int8_t> indicator) {
  return std::vector<double>(indicator.begin(), indicator.end());
}

ModeStats classifyModes(std::span<const std::int8_t> k_prime, double dt_s, const AvalancheConfig& config) {
  requirePositive("dt_s", dt_s);
  requirePositive("mode_window", config.mode_window);
  if (!(config.gamma >= 0.5 && config.gamma < 1.0)) invalid("gamma = " + str(config.gamma) + " must be in [0.5, 1)");
  for (std::size_t i = 0; i < k_prime.size(); ++i)
    if (k_prime[i] < -1 || k_prime[i] > 1)
      invalid("k_prime[" + std::to_string(i) + "] = " + std::to_string(k_prime[i]) + " is not -1, 0 or 1");
  const double half = std::round(config.mode_window / (2.0 * dt_s));
  if (half > 1e15) invalid("mode_window = " + str(config.mode_window) + " is too many samples");

  const std::size_t n = k_prime.size();
  const std::size_t h = static_cast<std::size_t>(half);
  ModeStats out;
  out.window_samples = 2 * h + 1;
  out.mode_window = config.mode_window;
  out.gamma = config.gamma;
  out.mode.resize(n);

  // Running counts of K' = 1 and K' = -1 over samples lo .. hi (inclusive).
  std::size_t plus = 0, minus = 0;
  auto enter = [&](std::size_t j) {
    plus += k_prime[j] == 1;
    minus += k_prime[j] == -1;
  };
  auto leave = [&](std::size_t j) {
    plus -= k_prime[j] == 1;
    minus -= k_prime[j] == -1;
  };
  for (std::size_t j = 0; j < n && j <= h; ++j) enter(j);
  std::size_t right = 0, left = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) {
      if (i + h < n) enter(i + h);
      if (i >= h + 1) leave(i - h - 1);
    }
    const std::size_t lo = i >= h ? i - h : 0;
    const std::size_t hi = std::min(n - 1, i + h);
    const double threshold = config.gamma * static_cast<double>(hi - lo + 1);
    std::int8_t m = 0;
    if (static_cast<double>(plus) > threshold) m = 1;
    else if (static_cast<double>(minus) > threshold) m = -1;
    out.mode[i] = m;
    right += m == 1;
    left += m == -1;
  }
  if (n > 0) {
    out.fraction_right = static_cast<double>(right) / static_cast<double>(n);
    out.fraction_left = static_cast<double>(left) / static_cast<double>(n);
    out.fraction_competitive = static_cast<double>(n - right - left) / static_cast<double>(n);
  }

  // Run lengths per mode; runs touching a series end are censored.
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && out.mode[j] == out.mode[i]) ++j;
    ModeDurations& d = out.mode[i] == 1 ? out.right : (out.mode[i] == -1 ? out.left : out.competitive);
    if (i == 0 || j == n) ++d.censored;
    else d.durations.push_back(static_cast<double>(j - i) * dt_s);
    i = j;
  }
  for (ModeDurations* d : {&out.left, &out.right, &out.competitive}) {
    d->count = static_cast<int>(d->durations.size());
    d->mean = kNaN;
    if (d->count > 0) {
      double s = 0.0;
      for (double v : d->durations) s += v;
      d->mean = s / d->count;
    }
  }
  return out;
}

AvalancheLifetime avalancheLifetime(std::span<const double> k_l, std::span<const double> k_r, double dt_s,
                                    const AvalancheConfig& config) {
  return lifetime(k_l, k_r, dt_s, config, false);
}

AvalancheLifetime avalancheLifetimeDeflickered(std::span<const double> k_l, std::span<const double> k_r,
                                               double dt_s, const AvalancheConfig& config) {
  return lifetime(k_l, k_r, dt_s, config, true);
}

SizeFluctuation sizeFluctuation(std::span<const double> n_left, std::span<const double> n_right) {
  requireSameLength("N_l", n_left.size(), "N_r", n_right.size());
  if (n_left.size() < 2) invalid("N_l has " + std::to_string(n_left.size()) + " samples; need at least 2");
  requireFinite("N_l", n_left);
  requireFinite("N_r", n_right);
  SizeFluctuation out;
  out.samples = n_left.size();
  out.std_left = stdPopulation(n_left, out.mean_left);
  out.std_right = stdPopulation(n_right, out.mean_right);
  out.mean_std = 0.5 * (out.std_left + out.std_right);
  return out;
}

WindowedSizeFluctuation windowedSizeFluctuation(std::span<const double> n_left, std::span<const double> n_right,
                                                std::size_t window) {
  requireSameLength("N_l", n_left.size(), "N_r", n_right.size());
  if (window < 2 || window > n_left.size())
    invalid("window of " + std::to_string(window) + " samples; need 2 to the series' " +
            std::to_string(n_left.size()));
  WindowedSizeFluctuation out;
  out.window = window;
  out.windows = n_left.size() / window;
  std::vector<double> f(out.windows);
  for (std::size_t k = 0; k < out.windows; ++k)
    f[k] = sizeFluctuation(n_left.subspan(k * window, window), n_right.subspan(k * window, window)).mean_std;
  const double population = stdPopulation(f, out.mean);
  const double n = static_cast<double>(out.windows);
  out.sd = out.windows > 1 ? population * std::sqrt(n / (n - 1.0)) : 0.0;
  return out;
}

const char* toString(ModeMemoryStatus s) {
  switch (s) {
    case ModeMemoryStatus::Counted: return "counted";
    case ModeMemoryStatus::Censored: return "censored";
    case ModeMemoryStatus::Incomplete: return "incomplete";
    case ModeMemoryStatus::Unfinished: return "unfinished";
  }
  return "invalid";
}

Proportion proportion(std::size_t count, std::size_t total) {
  Proportion p;
  p.count = count;
  p.total = total;
  p.fraction = p.std_error = kNaN;
  if (total == 0) return p;
  const double n = static_cast<double>(total);
  p.fraction = static_cast<double>(count) / n;
  p.std_error = std::sqrt(p.fraction * (1.0 - p.fraction) / n);
  return p;
}

ModeMemoryTables tabulateModeMemory(std::span<const ModeMemoryCycle> cycles, bool centred) {
  std::size_t lr = 0, same = 0, lrC = 0, contrary = 0, c = 0, cC = 0, cLR = 0;
  for (const ModeMemoryCycle& k : cycles) {
    if (centred ? !(k.before_centred_known && k.after_centred_known &&
                    (k.status == ModeMemoryStatus::Counted || k.status == ModeMemoryStatus::Incomplete))
                : k.status != ModeMemoryStatus::Counted)
      continue;
    const std::int8_t before = centred ? k.before_centred : k.before, after = centred ? k.after_centred : k.after;
    if (before != 0) {
      ++lr;
      same += after == before;
      lrC += after == 0;
      contrary += after == -before;
    } else {
      ++c;
      cC += after == 0;
      cLR += after != 0;
    }
  }
  ModeMemoryTables t;
  t.lr_same = proportion(same, lr);
  t.lr_competitive = proportion(lrC, lr);
  t.lr_contrary = proportion(contrary, lr);
  t.c_competitive = proportion(cC, c);
  t.c_lr = proportion(cLR, c);
  return t;
}

ModeMemory modeMemory(std::span<const double> feeding, std::span<const double> t,
                      std::span<const std::int8_t> k_prime, std::span<const double> k_l,
                      std::span<const double> k_r, double dt_s, const AvalancheConfig& config,
                      double k_star) {
  const std::size_t n = feeding.size();
  requireSameLength("feeding", n, "t", t.size());
  requireSameLength("feeding", n, "k_prime", k_prime.size());
  requireSameLength("feeding", n, "k_l", k_l.size());
  requireSameLength("feeding", n, "k_r", k_r.size());
  ModeMemory out;
  out.mode_window = config.mode_window;
  out.gamma = config.gamma;
  out.k_star = k_star;
  // The series' modes, classified once (its checks of dt_s, mode_window and gamma are its own):
  // at a sample whose window lies inside the series, the mode is that of exactly those 2h + 1
  // samples, which is all a cycle's window needs.
  const ModeStats all = classifyModes(k_prime, dt_s, config);
  out.window_samples = all.window_samples;
  const std::size_t w = out.window_samples, h = w / 2;
  auto fed = [&](std::size_t i) { return feeding[i] >= 0.5; };
  // The mode at the centre of the window [begin, begin + w), when it is whole and fed.
  auto windowMode = [&](std::size_t begin, bool& known, std::int8_t& mode) {
    known = false;
    if (begin + w > n) return;
    for (std::size_t j = begin; j < begin + w; ++j)
      if (!fed(j)) return;
    mode = all.mode[begin + h];
    known = true;
  };
  for (std::size_t i = 1; i < n; ++i) {
    if (!(fed(i - 1) && !fed(i))) continue;
    ModeMemoryCycle c;
    c.stop_time = t[i];
    if (i >= w) windowMode(i - w, c.before_known, c.before);
    // The centred window of sample j is inside the series when h <= j < n - h.
    auto centredMode = [&](std::size_t j, bool& known, std::int8_t& mode) {
      known = j >= h && j + h < n;
      if (known) mode = all.mode[j];
    };
    centredMode(i, c.before_centred_known, c.before_centred);
    std::size_t r = i;
    while (r < n && !fed(r)) ++r;
    if (r == n) {
      c.restart_time = kNaN;
      c.status = ModeMemoryStatus::Unfinished;
    } else {
      c.restart_time = t[r];
      windowMode(r, c.after_known, c.after);
      centredMode(r, c.after_centred_known, c.after_centred);
      if (!(k_l[r] <= k_star && k_r[r] <= k_star)) c.status = ModeMemoryStatus::Censored;
      else if (!c.before_known || !c.after_known) c.status = ModeMemoryStatus::Incomplete;
    }
    out.cycles.push_back(c);
    i = r;
  }
  out.tables = tabulateModeMemory(out.cycles);
  out.tables_centred = tabulateModeMemory(out.cycles, true);
  return out;
}

AvalancheTimeScales avalancheTimeScales(double feed_interval, double lifetime, double size_fluctuation) {
  requirePositive("feed_interval", feed_interval);
  requirePositive("lifetime", lifetime);
  requirePositive("size_fluctuation", size_fluctuation);
  AvalancheTimeScales out;
  out.T_s = feed_interval * size_fluctuation;
  out.T_star = lifetime / size_fluctuation;
  out.ratio = out.T_s / lifetime;
  return out;
}

}  // namespace sandpile
