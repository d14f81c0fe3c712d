// The kinetic-energy time-space profile (observables.kinetic_energy_profile, paper Fig. ts):
// its bins against brute force over the state at every sample, one moving disk against its
// closed-form energy and position, the bounds, the fingerprint, a resume, and the cost model's
// samples x bins with its cap. Scenes are job-spec JSON, i.e. valid API payloads.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "jobspec.h"
#include "spec_support.h"
#include "sandpile/checkpoint.h"
#include "sandpile/cost_model.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

JobConfig spec(const std::string& text) { return test::parsedSpec(text); }
using test::errorAt;

// A fed 8 d table, drops uniform over it (case A) so that every bin sees grains, some of
// which roll off the ends; 7 bins of 1.2 d, the last 0.8 d wide.
const char* kFedTable = R"({"scene": {"table_width": 8, "feed": {"interval": 0.4, "height": 3, "position": "uniform"},
    "pile": {"settle_time": 2}},
  "run": {"duration": 25, "transient": 0, "sample_interval": 0.05, "seed": 3},
  "observables": {"kinetic_energy_profile": true, "kinetic_energy_bin": 1.2},
  "analysis": {"enabled": false}})";

}  // namespace

TEST(KineticEnergyProfile, BinsAreTheTableInStepsOfTheBinWidth) {
  const JobConfig c = spec(kFedTable);
  const KineticEnergyBins b = kineticEnergyBins(c.scene, c.observables);
  ASSERT_EQ(b.count, 7u);
  EXPECT_DOUBLE_EQ(b.lower(0), -4.0);
  EXPECT_DOUBLE_EQ(b.upper(5), -4.0 + 6 * 1.2);
  EXPECT_DOUBLE_EQ(b.upper(6), 4.0);  // the last bin ends at w/2, 0.8 wide
  EXPECT_DOUBLE_EQ(b.centre(6), 3.6);
  EXPECT_EQ(b.binOf(-4.0), 0u);
  EXPECT_EQ(b.binOf(4.0), 6u);
  EXPECT_EQ(b.binOf(-2.8), 1u);
  EXPECT_EQ(b.binOf(-4.0 - 1e-12), b.count);  // off the table: no bin
  EXPECT_EQ(b.binOf(4.0 + 1e-12), b.count);
  EXPECT_EQ(b.binOf(std::nan("")), b.count);
  // A width that divides w gives w / b bins, not one more from rounding (20 / 0.1).
  const JobConfig fine = spec(R"({"observables": {"kinetic_energy_bin": 0.1}})");
  EXPECT_EQ(kineticEnergyBins(fine.scene, fine.observables).count, 200u);
}

// At every sample: each bin is the kinetic energy (translational + rotational) of the mobile
// particles whose x is in it, computed here from the state independently of the engine's
// binning, and the bins sum to the kinetic_energy column less the particles off the table
// (within 1e-12 relative; only the order of the additions differs).
TEST(KineticEnergyProfile, BinsSumToTheKineticEnergyOfTheParticlesOnTheTable) {
  const JobConfig c = spec(kFedTable);
  Simulation sim(c, buildInitialPile(c));
  const Series& s = sim.series();
  const SeriesColumn* total = s.find("kinetic_energy");
  ASSERT_NE(total, nullptr);
  std::vector<const SeriesColumn*> bins;
  for (std::size_t b = 0; b < 7; ++b) {
    bins.push_back(s.find("ke_bin_" + std::to_string(b)));
    ASSERT_NE(bins.back(), nullptr) << b;
  }
  EXPECT_EQ(s.find("ke_bin_7"), nullptr);
  int samplesOffTable = 0, samples = 0;
  double largestBin = 0;
  while (!sim.finished()) {
    const std::size_t rows = s.rows();
    sim.step();
    if (s.rows() == rows) continue;
    ++samples;
    const Particles& p = sim.particles();
    double expected[7] = {}, off = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
      const double inertia = 0.5 * p.mass[i] * p.radius[i] * p.radius[i];  // disk: m r^2 / 2
      const double k = 0.5 * p.mass[i] * v2 + 0.5 * inertia * p.omega[i] * p.omega[i];
      if (std::abs(p.x[i]) > 4.0) {
        off += k;
        continue;
      }
      const int b = std::min(6, static_cast<int>(std::floor((p.x[i] + 4.0) / 1.2)));
      expected[b] += k;
    }
    samplesOffTable += off > 0;
    double sum = 0;
    for (std::size_t b = 0; b < 7; ++b) {
      const double got = bins[b]->values.back();
      sum += got;
      largestBin = std::max(largestBin, got);
      EXPECT_NEAR(got, expected[b], 1e-12 * std::max(expected[b], 1e-300)) << "t = " << sim.time() << ", bin " << b;
    }
    const double k = total->values.back();
    EXPECT_NEAR(sum + off, k, 1e-12 * k) << "t = " << sim.time();
  }
  EXPECT_EQ(samples, 500);
  // The case the definition is about: grains leaving the table over its ends, counted in the
  // kinetic_energy column but in no bin.
  EXPECT_GT(samplesOffTable, 10);
  EXPECT_GT(largestBin, 0.1);
}

