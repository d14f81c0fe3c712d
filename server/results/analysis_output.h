// The analysis' share of a job's output (docs/analysis.md): its keys of results.json and the
// files spectrum.csv and modes.csv. Non-finite numbers are written as JSON null and as empty
// CSV cells.
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sandpile/analysis.h"

namespace sandpile {

// alpha, alpha_K, T_a, T_a_deflickered, f_w, T_s, T_star, Ts_over_Ta, time_scales_definition,
// modes, analysis_messages. A part that was not computed is null (analysis_messages says why).
nlohmann::json analysisResults(const JobAnalysis& analysis);

// Writes dir/spectrum.csv (when a spectrum was computed) and dir/modes.csv (when the modes
// were); returns the names of the files written.
std::vector<std::string> writeAnalysisFiles(const JobAnalysis& analysis,
                                            const std::filesystem::path& dir);

// f,S_x_top,S_x_top_stderr,S_x_top_fit,S_K,S_K_stderr,S_K_fit (3D: S_phi..., S_theta...)
// under a '# units:' line; one row per frequency of either spectrum (the two share their
// frequencies when they share the segment length); a fit column is empty outside its fit
// range.
void writeSpectrumCsv(const JobAnalysis& analysis, const std::filesystem::path& path);
void writeSpectrumCsv(const JobAnalysis& analysis, std::ostream& out);
// Whether the analysis computed any spectrum (2D: x_top, K; 3D: phi, theta), i.e. whether
// spectrum.csv and spectrum.json exist.
bool hasSpectrum(const JobAnalysis& a);
// The same spectra as JSON: {"f": [...], "x_top": {"S", "S_stderr", "S_fit"}, "K": {...}}
// (3D: "phi", "theta"; null where a spectrum was not computed); null when none was.
nlohmann::json spectrumJson(const JobAnalysis& analysis);
// The mode-memory experiment (scene.feed.pauses; docs/analysis.md "Mode memory"): results.json's
// key mode_memory, null without pauses. {"definition", "k_star", "window", "window_T",
// "window_samples", "gamma", "cycles_planned", "cycles_seen", "counted", "censored",
// "incomplete", "unfinished", "before_LR": {"total", "same", "C", "contrary"},
// "before_C": {"total", "C", "L_or_R"} (each {"count", "fraction", "stderr"}), "cycles": [{"stop_time",
// "restart_time", "pause", "mode_before", "mode_after", "status"}]} (modes "L", "R", "C" or null).
nlohmann::json modeMemoryJson(const JobAnalysis& analysis);
// Its two CSVs, from that key (so that the server serves them from the stored results.json):
// the tables, "table,before,after,count,total,fraction,stderr" (SM1 L or R: same, C, contrary;
// SM2 C: C, L or R), and the cycles, "cycle,stop_time,restart_time,pause,mode_before,mode_after,
// status", each under a '#' line that says what the numbers are.
std::string modeMemoryTablesCsv(const nlohmann::json& mode_memory);
std::string modeMemoryCyclesCsv(const nlohmann::json& mode_memory);
// t,K,K_prime,mode under a '# units:' line; mode 1 right, -1 left, 0 competitive.
void writeModesCsv(const JobAnalysis& analysis, const std::filesystem::path& path);

}  // namespace sandpile
