// results.json keys and CSV files of the analysis (analysis_output.h).
#include "analysis_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>

namespace sandpile {
namespace {

using json = nlohmann::json;

json number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

template <class T, class ToJson>
json optionalJson(const std::optional<T>& value, ToJson toJson) {
  return value ? toJson(*value) : json(nullptr);
}

json fitJson(const PowerLawFit& fit) {
  return {{"value", number(fit.value)},
          {"stderr", number(fit.std_error)},
          {"stderr_method", fit.stderr_method},
          {"regression_stderr", number(fit.regression_std_error)},
          {"segments_fitted", fit.segments_fitted},
          {"fit_range", json::array({number(fit.f_lo), number(fit.f_hi)})},
          {"segments", fit.segments},
          {"segment_length", number(fit.segment_length)},
          {"points", fit.points},
          {"intercept", number(fit.intercept)},
          {"binning", fit.binning}};
}

json lifetimeJson(const AvalancheLifetime& lifetime) {
  return {{"value", number(lifetime.value)},
          {"stderr", number(lifetime.std_error)},
          {"count", lifetime.count},
          {"censored", lifetime.censored},
          {"definition", lifetime.definition},
          {"k_a", number(lifetime.k_a)}};
}

json durationsJson(const ModeDurations& d) {
  return {{"mean", number(d.mean)}, {"count", d.count}, {"censored", d.censored}};
}

json modesJson(const ModeStats& m, double feedInterval, double k_eq) {
  return {{"left", number(m.fraction_left)},
          {"right", number(m.fraction_right)},
          {"competitive", number(m.fraction_competitive)},
          {"durations",
           {{"left", durationsJson(m.left)},
            {"right", durationsJson(m.right)},
            {"competitive", durationsJson(m.competitive)}}},
          {"window", number(m.mode_window)},
          {"window_T", number(m.mode_window / feedInterval)},
          {"window_samples", m.window_samples},
          {"gamma", number(m.gamma)},
          {"k_eq", number(k_eq)}};
}

json sizeJson(const SizeFluctuation& s) {
  return {{"left", number(s.std_left)},   {"right", number(s.std_right)},
          {"mean", number(s.mean_std)},   {"mean_N_l", number(s.mean_left)},
          {"mean_N_r", number(s.mean_right)}, {"samples", s.samples}};
}

// "%.17g", or nothing for a non-finite value.
std::string cell(double value) {
  if (!std::isfinite(value)) return "";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

// One spectrum's three CSV columns at index k, or three empty cells.
std::string spectrumCells(const Spectrum* s, const PowerLawFit* fit, std::size_t k) {
  if (s == nullptr) return ",,";
  const double fitted = fit ? fit->fit_S[k] : NAN;
  return cell(s->S[k]) + "," + cell(s->S_stderr[k]) + "," + cell(fitted);
}

json proportionJson(const Proportion& p) {
  return {{"count", p.count}, {"fraction", number(p.fraction)}, {"stderr", number(p.std_error)}};
}

json modeName(bool known, std::int8_t mode) {
  if (!known) return nullptr;
  return mode == 1 ? "R" : (mode == -1 ? "L" : "C");
}

// A JSON number as a CSV cell (null: empty).
std::string jsonCell(const json& v) { return v.is_number() ? cell(v.get<double>()) : ""; }

}  // namespace

json modeMemoryJson(const JobAnalysis& a) {
  if (!a.mode_memory) return nullptr;
  const ModeMemory& m = *a.mode_memory;
  const ModeMemoryTables& t = m.tables;
  std::size_t status[4] = {0, 0, 0, 0};
  json cycles = json::array();
  for (const ModeMemoryCycle& c : m.cycles) {
    ++status[static_cast<std::size_t>(c.status)];
    cycles.push_back({{"stop_time", number(c.stop_time)},
                      {"restart_time", number(c.restart_time)},
                      {"pause", number(c.restart_time - c.stop_time)},
                      {"mode_before", modeName(c.before_known, c.before)},
                      {"mode_after", modeName(c.after_known, c.after)},
                      {"mode_before_centred", modeName(c.before_centred_known, c.before_centred)},
                      {"mode_after_centred", modeName(c.after_centred_known, c.after_centred)},
                      {"status", toString(c.status)}});
  }
  auto beforeLR = [](const ModeMemoryTables& t) -> json {
    return {{"total", t.lr_same.total},
            {"same", proportionJson(t.lr_same)},
            {"C", proportionJson(t.lr_competitive)},
            {"contrary", proportionJson(t.lr_contrary)}};
  };
  auto beforeC = [](const ModeMemoryTables& t) -> json {
    return {{"total", t.c_competitive.total}, {"C", proportionJson(t.c_competitive)}, {"L_or_R", proportionJson(t.c_lr)}};
  };
  return {
      {"definition",
       "scene.feed.pauses: mode before = the mode (analysis.avalanche: K' with k_eq, window, gamma) at the "
       "centre of the window_samples samples just before the stop sample (the first paused one); mode after = "
       "the mode at the centre of the window_samples samples from the restart sample (the first fed one after "
       "the pause) on; a cycle is counted when both windows are whole and fed and k_l, k_r <= k_star at the "
       "restart sample; fraction = count / total, stderr = sqrt(fraction (1 - fraction) / total)"},
      {"k_star", number(m.k_star)},
      {"window", number(m.mode_window)},
      {"window_T", number(m.mode_window / a.feed_interval)},
      {"window_samples", m.window_samples},
      {"gamma", number(m.gamma)},
      {"cycles_planned", a.mode_memory_cycles_planned},
      {"cycles_seen", m.cycles.size()},
      {"counted", status[static_cast<std::size_t>(ModeMemoryStatus::Counted)]},
      {"censored", status[static_cast<std::size_t>(ModeMemoryStatus::Censored)]},
      {"incomplete", status[static_cast<std::size_t>(ModeMemoryStatus::Incomplete)]},
      {"unfinished", status[static_cast<std::size_t>(ModeMemoryStatus::Unfinished)]},
      {"before_LR", beforeLR(t)},
      {"before_C", beforeC(t)},
      {"centred",
       {{"definition",
         "the other reading of 'the mode before the stop and after the restart': the mode (the same classification) "
         "at the stop sample and at the restart sample themselves, each window of window_samples centred there (the "
         "paper's mode at time t, its window [t - window/2, t + window/2]), so that half of it lies in the pause; a "
         "cycle counts when its pause ended at k_star and both windows lie inside the series"},
        {"before_LR", beforeLR(m.tables_centred)},
        {"before_C", beforeC(m.tables_centred)}}},
      {"cycles", cycles},
  };
}

std::string modeMemoryTablesCsv(const json& m) {
  std::string out =
      "# mode memory (paper section 4.3): the mode after the restart against the mode before the stop; "
      "fraction = count / total [1], stderr = sqrt(fraction (1 - fraction) / total) [1]\n"
      "table,before,after,count,total,fraction,stderr\n";
  auto row = [&](const char* table, const char* before, const char* after, const json& group, const char* key) {
    const json& p = group.at(key);
    out += std::string(table) + "," + before + "," + after + "," + std::to_string(p.at("count").get<std::uint64_t>()) +
           "," + std::to_string(group.at("total").get<std::uint64_t>()) + "," + jsonCell(p.at("fraction")) + "," +
           jsonCell(p.at("stderr")) + "\n";
  };
  auto tables = [&](const json& group, const char* sm1, const char* sm2) {
    const json& lr = group.at("before_LR");
    const json& c = group.at("before_C");
    row(sm1, "L or R", "same", lr, "same");
    row(sm1, "L or R", "C", lr, "C");
    row(sm1, "L or R", "contrary", lr, "contrary");
    row(sm2, "C", "C", c, "C");
    row(sm2, "C", "L or R", c, "L_or_R");
  };
  tables(m, "SM1", "SM2");
  // Stored before the centred reading was added: its results have none.
  if (m.contains("centred")) tables(m.at("centred"), "SM1 centred", "SM2 centred");
  return out;
}

std::string modeMemoryCyclesCsv(const json& m) {
  std::string out =
      "# units: cycle=1 stop_time=sqrt(d/g) restart_time=sqrt(d/g) pause=sqrt(d/g) mode_before=- mode_after=- "
      "status=- mode_before_centred=- mode_after_centred=-\n"
      "cycle,stop_time,restart_time,pause,mode_before,mode_after,status,mode_before_centred,mode_after_centred\n";
  std::size_t k = 0;
  for (const json& c : m.at("cycles")) {
    auto mode = [&](const char* key) {
      const json v = c.value(key, json());
      return v.is_string() ? v.get<std::string>() : std::string();
    };
    out += std::to_string(k++) + "," + jsonCell(c.at("stop_time")) + "," + jsonCell(c.at("restart_time")) + "," +
           jsonCell(c.at("pause")) + "," + mode("mode_before") + "," + mode("mode_after") + "," +
           c.at("status").get<std::string>() + "," + mode("mode_before_centred") + "," + mode("mode_after_centred") +
           "\n";
  }
  return out;
}

json analysisResults(const JobAnalysis& a) {
  json alpha = optionalJson(a.alpha, fitJson);
  if (a.alpha) alpha["leading_nan_dropped"] = a.x_top_leading_nan;
  json deflickered = optionalJson(a.T_a_deflickered, lifetimeJson);
  if (a.T_a_deflickered) {
    deflickered["k_a_low"] = number(a.T_a_deflickered->k_a_low);
    deflickered["merge_gap"] = number(a.T_a_deflickered->merge_gap);
    deflickered["hysteresis_factor"] = number(a.avalanche.hysteresis_factor);
  }
  const auto& ts = a.time_scales;
  json alphaPhi = optionalJson(a.alpha_phi, fitJson);
  if (a.alpha_phi) alphaPhi["leading_nan_dropped"] = a.phi_leading_nan;
  return {
      {"alpha", alpha},
      {"alpha_phi", alphaPhi},
      {"alpha_theta", optionalJson(a.alpha_theta, fitJson)},
      {"alpha_K", optionalJson(a.alpha_K, fitJson)},
      {"T_a", optionalJson(a.T_a, lifetimeJson)},
      {"T_a_deflickered", deflickered},
      {"f_w", optionalJson(a.f_w, sizeJson)},
      {"T_s", ts ? number(ts->T_s) : json(nullptr)},
      {"T_star", ts ? number(ts->T_star) : json(nullptr)},
      {"Ts_over_Ta", ts ? number(ts->ratio) : json(nullptr)},
      {"time_scales_definition",
       "T_s = T f(w), T_star = T_a / f(w), Ts_over_Ta = T_s / T_a, with T = scene.feed.interval, "
       "f(w) = f_w.mean and T_a the paper's definition (key T_a)"},
      {"modes", optionalJson(a.modes, [&](const ModeStats& m) {
         return modesJson(m, a.feed_interval, a.avalanche.k_eq);
       })},
      {"mode_memory", modeMemoryJson(a)},
      {"analysis_messages", a.messages},
  };
}

void writeSpectrumCsv(const JobAnalysis& a, const std::filesystem::path& path) {
  std::ofstream out(path);
  writeSpectrumCsv(a, out);
}

bool hasSpectrum(const JobAnalysis& a) {
  return a.x_top_spectrum || a.K_spectrum || a.phi_spectrum || a.theta_spectrum;
}

json spectrumJson(const JobAnalysis& a) {
  auto one = [](const std::optional<Spectrum>& s, const std::optional<PowerLawFit>& fit) {
    if (!s) return json(nullptr);
    json S = json::array(), se = json::array(), sf = json::array(), f = json::array();
    for (std::size_t k = 0; k < s->f.size(); ++k) {
      f.push_back(number(s->f[k]));
      S.push_back(number(s->S[k]));
      se.push_back(number(s->S_stderr[k]));
      sf.push_back(fit && k < fit->fit_S.size() ? number(fit->fit_S[k]) : json(nullptr));
    }
    return json{{"f", f}, {"S", S}, {"S_stderr", se}, {"S_fit", sf}};
  };
  if (a.phi_spectrum || a.theta_spectrum)  // 3D
    return {{"phi", one(a.phi_spectrum, a.alpha_phi)},
            {"theta", one(a.theta_spectrum, a.alpha_theta)},
            {"units", {{"f", "1/sqrt(d/g)"}, {"phi", "rad^2 sqrt(d/g)"}, {"theta", "rad^2 sqrt(d/g)"}}}};
  if (!a.x_top_spectrum && !a.K_spectrum) return nullptr;
  return {{"x_top", one(a.x_top_spectrum, a.alpha)}, {"K", one(a.K_spectrum, a.alpha_K)},
          {"units", {{"f", "1/sqrt(d/g)"}, {"x_top", "d^2 sqrt(d/g)"}, {"K", "sqrt(d/g)"}}}};
}

void writeSpectrumCsv(const JobAnalysis& a, std::ostream& out) {
  // 2D: x_top and K; 3D: the top's azimuth phi and the avalanche direction theta.
  const bool sphere = a.phi_spectrum || a.theta_spectrum;
  const auto& first = sphere ? a.phi_spectrum : a.x_top_spectrum;
  const auto& second = sphere ? a.theta_spectrum : a.K_spectrum;
  const auto& firstFit = sphere ? a.alpha_phi : a.alpha;
  const auto& secondFit = sphere ? a.alpha_theta : a.alpha_K;
  const Spectrum* x = first ? &*first : nullptr;
  const Spectrum* K = second ? &*second : nullptr;
  const PowerLawFit* xFit = firstFit ? &*firstFit : nullptr;
  const PowerLawFit* KFit = secondFit ? &*secondFit : nullptr;
  if (sphere) {
    out << "# units: f=1/sqrt(d/g) S_phi=rad^2 sqrt(d/g) S_phi_stderr=rad^2 sqrt(d/g) "
           "S_phi_fit=rad^2 sqrt(d/g) S_theta=rad^2 sqrt(d/g) S_theta_stderr=rad^2 sqrt(d/g) "
           "S_theta_fit=rad^2 sqrt(d/g)\n";
    out << "f,S_phi,S_phi_stderr,S_phi_fit,S_theta,S_theta_stderr,S_theta_fit\n";
  } else {
    out << "# units: f=1/sqrt(d/g) S_x_top=d^2 sqrt(d/g) S_x_top_stderr=d^2 sqrt(d/g) "
           "S_x_top_fit=d^2 sqrt(d/g) S_K=sqrt(d/g) S_K_stderr=sqrt(d/g) S_K_fit=sqrt(d/g)\n";
    out << "f,S_x_top,S_x_top_stderr,S_x_top_fit,S_K,S_K_stderr,S_K_fit\n";
  }
  // Merge the two frequency lists (identical when the segment lengths are); frequencies
  // within a relative 1e-9 are the same row.
  const std::size_t nx = x ? x->f.size() : 0, nK = K ? K->f.size() : 0;
  std::size_t i = 0, j = 0;
  while (i < nx || j < nK) {
    const double fx = i < nx ? x->f[i] : INFINITY, fK = j < nK ? K->f[j] : INFINITY;
    const bool same = std::abs(fx - fK) <= 1e-9 * std::max(fx, fK);
    const bool takeX = i < nx && (same || fx < fK), takeK = j < nK && (same || fK < fx);
    out << cell(takeX ? fx : fK) << ',' << (takeX ? spectrumCells(x, xFit, i) : ",,") << ','
        << (takeK ? spectrumCells(K, KFit, j) : ",,") << '\n';
    i += takeX;
    j += takeK;
  }
}

void writeModesCsv(const JobAnalysis& a, const std::filesystem::path& path) {
  std::ofstream out(path);
  out << "# units: t=sqrt(d/g) K=1 K_prime=1 mode=1\n";
  out << "t,K,K_prime,mode\n";
  const std::vector<std::int8_t>& mode = a.modes->mode;
  for (std::size_t i = 0; i < mode.size(); ++i) {
    const std::string K = i < a.K.size() ? std::to_string(a.K[i]) : "";
    out << cell(a.t[i]) << ',' << K << ',' << int{a.K_prime[i]} << ',' << int{mode[i]} << '\n';
  }
}

std::vector<std::string> writeAnalysisFiles(const JobAnalysis& a, const std::filesystem::path& dir) {
  std::vector<std::string> written;
  if (hasSpectrum(a)) {
    writeSpectrumCsv(a, dir / "spectrum.csv");
    written.push_back("spectrum.csv");
  }
  if (a.modes) {
    writeModesCsv(a, dir / "modes.csv");
    written.push_back("modes.csv");
  }
  if (a.mode_memory) {
    const json m = modeMemoryJson(a);
    std::ofstream(dir / "mode-memory.csv") << modeMemoryTablesCsv(m);
    std::ofstream(dir / "mode-memory-cycles.csv") << modeMemoryCyclesCsv(m);
    written.push_back("mode-memory.csv");
    written.push_back("mode-memory-cycles.csv");
  }
  return written;
}

}  // namespace sandpile
