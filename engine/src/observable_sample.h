// One sample of the observables (the observable table's sample functions,
// sandpile/observable_table.h): what they read, computed once for all of them (the pile's
// contact flags, on first use), and the row of the series they push to, column by column.
#pragma once

#include <cstdint>
#include <vector>

#include "effects.h"
#include "sandpile/kinetic_energy_profile.h"
#include "sandpile/series.h"

namespace sandpile {

class ObservableSample {
 public:
  // bins and energies: the kinetic-energy profile's bins and its scratch (the profile only).
  ObservableSample(ObservationView& view, const KineticEnergyBins& bins, std::vector<double>& energies)
      : view_(view), bins_(bins), energies_(energies), columns_(view.series().columns()),
        pile_begin_(view.set(ParticleSet::Table).end) {}
  const StateView& view() const { return view_; }
  // The first particle of the pile: frozen and sleeping ones are the pile too.
  std::size_t pileBegin() const { return pile_begin_; }
  // Contact flags (sandpile::contactFlags), computed once per sample.
  const std::vector<std::uint8_t>& inPile();
  const KineticEnergyBins& bins() const { return bins_; }
  std::vector<double>& binEnergies() { return energies_; }
  // The next column's value.
  void push(double value) { columns_[next_++].values.push_back(value); }

 private:
  ObservationView& view_;
  const KineticEnergyBins& bins_;
  std::vector<double>& energies_;
  std::vector<SeriesColumn>& columns_;
  std::size_t pile_begin_;
  std::size_t next_ = 0;
  bool in_pile_ready_ = false;
  std::vector<std::uint8_t> in_pile_;
};

}  // namespace sandpile
