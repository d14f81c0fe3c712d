// Writes golden checkpoints of the current format for tests/checkpoint_format_test.cpp: for
// each spec in DIR/*.json, the job's sealed checkpoint at the middle of its steps, the series
// sampled by then (one line per column: name, unit, count, the values as hex floats), and
// the state hash of the run carried on to its end without a checkpoint. Built against the
// engine of the commit whose format is pinned (c43eb26 for format 5):
//   g++ -std=c++20 -O2 -ffp-contract=off -I engine/include -I server/spec make_golden.cpp \
//       build/server/libsandpile_jobspec.a build/engine/libsandpile_engine.a -lfftw3
//   ./a.out tests/data/checkpoint-v5
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "jobspec.h"
#include "sandpile/checkpoint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

int main(int argc, char** argv) {
  const std::filesystem::path dir = argv[1];
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    const SpecResult spec = parseJobSpec(text.str());
    if (!spec.ok()) {
      std::cerr << entry.path() << ": " << spec.errors[0].path << ": " << spec.errors[0].allowed << "\n";
      return 1;
    }
    Simulation sim(spec.config, buildInitialPile(spec.config));
    const std::uint64_t mid = sim.totalSteps() / 2;
    sim.run(mid);
    const std::vector<std::uint8_t> bytes = sealCheckpoint(sim);
    const std::filesystem::path base = entry.path().parent_path() / entry.path().stem();
    std::ofstream(base.string() + ".ckpt", std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    std::FILE* series = std::fopen((base.string() + ".series").c_str(), "w");
    for (const SeriesColumn& c : sim.series().columns()) {
      std::fprintf(series, "%s\t%s\t%zu", c.name.c_str(), c.unit.c_str(), c.values.size());
      for (double v : c.values) std::fprintf(series, "\t%a", v);
      std::fprintf(series, "\n");
    }
    std::fclose(series);
    const std::uint64_t midHash = sim.stateHash();
    while (!sim.finished()) sim.run(sim.totalSteps() - sim.stepCount());
    std::FILE* out = std::fopen((base.string() + ".expected").c_str(), "w");
    std::fprintf(out, "step %llu\nhash_at_checkpoint %016llx\nfinal_hash %016llx\nfinal_step %llu\n",
                 static_cast<unsigned long long>(mid), static_cast<unsigned long long>(midHash),
                 static_cast<unsigned long long>(sim.stateHash()),
                 static_cast<unsigned long long>(sim.stepCount()));
    std::fclose(out);
    std::cout << entry.path().stem().string() << ": " << bytes.size() << " bytes at step " << mid
              << ", final " << std::hex << sim.stateHash() << std::dec << "\n";
  }
}
