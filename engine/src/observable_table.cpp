// The observable table (sandpile/observable_table.h): each row's columns and its sample.
#include "sandpile/observable_table.h"

#include <array>
#include <cmath>
#include <limits>

#include "effects.h"
#include "observable_sample.h"
#include "sandpile/kinetic_energy_profile.h"

namespace sandpile {

const std::vector<std::uint8_t>& ObservableSample::inPile() {
  if (!in_pile_ready_) {
    in_pile_ = view_.contactFlags();
    in_pile_ready_ = true;
  }
  return in_pile_;
}

namespace {

using Columns = std::vector<ObservableColumn>;
bool in3D(const JobConfig& c) { return c.scene.dimension == 3; }

// ---- The samples, one per row (the paper's definitions, docs/analysis.md).

void sampleTime(ObservableSample& s) { s.push(s.view().time()); }

// The top: the centre of the highest particle in contact with another or the table (sleepers
// and frozen particles are the pile too); 2D its x and y, 3D its cylindrical coordinates
// rho, phi in [-pi, pi], z.
void sampleTop(ObservableSample& s) {
  const Particles& p = s.view().particles();
  const std::vector<std::uint8_t>& inPile = s.inPile();
  const bool sphere = in3D(s.view().config());
  const std::vector<double>& height = sphere ? p.z : p.y;
  double best = std::numeric_limits<double>::lowest();
  std::size_t top = p.size();
  for (std::size_t i = s.pileBegin(); i < p.size(); ++i)
    if (inPile[i] && height[i] > best) {
      best = height[i];
      top = i;
    }
  const bool found = top < p.size();
  if (sphere) {
    s.push(found ? std::hypot(p.x[top], p.y[top]) : std::nan(""));
    s.push(found ? std::atan2(p.y[top], p.x[top]) : std::nan(""));
    s.push(found ? best : std::nan(""));
    return;
  }
  const double xt = found ? p.x[top] : std::nan("");
  s.push(xt);
  s.push(std::isnan(xt) ? std::nan("") : best);
}

// theta: the azimuth of the mean horizontal momentum of the mobile particles above the plate.
void sampleTheta(ObservableSample& s) {
  const Particles& p = s.view().particles();
  const double plate = 0.5 * s.view().config().scene.table_width;
  double px = 0, py = 0;
  for (std::size_t i = p.fixed; i < p.size(); ++i)
    if (p.x[i] * p.x[i] + p.y[i] * p.y[i] <= plate * plate) {
      px += p.mass[i] * p.vx[i];
      py += p.mass[i] * p.vy[i];
    }
  s.push(std::atan2(py, px));
}

void sampleSideEnergies(ObservableSample& s) {
  const JobConfig& c = s.view().config();
  static const std::vector<std::uint8_t> unused;
  const SideEnergies k = sideEnergies(s.view().particles(), c,
                                      c.observables.k_lr_counts == KlrCounts::Pile ? s.inPile() : unused);
  s.push(k.left);
  s.push(k.right);
}

// N_l, N_r: the pile's particles in -w/2 < x < -1.5 and 1.5 < x < w/2.
void sampleSideCounts(ObservableSample& s) {
  const Particles& p = s.view().particles();
  const std::vector<std::uint8_t>& inPile = s.inPile();
  const double half = 0.5 * s.view().config().scene.table_width;
  double nl = 0, nr = 0;
  for (std::size_t i = s.pileBegin(); i < p.size(); ++i) {
    if (!inPile[i]) continue;
    if (p.x[i] > -half && p.x[i] < -1.5) ++nl;
    else if (p.x[i] > 1.5 && p.x[i] < half) ++nr;
  }
  s.push(nl);
  s.push(nr);
}

void sampleCount(ObservableSample& s) {
  s.push(static_cast<double>(s.view().particles().size() - s.pileBegin()));
}

void sampleKineticEnergy(ObservableSample& s) {
  const Particles& p = s.view().particles();
  double k = 0;
  if (in3D(s.view().config()))
    for (std::size_t i = p.fixed; i < p.size(); ++i) k += p.kineticEnergy<3>(i);
  else
    for (std::size_t i = p.fixed; i < p.size(); ++i) k += p.kineticEnergy(i);
  s.push(k);
}

// Each mobile particle's energy into the bin of its x; off the table, into none.
void sampleProfile(ObservableSample& s) {
  const Particles& p = s.view().particles();
  const KineticEnergyBins& bins = s.bins();
  std::vector<double>& energy = s.binEnergies();
  std::fill(energy.begin(), energy.end(), 0.0);
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    const std::size_t b = bins.binOf(p.x[i]);
    if (b < bins.count) energy[b] += p.kineticEnergy(i);
  }
  for (double e : energy) s.push(e);
}

void sampleFeeding(ObservableSample& s) { s.push(s.view().records().feeding_on ? 1.0 : 0.0); }

// ---- Columns and rules.

bool always(const JobConfig&) { return true; }
template <bool Observables::*Flag>
bool flagged(const JobConfig& c) {
  return c.observables.*Flag;
}
// The mode-memory experiment's stops: 1 while feeding, 0 while paused (docs/analysis.md
// "Mode memory").
bool pausesOn(const JobConfig& c) { return c.scene.effects.feeding && c.scene.feed.pauses.enabled; }

Columns timeColumns(const JobConfig&) { return {{"t", "sqrt(d/g)"}}; }
Columns topColumns(const JobConfig& c) {
  if (in3D(c)) return {{"rho_top", "d"}, {"phi_top", "rad"}, {"z_top", "d"}};
  return {{"x_top", "d"}, {"y_top", "d"}};
}
Columns thetaColumns(const JobConfig&) { return {{"theta", "rad"}}; }
Columns sideEnergyColumns(const JobConfig&) { return {{"k_l", "m g d"}, {"k_r", "m g d"}}; }
Columns sideCountColumns(const JobConfig&) { return {{"N_l", "1"}, {"N_r", "1"}}; }
Columns countColumns(const JobConfig&) { return {{"count", "1"}}; }
Columns energyColumns(const JobConfig&) { return {{"kinetic_energy", "m g d"}}; }
Columns profileColumns(const JobConfig& c) {
  Columns out;
  const KineticEnergyBins bins = kineticEnergyBins(c.scene, c.observables);
  for (std::size_t b = 0; b < bins.count; ++b) out.push_back({kineticEnergyColumn(b), "m g d"});
  return out;
}
Columns feedingColumns(const JobConfig&) { return {{"feeding", "1"}}; }

// The fingerprint's bytes after the six flags, each absent at the old behaviour.
void profileExtra(ByteWriter& w, const JobConfig& c) {
  if (!c.observables.kinetic_energy_profile) return;  // its columns are part of the series a checkpoint matches
  w.put<std::uint32_t>(0x6b65'7072);                   // "kepr"
  w.put(c.observables.kinetic_energy_bin);
}
// k_l, k_r of the pile only (the default since issue 16) change the series; "all" is the old
// definition and writes nothing, so that the stored jobs, which say "all", keep theirs.
// The energy they sum is likewise absent at the default, translational plus rotational.
void sideEnergyExtra(ByteWriter& w, const JobConfig& c) {
  const Observables& o = c.observables;
  if (!o.k_lr) return;
  if (o.k_lr_counts != KlrCounts::All) {
    w.put<std::uint32_t>(0x6b6c'7263);  // "klrc"
    w.put<std::int32_t>(static_cast<std::int32_t>(o.k_lr_counts));
  }
  if (o.k_lr_energy != KlrEnergy::Total) {
    w.put<std::uint32_t>(0x6b6c'7265);  // "klre"
    w.put<std::int32_t>(static_cast<std::int32_t>(o.k_lr_energy));
  }
}

// ---- The table, in the series' column order.
const std::array kObservables{
    ObservableInfo{"t", nullptr, true, true, "the time of the sample [sqrt(d/g)]", &always,
                   &timeColumns, &sampleTime, -1, 0, nullptr},
    ObservableInfo{"x_top", &Observables::x_top, true, true,
                   "the top: the centre of the highest particle in contact with another or the "
                   "table; 2D x_top, y_top [d]; 3D rho_top [d], phi_top in [-pi, pi] [rad], z_top [d]",
                   &flagged<&Observables::x_top>, &topColumns, &sampleTop, 0, 0, nullptr},
    ObservableInfo{"theta", &Observables::theta, false, true,
                   "3D: the azimuth of the mean horizontal momentum of the mobile particles above "
                   "the plate, the avalanche direction (paper section 6) [rad]",
                   &flagged<&Observables::theta>, &thetaColumns, &sampleTheta, 5, 0, nullptr},
    ObservableInfo{"k_lr", &Observables::k_lr, true, false,
                   "2D: k_l, k_r, the kinetic energy of the mobile particles with x < -1 and x > 1 "
                   "(which ones: observables.k_lr_counts; which energy: observables.k_lr_energy) [m g d]",
                   &flagged<&Observables::k_lr>, &sideEnergyColumns, &sampleSideEnergies, 1, 2,
                   &sideEnergyExtra},
    ObservableInfo{"n_lr", &Observables::n_lr, true, false,
                   "2D: N_l, N_r, the pile's particles in -w/2 < x < -1.5 and 1.5 < x < w/2 [1]",
                   &flagged<&Observables::n_lr>, &sideCountColumns, &sampleSideCounts, 2, 0, nullptr},
    ObservableInfo{"count", &Observables::count, true, true,
                   "the number of particles of the pile (frozen and sleeping ones included) [1]",
                   &flagged<&Observables::count>, &countColumns, &sampleCount, 3, 0, nullptr},
    ObservableInfo{"kinetic_energy", &Observables::kinetic_energy, true, true,
                   "the total kinetic energy of the mobile particles [m g d]",
                   &flagged<&Observables::kinetic_energy>, &energyColumns, &sampleKineticEnergy, 4,
                   0, nullptr},
    ObservableInfo{"kinetic_energy_profile", &Observables::kinetic_energy_profile, true, false,
                   "2D: the kinetic energy of the mobile particles over the table binned along x "
                   "(bins of observables.kinetic_energy_bin), columns ke_bin_0, ... [m g d]",
                   &flagged<&Observables::kinetic_energy_profile>, &profileColumns, &sampleProfile,
                   -1, 1, &profileExtra},
    ObservableInfo{"feeding", nullptr, true, false,
                   "1 while feeding, 0 while paused (scene.feed.pauses) [1]", &pausesOn,
                   &feedingColumns, &sampleFeeding, -1, 0, nullptr},
};

bool recordsAny(const JobConfig& c) {
  for (const ObservableInfo& row : kObservables)
    if (row.flag && c.observables.*row.flag) return true;
  return false;
}

}  // namespace

std::span<const ObservableInfo> observableTable() { return kObservables; }

bool recorded(const ObservableInfo& row, const JobConfig& config) {
  return row.on(config) && (in3D(config) ? row.in_3d : row.in_2d);
}

std::vector<ObservableColumn> seriesColumns(const JobConfig& config) {
  std::vector<ObservableColumn> out;
  if (!recordsAny(config)) return out;
  for (const ObservableInfo& row : kObservables)
    if (recorded(row, config))
      for (ObservableColumn& col : row.columns(config)) out.push_back(std::move(col));
  return out;
}

std::size_t seriesWidth(const JobConfig& config) { return seriesColumns(config).size(); }

// The six flags are the bytes the whole Observables struct had when it held only them; each
// later field is absent at its old behaviour, so that every stored job keeps its fingerprint.
void putObservablesFingerprint(ByteWriter& w, const JobConfig& c) {
  w.put(c.run.transient);
  w.put(c.run.sample_interval);
  for (int slot = 0; slot < 6; ++slot)
    for (const ObservableInfo& row : kObservables)
      if (row.flag_byte == slot) w.put<std::uint8_t>(c.observables.*row.flag);
  for (int rank = 1;; ++rank) {
    bool any = false;
    for (const ObservableInfo& row : kObservables)
      if (row.extra && row.extra_rank == rank) {
        row.extra(w, c);
        any = true;
      }
    if (!any) return;
  }
}

}  // namespace sandpile
