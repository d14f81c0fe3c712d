// sandpile-cost-bench: the cost model's estimate of one job spec against the job itself. Prints
// the estimate (sandpile/cost_model.h) as JSON, then runs the job as the runner does (pile
// build and settle, the run, the analysis) in this process and prints the particles it had and
// the process's peak resident memory, so that docs/reliability.md "Input limits" can compare them.
//   sandpile-cost-bench SPEC.json [--estimate-only]
// A timing and memory figure: not a test.
#include <sys/resource.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "job_limits.h"
#include "jobspec.h"
#include "sandpile/analysis.h"
#include "sandpile/cost_model.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: sandpile-cost-bench SPEC.json [--estimate-only]\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  std::stringstream text;
  text << in.rdbuf();
  const SpecResult spec = parseJobSpec(text.str());
  if (!spec.ok()) {
    for (const FieldError& e : spec.errors) std::cerr << e.path << ": " << e.value << "; allowed " << e.allowed << "\n";
    return 2;
  }
  const CostEstimate e = estimateCost(spec.config);
  std::cout << toJson(e).dump(1) << "\n";
  if (argc > 2 && std::string(argv[2]) == "--estimate-only") return 0;

  SimulationState pile = buildInitialPile(spec.config);
  const std::size_t settled = pile.particles.size();
  Simulation sim(spec.config, std::move(pile));
  sim.setTiming(false);
  std::size_t peak = sim.particleCount();
  while (!sim.finished()) {
    sim.run(std::min<std::uint64_t>(1000, sim.totalSteps() - sim.stepCount()));
    peak = std::max(peak, sim.particleCount());
  }
  const JobAnalysis analysis = analyseSeries(sim.series(), spec.config);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  // The settle runs in a Simulation of its own (buildInitialPile): the run's particle-steps
  // are compared with the estimate's run part.
  const double runPart = e.particle_steps - e.pile_particle_steps;
  std::printf("measured: pile + table %zu particles after settling, peak %zu, run particle-steps %llu, "
              "peak RSS %.1f MiB; estimated: peak %.0f particles, run particle-steps %.4g, %.1f MiB "
              "(estimate / measured: particles %.2f, particle-steps %.3f, memory %.2f)\n",
              settled, peak, static_cast<unsigned long long>(sim.particleSteps()), usage.ru_maxrss / 1024.0,
              e.peak_particles, runPart, e.memory_bytes / 1048576.0, e.peak_particles / static_cast<double>(peak),
              runPart / static_cast<double>(sim.particleSteps()), e.memory_bytes / (usage.ru_maxrss * 1024.0));
  return analysis.messages.size() > 1000 ? 1 : 0;
}
