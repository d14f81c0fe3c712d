// results.json of a job, shared by sandpile-run and the server: the contact calibration, the
// run's counts and timings, a state hash, and the analysis (analysis_output.h).
#pragma once

#include <cstdint>
#include <istream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sandpile/analysis.h"
#include "sandpile/calibration.h"
#include "sandpile/simulation.h"

namespace sandpile {

struct RunTimings {
  double wall_seconds = 0;         // calibration + pile + run + analysis [s]
  double run_seconds = 0;          // the step loop (this process, since start or resume) [s]
  double calibration_seconds = 0;  // [s]
  double analysis_seconds = 0;     // [s]
  double pile_seconds = 0;         // loading or building the initial pile [s]
  bool pile_built = false;         // built now, not taken from the cache
  std::size_t pile_particles = 0;  // mobile particles of the initial pile
  std::uint64_t particle_steps = 0;  // particle-steps of the step loop timed by run_seconds
  bool resumed = false;            // continued from a checkpoint
};

nlohmann::json toJson(const ContactCalibration& calibration);
// 64-bit hashes as hex text: JSON numbers above 2^53 do not survive most readers.
std::string hexHash(std::uint64_t v);
// The series CSV of sandpile-run and of the server: a '# units:' line and a header row, then
// rows of values printed with %.17g (exact round trip).
std::string seriesCsvHeader(const std::vector<std::string>& names,
                            const std::vector<std::string>& units);
void appendCsvNumber(std::string& out, double value);
// Reads that CSV back, names, units and values bit for bit (sandpile-sweep import). Throws
// std::runtime_error naming the line for a malformed file.
Series readSeriesCsv(std::istream& in);

nlohmann::json jobResults(const Simulation& sim, const ContactCalibration& contact,
                          const JobAnalysis& analysis, const RunTimings& timings);

}  // namespace sandpile
