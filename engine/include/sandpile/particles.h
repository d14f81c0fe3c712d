// Particle data as flat arrays (structure of arrays). Indices [0, fixed) are immovable
// particles (the table); [fixed, size()) are mobile. Integrator history lives here too, so
// that adding and removing particles keeps every per-particle array in step; only the history
// the scene's integrator reads is allocated (history, setHistory).
//
// One container for both dimensions (docs/model.md "Dimension"): 2D disks move in the xy
// plane (gravity along -y) and spin about z (omega, torque); 3D spheres add z, vz, fz and the
// x and y components of the angular velocity and torque (gravity along -z). The 3D-only
// arrays are empty in 2D, so a 2D scene neither stores nor touches them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sandpile/byte_stream.h"

namespace sandpile {

// The integrator history a scheme keeps per particle, each level including the ones before:
// none (symplectic Euler), the previous accelerations (velocity Verlet), the previous
// velocities too (AB2), and the step before that (AB3). Arrays above the level stay empty.
enum class IntegratorHistory { None, Accelerations, OneStep, TwoSteps };

struct Particles {
  int dimension = 2;       // 2: disks, 3: spheres (set before the first particle is added)
  std::size_t fixed = 0;  // number of immovable particles at the front
  std::vector<double> x, y, vx, vy, omega;         // state [d], [sqrt(g d)], [sqrt(g/d)]
  // omega and torque are the z components; 3D only: the other components and z.
  std::vector<double> z, vz, omega_x, omega_y, fz, torque_x, torque_y;
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<double> fx, fy, torque;              // accumulated this step
  // Integrator history: previous velocities and accelerations (AB2) or accelerations (VV).
  std::vector<double> vx_prev, vy_prev, omega_prev, ax_prev, ay_prev, alpha_prev;
  // The step before that (AB3).
  std::vector<double> vx_prev2, vy_prev2, omega_prev2, ax_prev2, ay_prev2, alpha_prev2;
  // The same histories of the 3D-only components.
  std::vector<double> vz_prev, omega_x_prev, omega_y_prev, az_prev, alpha_x_prev, alpha_y_prev;
  std::vector<double> vz_prev2, omega_x_prev2, omega_y_prev2, az_prev2, alpha_x_prev2,
      alpha_y_prev2;
  // The sleeping effect's per-particle state (scene.effects.sleeping; unallocated otherwise,
  // and written by that effect's checkpoint section, not by serialize()): the consecutive rest
  // checks of an awake particle, and a sleeper's reference force (NaN until it is taken).
  std::vector<double> rest_checks, fx_ref, fy_ref, fz_ref;
  bool sleep_state = false;
  // With scene.sleeping.force_steps 2: a sleeper's force at the step before (NaN: none yet).
  std::vector<double> fx_last, fy_last, fz_last;
  bool sleep_last = false;
  std::vector<std::uint64_t> id;                   // stable identity, creation order
  std::uint64_t next_id = 0;
  // The history arrays allocated (all of them until a simulation chooses its integrator).
  IntegratorHistory history = IntegratorHistory::TwoSteps;

  // Allocates (zeroed) the history arrays of `level` and frees the others.
  void setHistory(IntegratorHistory level);
  // Particle i brought to rest: its velocities, angular velocities and integrator history
  // zeroed (the state of a particle that has been at rest in equilibrium).
  void stop(std::size_t i);
  // Allocates (rest_checks 0, references NaN) the sleeping effect's arrays; with last_force,
  // the last-step forces too (NaN).
  void setSleepState(bool last_force = false);

  std::size_t size() const { return x.size(); }
  std::size_t mobileCount() const { return size() - fixed; }

