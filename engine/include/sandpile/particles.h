// Particle data as flat arrays (structure of arrays). Indices [0, fixed) are immovable
// particles (the table); [fixed, size()) are mobile. Integrator history lives here too, so
// that adding and removing particles keeps every per-particle array in step.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sandpile/byte_stream.h"

namespace sandpile {

struct Particles {
  std::size_t fixed = 0;  // number of immovable particles at the front
  std::vector<double> x, y, vx, vy, omega;         // state [d], [sqrt(g d)], [sqrt(g/d)]
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<double> fx, fy, torque;              // accumulated this step
  // Integrator history: previous velocities and accelerations (AB2) or accelerations (VV).
  std::vector<double> vx_prev, vy_prev, omega_prev, ax_prev, ay_prev, alpha_prev;
  // The step before that (AB3).
  std::vector<double> vx_prev2, vy_prev2, omega_prev2, ax_prev2, ay_prev2, alpha_prev2;
  std::vector<std::uint64_t> id;                   // stable identity, creation order
  std::uint64_t next_id = 0;

  std::size_t size() const { return x.size(); }
  std::size_t mobileCount() const { return size() - fixed; }

  // 2D disk: m = (2r)^2, I = m r^2 / 2 (paper Table 1). An immovable particle has
  // inv_mass = inv_inertia = 0.
  std::size_t addDisk(double x, double y, double r, bool immovable);
  // Keeps particles with keep[i] != 0, preserving order; returns old index -> new index
  // (UINT32_MAX for removed ones).
  std::vector<std::uint32_t> compact(const std::vector<std::uint8_t>& keep);

  double kineticEnergy(std::size_t i) const {
    const double m = mass[i];
    const double inertia = inv_inertia[i] > 0 ? 1.0 / inv_inertia[i] : 0.0;
    return 0.5 * m * (vx[i] * vx[i] + vy[i] * vy[i]) + 0.5 * inertia * omega[i] * omega[i];
  }

  void serialize(ByteWriter& w) const;
  void deserialize(ByteReader& r);

  template <class F>
  void forEachArray(F&& f) {
    for (auto* a : {&x, &y, &vx, &vy, &omega, &radius, &mass, &inv_mass, &inv_inertia, &fx, &fy,
                    &torque, &vx_prev, &vy_prev, &omega_prev, &ax_prev, &ay_prev, &alpha_prev,
                    &vx_prev2, &vy_prev2, &omega_prev2, &ax_prev2, &ay_prev2, &alpha_prev2})
      f(*a);
  }
};

// Largest squared displacement of the mobile particles from reference positions of the same
// particles (for the neighbour-list skin criterion); 0 when there are none.
double maxSquaredDisplacement(const Particles& p, const std::vector<double>& x_ref,
                              const std::vector<double>& y_ref);

}  // namespace sandpile
