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
#include "sandpile/job_pipeline.h"  // RunTimings, JobRun
#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/simulation.h"

namespace sandpile {

nlohmann::json toJson(const ContactCalibration& calibration);
// 64-bit hashes as hex text: JSON numbers above 2^53 do not survive most readers.
std::string hexHash(std::uint64_t v);
// The series CSV of sandpile-run and of the server: a '# units:' line and a header row, then
// rows of values printed with %.17g (exact round trip).
std::string seriesCsvHeader(const std::vector<std::string>& names,
                            const std::vector<std::string>& units);
void appendCsvNumber(std::string& out, double value);
// The kinetic-energy profile's CSV (observables.kinetic_energy_profile; GET
// /jobs/{id}/kinetic-energy, sandpile-run's kinetic-energy.csv): the '# units:' line (t and each
// bin centre with its unit), a '#' line saying what the numbers are, then a header row "t" and
// the bin centres, then one row per sample, t and the
// energy of each bin (%.17g). The header's numbers are the centres in shortest round-trip form.
std::string kineticEnergyCsvHeader(const KineticEnergyBins& bins, const std::string& t_unit);
// Reads that CSV back, names, units and values bit for bit (sandpile-sweep import). Throws
// std::runtime_error naming the line for a malformed file.
Series readSeriesCsv(std::istream& in);

// results.json's "pile_preparation": the preparation and the pile seed, and for "fed" the
// record (per window its end, mean count and mean slope; convergence, drops, the lattice heap
// and the prepared pile's count and slope), null with a note when a resumed job's cache no
// longer holds it.
nlohmann::json pilePreparationJson(const JobConfig& config, const PilePreparationRecord* record);

nlohmann::json jobResults(const Simulation& sim, const ContactCalibration& contact,
                          const JobAnalysis& analysis, const RunTimings& timings,
                          const PilePreparationRecord* pile_preparation = nullptr);
// The same for a finished run of the job pipeline (run.simulation set).
nlohmann::json jobResults(const JobRun& run);

// spectrum.csv and spectrum.json of an analysis, both "" when it computed no spectrum.
struct SpectrumOutputs {
  std::string csv, json;
};
SpectrumOutputs spectrumOutputs(const JobAnalysis& analysis);

}  // namespace sandpile
