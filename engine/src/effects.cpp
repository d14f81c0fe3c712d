// The effects of a scene (effects.h): removal, sampling and the watchdog (feeding is in
// feeding.cpp, freezing in freezing.cpp, sleeping in sleeping.cpp).
#include "effects.h"

#include <algorithm>
#include <stdexcept>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "observable_sample.h"
#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/observable_table.h"
#include "sandpile/rng.h"

namespace sandpile {

std::uint64_t stepsFor(double time, double dt) {
  return static_cast<std::uint64_t>(std::llround(time / dt));
}

namespace {
// The sums of sideEnergies with the energy of a particle chosen at compile time, so that the
// default's loop is the one it was, operation for operation.
template <bool Translational>
SideEnergies sumSides(const Particles& p, bool overTable, bool slopesOnly, double half,
                      const std::vector<std::uint8_t>& inPile) {
  SideEnergies k;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    if ((overTable && !(std::abs(p.x[i]) <= half)) || (slopesOnly && !inPile[i])) continue;
    const double e = Translational ? p.translationalEnergy(i) : p.kineticEnergy(i);
    if (p.x[i] < -1.0) k.left += e;
    else if (p.x[i] > 1.0) k.right += e;
  }
  return k;
}
}  // namespace

// k_l, k_r (paper §4.1): the kinetic energy of the mobile particles with x < -1 and x > 1; by
// default only those over the table (observables.k_lr_counts), not one that fell off it, and
// translational plus rotational (observables.k_lr_energy). With k_lr_counts "pile", inPile
// holds the contact flags (else it is not read). Sampling records them; the feed pauses end
// on them (the same sums, so the same bits at the same step).
SideEnergies sideEnergies(const Particles& p, const JobConfig& cfg, const std::vector<std::uint8_t>& inPile) {
  const Observables& o = cfg.observables;
  const bool slopesOnly = o.k_lr_counts == KlrCounts::Pile;
  const bool overTable = o.k_lr_counts != KlrCounts::All;
  const double half = 0.5 * cfg.scene.table_width;
  if (o.k_lr_energy == KlrEnergy::Translational) return sumSides<true>(p, overTable, slopesOnly, half, inPile);
  return sumSides<false>(p, overTable, slopesOnly, half, inPile);
}

std::size_t PopulationView::spawn(double x, double y, double z, double r) {
  const std::size_t i = state_.addAwake(x, y, z, r);
  Particles& p = state_.particles;
  const bool sphere = p.dimension == 3;
  // It overlaps nothing, so its first-step force is its weight alone.
  const double weight = config().scene.effects.gravity ? -p.mass[i] : 0.0;
  p.fx[i] = 0.0;
  p.fy[i] = sphere ? 0.0 : weight;
  if (sphere) p.fz[i] = weight;
  p.torque[i] = 0.0;
  integrator_.prime(p, i, i + 1);
  return i;
}

namespace {


// Removal (scene.effects.removal): particles whose centre fell below -removal_depth (y in
// 2D, z in 3D: off the plate) are removed, every scene.removal_interval.
class Removal final : public PopulationEffect {
 public:
  explicit Removal(std::uint64_t every) : PopulationEffect(every), every_(every) {}
  void run(PopulationView& v) override {
    removeFallen(v);
    next_ += every_;
  }

 private:
  void saveState(const StateView& v, ByteWriter& w) const override { w.put(v.records().removed); }
  void loadState(RestoreView& v, ByteReader& r) override { v.records().removed = r.get<std::uint64_t>(); }
  static void removeFallen(PopulationView& v) {
    const Particles& p = v.particles();
    const double floorY = -v.config().scene.removal_depth;
    const std::vector<double>& height = p.dimension == 3 ? p.z : p.y;  // 3D: off the plate
    std::size_t gone = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) gone += height[i] < floorY;
    if (gone == 0) return;
    std::vector<std::uint8_t> keep(p.size(), 1);
    for (std::size_t i = p.fixed; i < p.size(); ++i) keep[i] = height[i] >= floorY;
    v.removeAwake(keep);
    v.records().removed += gone;
  }
  std::uint64_t every_;
};


// Sampling: one row of the series every run.sample_interval after the transient, each
// observable that is on computed by its row of the observable table
// (sandpile/observable_table.h), in the series' column order.
class Sampling final : public ObservationEffect {
 public:
  Sampling(const JobConfig& c, std::uint64_t first, std::uint64_t every)
      : ObservationEffect(first), every_(every) {
    for (const ObservableInfo& row : observableTable())
      if (recorded(row, c)) samples_.push_back(row.sample);
    if (c.observables.kinetic_energy_profile && c.scene.dimension == 2) {
      bins_ = kineticEnergyBins(c.scene, c.observables);
      energy_.assign(bins_.count, 0.0);
    }
  }
  void run(ObservationView& v) override {
    ObservableSample sample(v, bins_, energy_);
    for (const auto sample_of : samples_) sample_of(sample);
    next_ += every_;
  }

 private:
  std::uint64_t every_;
  std::vector<void (*)(ObservableSample&)> samples_;  // the table's rows that are on
  KineticEnergyBins bins_;        // observables.kinetic_energy_profile only
  std::vector<double> energy_;    // one sample's bins (scratch, not state)
};