// One disk (m = 1, r = 0.5, I = 1/8) sliding at vx = 2 and spinning at omega = 3 with no
// gravity, no table and nothing to touch: its energy 2 + 9/16 is in the bin of x(t) = -7 + 2t
// and in no other; before it reaches the table (x < -5) and after it leaves it (x > 5) every
// bin is 0 while the kinetic_energy column still holds it.
TEST(KineticEnergyProfile, OneMovingDiskIsInTheBinOfItsX) {
  const JobConfig c = spec(R"({"scene": {"table_width": 10, "table": false, "initial_pile": false,
      "effects": {"feeding": false, "gravity": false, "removal": false}},
    "run": {"duration": 7, "sample_interval": 0.05},
    "observables": {"x_top": false, "k_lr": false, "n_lr": false, "count": false,
                    "kinetic_energy": true, "kinetic_energy_profile": true},
    "analysis": {"enabled": false}})");
  SimulationState state;
  const std::size_t i = state.particles.addDisk(-7.0, 0.0, 0.5, false);
  state.particles.vx[i] = 2.0;
  state.particles.omega[i] = 3.0;
  Simulation sim(c, std::move(state));
  sim.run(sim.totalSteps());
  const Series& s = sim.series();
  ASSERT_EQ(s.columns().size(), 2u + 10u);  // t, kinetic_energy, ke_bin_0 .. ke_bin_9
  const double energy = 0.5 * 1.0 * 4.0 + 0.5 * 0.125 * 9.0;
  int onTable = 0, offTable = 0;
  for (std::size_t row = 0; row < s.rows(); ++row) {
    const double t = s.columns()[0].values[row];
    const double x = -7.0 + 2.0 * t;
    SCOPED_TRACE("t = " + std::to_string(t) + ", x = " + std::to_string(x));
    EXPECT_NEAR(s.find("kinetic_energy")->values[row], energy, 1e-12);
    const double fromLeft = x + 5.0;
    if (std::abs(fromLeft - std::round(fromLeft)) < 1e-6) continue;  // on a bin edge: either side
    const int expected = std::abs(x) <= 5.0 ? std::min(9, static_cast<int>(std::floor(fromLeft))) : -1;
    (expected < 0 ? offTable : onTable)++;
    for (int b = 0; b < 10; ++b)
      EXPECT_NEAR(s.find(kineticEnergyColumn(b))->values[row], b == expected ? energy : 0.0, 1e-12) << "bin " << b;
  }
  // 140 samples: 101 with |x| <= 5 (t = 1 .. 6), 11 of them on an edge; 39 off it, 3 on an edge.
  EXPECT_EQ(onTable, 90);
  EXPECT_EQ(offTable, 36);
}

