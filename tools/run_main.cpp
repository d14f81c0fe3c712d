// sandpile-run: runs one job spec without any server.
//   sandpile-run SPEC.json --out DIR [--pile-cache DIR] [--quiet]
// The job pipeline (sandpile/job_pipeline.h) the server runs too. Progress goes to stderr;
// DIR/series.csv and DIR/results.json are written at the end (and DIR/kinetic-energy.csv with
// observables.kinetic_energy_profile: its columns are in series.csv too, for the SLURM import), with
// the analysis of the series (docs/analysis.md): its keys in results.json, DIR/spectrum.csv
// and DIR/modes.csv.
// An invalid spec exits with status 2 and one line per problem naming the field, the value
// and the allowed range.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "analysis_output.h"
#include "job_results.h"
#include "jobspec.h"
#include "sandpile/job_pipeline.h"

using namespace sandpile;

namespace {

void writeSeriesCsv(const Series& s, const std::string& path) {
  std::vector<std::string> names, units;
  for (const auto& c : s.columns()) {
    names.push_back(c.name);
    units.push_back(c.unit);
  }
  std::ofstream out(path);
  out << seriesCsvHeader(names, units);
  std::string line;
  for (std::size_t row = 0; row < s.rows(); ++row) {
    line.clear();
    for (std::size_t k = 0; k < s.columns().size(); ++k) {
      if (k) line += ',';
      appendCsvNumber(line, s.columns()[k].values[row]);
    }
    out << line << '\n';
  }
}

// kinetic-energy.csv: t and the profile's bins (observables.kinetic_energy_profile).
void writeKineticEnergyCsv(const Series& s, const JobConfig& config, const std::string& path) {
  const KineticEnergyBins bins = kineticEnergyBins(config.scene, config.observables);
  std::vector<const SeriesColumn*> columns = {s.find("t")};
  for (std::size_t b = 0; b < bins.count; ++b) columns.push_back(s.find(kineticEnergyColumn(b)));
  for (const SeriesColumn* c : columns)
    if (c == nullptr) throw std::runtime_error("the series lacks a column of the kinetic-energy profile");
  std::ofstream out(path);
  out << kineticEnergyCsvHeader(bins, columns[0]->unit);
  std::string line;
  for (std::size_t row = 0; row < s.rows(); ++row) {
    line.clear();
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if (k) line += ',';
      appendCsvNumber(line, columns[k]->values[row]);
    }
    out << line << '\n';
  }
}

int usage() {
  std::cerr << "usage: sandpile-run SPEC.json --out DIR [--pile-cache DIR] [--quiet]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string specPath, outDir, cacheDir = "var/piles";
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) outDir = argv[++i];
    else if (a == "--pile-cache" && i + 1 < argc) cacheDir = argv[++i];
    else if (a == "--quiet") quiet = true;
    else if (!a.empty() && a[0] != '-' && specPath.empty()) specPath = a;
    else return usage();
  }
  if (specPath.empty() || outDir.empty()) return usage();

  std::ifstream in(specPath);
  if (!in) {
    std::cerr << "sandpile-run: cannot read " << specPath << "\n";
    return 2;
  }
  std::stringstream text;
  text << in.rdbuf();
  const SpecResult spec = parseJobSpec(text.str());
  if (!spec.ok()) {
    std::cerr << "sandpile-run: invalid job spec " << specPath << ":\n";
    for (const FieldError& e : spec.errors)
      std::cerr << "  " << (e.path.empty() ? "(document)" : e.path) << ": value " << e.value
                << "; allowed " << e.allowed << "\n";
    return 2;
  }
  const JobConfig& config = spec.config;
  std::error_code ec;
  std::filesystem::create_directories(outDir, ec);
  if (ec) {
    std::cerr << "sandpile-run: cannot create " << outDir << ": " << ec.message() << "\n";
    return 1;
  }

  JobHooks hooks;
  hooks.pile_cache = cacheDir;
  hooks.progress_interval = 2.0;
  if (!quiet) {
    hooks.stage = [](JobStage stage) { std::cerr << "stage: " << toString(stage) << "\n"; };
    hooks.progress = [&](const JobProgress& p) {
      std::fprintf(stderr, "t = %.1f / %.1f (%.1f%%), %zu particles, %.3g steps/s, eta %.0f s\n",
                   p.sim_time, static_cast<double>(p.total_steps) * config.run.dt, p.percent,
                   p.particles, p.steps_per_second, p.eta_seconds);
    };
  }
  const JobRun run = runJob(config, hooks);
  if (!run.simulation) {  // the pile preparation failed: there is no run
    std::cerr << "sandpile-run: the run failed: " << run.failure << "\n";
    return 1;
  }
  const Simulation& sim = *run.simulation;
  if (!quiet) {
    std::cerr << "pile: " << run.timings.pile_particles << " particles, "
              << (run.timings.pile_built ? "built" : "from cache") << " in " << run.timings.pile_seconds
              << " s\n";
    if (!run.timings.pile_cache_rejected.empty())
      std::cerr << "pile cache file refused (rebuilt): " << run.timings.pile_cache_rejected << "\n";
    if (const auto& r = run.pile_preparation)
      std::cerr << "pile preparation: lattice " << r->lattice.count << " particles, slope " << r->lattice.slope
                << "; converged at t = " << r->converged_at << " after " << r->fed << " drops; prepared "
                << r->prepared.count << " particles, slope " << r->prepared.slope << "\n";
  }
  if (!quiet && config.scene.effects.freezing)
    std::cerr << "frozen: " << sim.frozenCount() << " particles of the initial pile, "
              << sim.particles().mobileCount() << " mobile, " << run.timings.run_seconds << " s\n";
  if (run.outcome == JobRun::Outcome::Failed) {
    std::cerr << "sandpile-run: the run failed: " << run.failure << "\n";
    return 1;
  }

  writeSeriesCsv(sim.series(), (std::filesystem::path(outDir) / "series.csv").string());
  if (config.observables.kinetic_energy_profile)
    writeKineticEnergyCsv(sim.series(), config, (std::filesystem::path(outDir) / "kinetic-energy.csv").string());
  const std::vector<std::string> analysisFiles = writeAnalysisFiles(run.analysis, outDir);
  nlohmann::json results = jobResults(run);
  results["analysis_files"] = analysisFiles;
  std::ofstream(std::filesystem::path(outDir) / "results.json") << results.dump(2) << "\n";
  if (!quiet) std::cout << results.dump(2) << "\n";
  return 0;
}
