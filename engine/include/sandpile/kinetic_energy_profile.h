// The kinetic-energy time-space profile (paper §4.1, Fig. ts: "the gray scale represents the
// value of kinetic energy of particles at position x"), observables.kinetic_energy_profile:
// at every sample, the kinetic energy (translational + rotational) of the mobile particles
// over the table, binned along x. 2D only.
//
// The bins cover the table [-w/2, w/2] from its left end in steps of
// observables.kinetic_energy_bin = b: bin i is [-w/2 + i b, -w/2 + (i + 1) b), the last one
// closed at w/2 (narrower than b when w is not a multiple of b). A particle with |x| > w/2
// (falling off the table, or below it until removal) is in no bin, so the bins sum to the
// kinetic_energy column less those particles. A particle in flight over the table (a fed grain
// falling) is in its bin. The profile is the series' columns ke_bin_0 .. ke_bin_{n-1}, after
// the other columns [m g d].
#pragma once

#include <cmath>
#include <cstddef>
#include <string>

#include "sandpile/config.h"

namespace sandpile {

// The column name prefix of the profile's bins in the series ("ke_bin_" + index).
inline constexpr const char* kKineticEnergyColumnPrefix = "ke_bin_";
// At most this many bins (validate() refuses a narrower observables.kinetic_energy_bin).
inline constexpr std::size_t kMaxKineticEnergyBins = 2000;

struct KineticEnergyBins {
  double left = 0;       // -w/2 [d]
  double right = 0;      // w/2 [d]
  double width = 1;      // b [d]
  std::size_t count = 0; // n = ceil(w / b), at least 1

  double lower(std::size_t i) const { return left + static_cast<double>(i) * width; }
  double upper(std::size_t i) const { return i + 1 >= count ? right : lower(i + 1); }
  double centre(std::size_t i) const { return 0.5 * (lower(i) + upper(i)); }
  // The bin of x, or count when x is outside [-w/2, w/2] (or not a number).
  std::size_t binOf(double x) const {
    if (!(x >= left && x <= right)) return count;
    const double k = std::floor((x - left) / width);
    return k >= static_cast<double>(count) ? count - 1 : static_cast<std::size_t>(k);
  }
};

// The bins of a scene's table for observables.kinetic_energy_bin (whether the profile is on or
// not). The relative 1e-9 keeps w = 20, b = 0.1 at 200 bins, not 201.
inline KineticEnergyBins kineticEnergyBins(const SceneConfig& scene, const Observables& o) {
  KineticEnergyBins b;
  b.right = 0.5 * scene.table_width;
  b.left = -b.right;
  b.width = o.kinetic_energy_bin;
  const double n = std::ceil(scene.table_width / o.kinetic_energy_bin * (1 - 1e-9));
  // validate() keeps n in [1, kMaxKineticEnergyBins]; an unchecked config gets no more.
  b.count = n >= 1 ? static_cast<std::size_t>(std::fmin(n, kMaxKineticEnergyBins)) : 1;
  return b;
}

inline std::string kineticEnergyColumn(std::size_t i) {
  return kKineticEnergyColumnPrefix + std::to_string(i);
}

}  // namespace sandpile