TEST(KineticEnergyProfile, OffByDefaultAndBoundedWhenOn) {
  const JobConfig plain = spec("{}");
  EXPECT_FALSE(plain.observables.kinetic_energy_profile);
  EXPECT_EQ(plain.observables.kinetic_energy_bin, 1.0);
  const SpecResult threeD = parseJobSpec(R"({"scene": {"dimension": 3}, "observables": {"kinetic_energy_profile": true}})");
  ASSERT_NE(errorAt(threeD, "observables.kinetic_energy_profile"), nullptr);
  EXPECT_NE(errorAt(threeD, "observables.kinetic_energy_profile")->allowed.find("scene.dimension 3"), std::string::npos);
  // At most 2000 bins: at w = 100 the width is at least 0.05.
  const SpecResult fine = parseJobSpec(R"({"scene": {"table_width": 100}, "observables": {"kinetic_energy_bin": 0.04}})");
  const FieldError* e = errorAt(fine, "observables.kinetic_energy_bin");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->value, "0.04");
  EXPECT_NE(e->allowed.find("[0.05, 2000]"), std::string::npos) << e->allowed;
  EXPECT_NE(e->allowed.find("at most 2000 bins"), std::string::npos) << e->allowed;
  EXPECT_TRUE(parseJobSpec(R"({"scene": {"table_width": 100}, "observables": {"kinetic_energy_bin": 0.05}})").ok());
  EXPECT_NE(errorAt(parseJobSpec(R"({"observables": {"kinetic_energy_bin": 2001}})"), "observables.kinetic_energy_bin"),
            nullptr);
}

// The profile is part of what a checkpoint must match (its columns are in the series); off, the
// run fingerprint is that of a spec without the fields.
TEST(KineticEnergyProfile, FingerprintAndResume) {
  const JobConfig on = spec(kFedTable);
  JobConfig off = on;
  off.observables.kinetic_energy_profile = false;
  JobConfig wider = on;
  wider.observables.kinetic_energy_bin = 2.0;
  EXPECT_NE(runFingerprint(on), runFingerprint(off));
  EXPECT_NE(runFingerprint(on), runFingerprint(wider));
  JobConfig offWider = off;
  offWider.observables.kinetic_energy_bin = 2.0;  // not used when off
  EXPECT_EQ(runFingerprint(off), runFingerprint(offWider));
  EXPECT_EQ(pileFingerprint(on), pileFingerprint(off));

  const SimulationState pile = buildInitialPile(on);
  Simulation whole(on, pile);
  whole.run(whole.totalSteps());
  Simulation half(on, pile);
  half.run(half.totalSteps() / 2 + 7);
  CheckpointLoad load = loadCheckpoint(on, sealCheckpoint(half), half.series());
  ASSERT_TRUE(load.ok()) << load.error;
  load.simulation->run(load.simulation->totalSteps() - load.simulation->stepCount());
  EXPECT_EQ(load.simulation->stateHash(), whole.stateHash());
  EXPECT_FALSE(loadCheckpoint(off, sealCheckpoint(half), half.series()).ok());
}

// samples x bins in the estimate, and its cap names the bin width.
TEST(KineticEnergyProfile, CostModelCountsSamplesTimesBinsAndCapsThem) {
  const JobConfig c = spec(R"({"scene": {"table_width": 80}, "run": {"duration": 1e4, "sample_interval": 0.1},
                               "observables": {"kinetic_energy_profile": true, "kinetic_energy_bin": 0.5}})");
  const CostEstimate e = estimateCost(c);
  EXPECT_EQ(e.profile_bins, 160.0);
  EXPECT_EQ(e.samples, 1e5);
  EXPECT_EQ(e.profile_values, 1.6e7);
  EXPECT_EQ(e.channels, 9.0 + 160.0);
  EXPECT_EQ(estimateCost(spec(R"({"scene": {"table_width": 80}})")).profile_values, 0.0);
  EXPECT_TRUE(checkCaps(c, ResourceCaps{}).empty());
  ResourceCaps caps;
  caps.max_profile_values = 1.5e7;
  const std::vector<FieldError> errors = checkCaps(c, caps);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "observables.kinetic_energy_bin");
  EXPECT_NE(errors[0].value.find("1e+05 samples x 160 bins"), std::string::npos) << errors[0].value;
  EXPECT_NE(errors[0].allowed.find("--max-profile-values"), std::string::npos) << errors[0].allowed;
}
