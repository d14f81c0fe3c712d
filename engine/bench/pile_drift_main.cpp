// sandpile-pile-drift: the survey of a pile being fed as the fed preparation feeds it
// (sandpile/pile_preparation.h), every kPileSurveyInterval for a fixed time, without the
// convergence test, so that the windows' noise and drift can be measured and the defaults of
// scene.pile.count_tolerance and slope_tolerance chosen from them (docs/model.md "The
// initial pile"). Single thread.
//
//   sandpile-pile-drift [--width W] [--height H] [--interval T] [--seed S] [--time D]
//
// Prints "t,count,slope", the lattice heap's survey at t = 0 first.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sandpile/initial_pile.h"
#include "sandpile/pile_preparation.h"
#include "sandpile/simulation.h"

using namespace sandpile;

int main(int argc, char** argv) {
  JobConfig c;
  c.scene.pile.preparation = PilePreparation::Fed;
  c.scene.pile.drift_window = 10;  // not used here: only so that a short --time is valid
  c.scene.pile.drift_windows = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const double v = std::atof(argv[i + 1]);
    if (a == "--width") c.scene.table_width = v;
    else if (a == "--height") c.scene.feed.height = v;
    else if (a == "--interval") c.scene.pile.feed_interval = v;
    else if (a == "--seed") c.run.seed = static_cast<std::uint64_t>(v);
    else if (a == "--time") c.scene.pile.feed_max_time = v;
    else {
      std::fprintf(stderr, "usage: sandpile-pile-drift [--width W] [--height H] [--interval T] [--seed S] [--time D]\n");
      return 2;
    }
  }
  if (const std::vector<FieldError> errors = validate(c); !errors.empty()) {
    for (const FieldError& e : errors) std::fprintf(stderr, "%s: %s; allowed %s\n", e.path.c_str(), e.value.c_str(), e.allowed.c_str());
    return 2;
  }
  Simulation sim(preparationFeedingConfig(c), buildLatticePile(c));
  sim.setTiming(false);
  const auto every = static_cast<std::uint64_t>(kPileSurveyInterval / c.run.dt + 0.5);
  std::printf("t,count,slope\n");
  for (;;) {
    const PileSurvey s = surveyPile(sim);
    std::printf("%.17g,%.17g,%.17g\n", sim.time(), s.count, s.slope);
    if (sim.finished()) break;
    sim.run(every);
  }
  if (!sim.failure().empty()) std::fprintf(stderr, "%s\n", sim.failure().c_str());
  return sim.failure().empty() ? 0 : 1;
}