  // 2D disk: m = (2r)^2, I = m r^2 / 2 (paper Table 1). An immovable particle has
  // inv_mass = inv_inertia = 0.
  std::size_t addDisk(double x, double y, double r, bool immovable);
  // 3D sphere: m = (2r)^3, I = 2 m r^2 / 5 (paper §6); requires dimension == 3.
  std::size_t addSphere(double x, double y, double z, double r, bool immovable);
  // Keeps particles with keep[i] != 0, preserving order; returns old index -> new index
  // (UINT32_MAX for removed ones).
  std::vector<std::uint32_t> compact(const std::vector<std::uint8_t>& keep);
  // Reorders every per-particle array (histories and ids included) so that new index k holds
  // old particle order[k], and makes the first new_fixed of them the fixed prefix; returns
  // old index -> new index. Used by freezing (docs/model.md "Freezing").
  std::vector<std::uint32_t> permute(const std::vector<std::uint32_t>& order, std::size_t new_fixed);

  // Translational plus rotational kinetic energy of particle i in dimension D.
  template <int D = 2>
  double kineticEnergy(std::size_t i) const {
    const double m = mass[i];
    const double inertia = inv_inertia[i] > 0 ? 1.0 / inv_inertia[i] : 0.0;
    if constexpr (D == 3)
      return 0.5 * m * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]) +
             0.5 * inertia *
                 (omega_x[i] * omega_x[i] + omega_y[i] * omega_y[i] + omega[i] * omega[i]);
    return 0.5 * m * (vx[i] * vx[i] + vy[i] * vy[i]) + 0.5 * inertia * omega[i] * omega[i];
  }

  // Translational kinetic energy m v^2/2 of particle i (2D; the rotation left out).
  double translationalEnergy(std::size_t i) const {
    return 0.5 * mass[i] * (vx[i] * vx[i] + vy[i] * vy[i]);
  }

  void serialize(ByteWriter& w) const;
  void deserialize(ByteReader& r);

  // Every per-particle array of the dimension in the serialized order, each with the history
  // level that needs it (None: always allocated).
  template <class F>
  void forEachArrayWithLevel(F&& f) {
    using H = IntegratorHistory;
    for (auto* a : {&x, &y, &vx, &vy, &omega, &radius, &mass, &inv_mass, &inv_inertia, &fx, &fy,
                    &torque})
      f(*a, H::None);
    for (auto* a : {&vx_prev, &vy_prev, &omega_prev}) f(*a, H::OneStep);
    for (auto* a : {&ax_prev, &ay_prev, &alpha_prev}) f(*a, H::Accelerations);
    for (auto* a : {&vx_prev2, &vy_prev2, &omega_prev2, &ax_prev2, &ay_prev2, &alpha_prev2})
      f(*a, H::TwoSteps);
    if (dimension != 3) return;
    for (auto* a : {&z, &vz, &omega_x, &omega_y, &fz, &torque_x, &torque_y}) f(*a, H::None);
    for (auto* a : {&vz_prev, &omega_x_prev, &omega_y_prev}) f(*a, H::OneStep);
    for (auto* a : {&az_prev, &alpha_x_prev, &alpha_y_prev}) f(*a, H::Accelerations);
    for (auto* a : {&vz_prev2, &omega_x_prev2, &omega_y_prev2, &az_prev2, &alpha_x_prev2,
                    &alpha_y_prev2})
      f(*a, H::TwoSteps);
  }
  // The sleeping effect's arrays, when allocated (fz_ref: 3D only).
  template <class F>
  void forEachSleepArray(F&& f) {
    if (!sleep_state) return;
    for (auto* a : {&rest_checks, &fx_ref, &fy_ref}) f(*a);
    if (dimension == 3) f(fz_ref);
    if (!sleep_last) return;
    for (auto* a : {&fx_last, &fy_last}) f(*a);
    if (dimension == 3) f(fz_last);
  }
  // The allocated per-particle arrays (those of the dimension and the history level, and the
  // sleeping effect's).
  template <class F>
  void forEachArray(F&& f) {
    forEachArrayWithLevel([&](std::vector<double>& a, IntegratorHistory level) {
      if (level <= history) f(a);
    });
    forEachSleepArray(f);
  }
};

// Largest squared displacement of the mobile particles from reference positions of the same
// particles (for the neighbour-list skin criterion); 0 when there are none. z_ref is used
// (and must be filled) only in 3D.
double maxSquaredDisplacement(const Particles& p, const std::vector<double>& x_ref,
                              const std::vector<double>& y_ref,
                              const std::vector<double>& z_ref);

}  // namespace sandpile