// The watchdog: what a blow-up looks like before it poisons the series. Every run.watchdog_interval; sets the failure,
// which stops the run (Simulation::failure()).
class Watchdog final : public CheckEffect {
 public:
  // Its part of the run fingerprint: its cadence, absent at the old 0.1 (stored jobs keep theirs).
  static void fingerprint(ByteWriter& w, const JobConfig& c) {
    if (c.run.watchdog_interval != 0.1) w.put(c.run.watchdog_interval);
  }
  explicit Watchdog(std::uint64_t every) : CheckEffect(every), every_(every) {}
  void run(CheckView& v) override {
    checkHealth(v);
    next_ += every_;
  }

 private:
  static void checkHealth(CheckView& v) {
    const SimulationState& st = v.state();
    const JobConfig& cfg = v.config();
    const Particles& p = st.particles;
    const RunConfig& run = cfg.run;
    char buf[256];
    auto fail = [&](std::uint64_t id, const char* quantity, double value, const char* limit) {
      std::snprintf(buf, sizeof buf, "watchdog at t = %.17g: particle %llu: %s = %.17g (%s)", v.time(),
                    static_cast<unsigned long long>(id), quantity, value, limit);
      v.fail(buf);
    };
    const bool sphere = p.dimension == 3;
    double kinetic = 0;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      const double values[] = {p.x[i], p.y[i], p.vx[i], p.vy[i], p.omega[i]};
      const char* names[] = {"x", "y", "vx", "vy", "omega"};
      for (int q = 0; q < 5; ++q)
        if (!std::isfinite(values[q])) return fail(p.id[i], names[q], values[q], "not finite");
      if (sphere) {
        const double more[] = {p.z[i], p.vz[i], p.omega_x[i], p.omega_y[i]};
        const char* moreNames[] = {"z", "vz", "omega_x", "omega_y"};
        for (int q = 0; q < 4; ++q)
          if (!std::isfinite(more[q])) return fail(p.id[i], moreNames[q], more[q], "not finite");
      }
      kinetic += sphere ? p.kineticEnergy<3>(i) : p.kineticEnergy(i);
    }
    const double perParticle = p.mobileCount() ? kinetic / p.mobileCount() : 0.0;
    if (perParticle > run.max_kinetic_energy) {
      std::snprintf(buf, sizeof buf,
                    "watchdog at t = %.17g: kinetic energy per particle = %.6g (run.max_kinetic_energy = %.6g)",
                    v.time(), perParticle, run.max_kinetic_energy);
      v.fail(buf);
      return;
    }
    for (const Pair& q : st.neighbours.pairs()) {
      const double d = sphere ? std::hypot(p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i], p.z[q.j] - p.z[q.i])
                              : std::hypot(p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i]);
      const double overlap = p.radius[q.i] + p.radius[q.j] - d;
      const double smaller = 2 * std::min(p.radius[q.i], p.radius[q.j]);
      if (overlap > run.max_overlap * smaller) {
        std::snprintf(buf, sizeof buf,
                      "watchdog at t = %.17g: particles %llu and %llu: overlap = %.6g of the smaller "
                      "diameter (run.max_overlap = %.6g)",
                      v.time(), static_cast<unsigned long long>(p.id[q.i]),
                      static_cast<unsigned long long>(p.id[q.j]), overlap / smaller, run.max_overlap);
        v.fail(buf);
        return;
      }
    }
  }
  std::uint64_t every_;
};

}  // namespace

// The bytes are those the run fingerprint had before the effects were objects, in that order,
// so that every stored job keeps its fingerprint (tests/contact_law_test.cpp pins them).
void putEffectsFingerprint(ByteWriter& w, const JobConfig& c) {
  putFeedingFingerprint(w, c);
  putObservablesFingerprint(w, c);
  putFreezingFingerprint(w, c);
  Watchdog::fingerprint(w, c);
  putSleepingFingerprint(w, c);
}

// The run order within a hook is this list's: removal before feeding (a drop never lands
// where a particle is just being removed), the watchdog before freezing (nothing freezes in
// a failed state).
std::vector<std::unique_ptr<Effect>> makeEffects(const JobConfig& c, const SimulationState& initial,
                                                 std::uint64_t transient_steps, bool sampling,
                                                 bool resuming) {
  const SceneConfig& s = c.scene;
  const double dt = c.run.dt;
  auto every = [dt](double interval) { return std::max<std::uint64_t>(1, stepsFor(interval, dt)); };
  std::vector<std::unique_ptr<Effect>> list;
  if (s.effects.removal) list.push_back(std::make_unique<Removal>(every(s.removal_interval)));
  if (s.effects.feeding) list.push_back(makeFeeding(c));
  if (sampling) {
    const std::uint64_t e = every(c.run.sample_interval);
    list.push_back(std::make_unique<Sampling>(c, transient_steps + e, e));
  }
  list.push_back(std::make_unique<Watchdog>(every(c.run.watchdog_interval)));
  if (s.effects.freezing && s.dimension == 3)
    list.push_back(makeFreezing(c, every(s.freezing.check_interval),
                                resuming ? 0 : initial.particles.next_id));
  // Last: it sees the step's forces, and the simulation takes its quiet-time jump from it.
  if (s.effects.sleeping) list.push_back(makeSleeping(c));
  return list;
}

}  // namespace sandpile
