// sandpile-run: runs one job spec without any server.
//   sandpile-run SPEC.json --out DIR [--pile-cache DIR] [--quiet]
// Progress goes to stderr; DIR/series.csv and DIR/results.json are written at the end, with
// the analysis of the series (docs/analysis.md): its keys in results.json, DIR/spectrum.csv
// and DIR/modes.csv.
// An invalid spec exits with status 2 and one line per problem naming the field, the value
// and the allowed range.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "analysis_output.h"
#include "job_results.h"
#include "jobspec.h"
#include "sandpile/analysis.h"
#include "sandpile/calibration.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;
using Clock = std::chrono::steady_clock;

namespace {

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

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

  const auto t0 = Clock::now();
  const ContactCalibration contact = calibrateContacts(config);
  const double calibrationSeconds = secondsSince(t0);

  const auto tPile = Clock::now();
  bool built = false;
  SimulationState pile = PileCache(cacheDir).get(config, &built);
  const double pileSeconds = secondsSince(tPile);
  const std::size_t pileParticles = pile.particles.mobileCount();
  if (!quiet)
    std::cerr << "pile: " << pileParticles << " particles, " << (built ? "built" : "from cache")
              << " in " << pileSeconds << " s\n";

  Simulation sim(config, std::move(pile));
  const auto tRun = Clock::now();
  auto lastReport = tRun;
  while (!sim.finished()) {
    const std::uint64_t chunk = std::min<std::uint64_t>(1000, sim.totalSteps() - sim.stepCount());
    sim.run(chunk);
    if (!quiet && secondsSince(lastReport) > 2.0) {
      lastReport = Clock::now();
      const double frac = static_cast<double>(sim.stepCount()) / sim.totalSteps();
      const double el = secondsSince(tRun);
      std::fprintf(stderr, "t = %.1f / %.1f (%.1f%%), %zu particles, %.3g particle-steps/s, eta %.0f s\n",
                   sim.time(), sim.totalSteps() * config.run.dt, 100 * frac, sim.particleCount(),
                   sim.particleSteps() / el, el * (1 - frac) / std::max(frac, 1e-9));
    }
  }
  const double runSeconds = secondsSince(tRun);
  if (!quiet && config.scene.effects.freezing)
    std::cerr << "frozen: " << sim.frozenCount() << " particles of the initial pile, "
              << sim.particles().mobileCount() << " mobile, " << runSeconds << " s\n";
  if (!sim.failure().empty()) {
    std::cerr << "sandpile-run: the run failed: " << sim.failure() << "\n";
    return 1;
  }

  writeSeriesCsv(sim.series(), (std::filesystem::path(outDir) / "series.csv").string());
  const auto tAnalysis = Clock::now();
  const JobAnalysis analysis = analyseSeries(sim.series(), config);
  const std::vector<std::string> analysisFiles = writeAnalysisFiles(analysis, outDir);
  RunTimings timings;
  timings.analysis_seconds = secondsSince(tAnalysis);
  timings.run_seconds = runSeconds;
  timings.calibration_seconds = calibrationSeconds;
  timings.pile_seconds = pileSeconds;
  timings.pile_built = built;
  timings.pile_particles = pileParticles;
  timings.particle_steps = sim.particleSteps();
  timings.wall_seconds = secondsSince(t0);
  nlohmann::json results = jobResults(sim, contact, analysis, timings);
  results["analysis_files"] = analysisFiles;
  std::ofstream(std::filesystem::path(outDir) / "results.json") << results.dump(2) << "\n";
  if (!quiet) std::cout << results.dump(2) << "\n";
  return 0;
}
