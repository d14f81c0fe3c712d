// Time integrators behind one small interface. A step of the simulation calls
// beforeForces(), then the forces are computed at the resulting state, then afterForces().
// Each integrator is instantiated for the scene once (with or without rotation), so a
// rotation-free scene has no rotation code in the loop.
#pragma once

#include <memory>

#include "sandpile/config.h"
#include "sandpile/particles.h"

namespace sandpile {

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Seeds the history of particles [from, to) from their current forces (e.g. AB2's previous
  // derivative, which makes its first step a forward Euler step).
  virtual void prime(Particles& p, std::size_t from, std::size_t to) const = 0;
  virtual void beforeForces(Particles& p) const = 0;
  virtual void afterForces(Particles& p) const = 0;
  // Particle i has been in free flight, its only force its weight (acceleration -g along y in
  // 2D, along z in 3D), for two steps at least: the history the scheme's own steps leave with
  // its current velocities (the quiet-time jump of effects.sleeping moves it in closed form).
  virtual void seedFreeFlight(Particles& p, std::size_t i, double g) const = 0;
  virtual IntegratorKind kind() const = 0;
  // The per-particle history it reads and writes (the only history Particles allocates).
  virtual IntegratorHistory history() const = 0;
};

// dimension 2 or 3: the same schemes, instantiated for the dimension's coordinates (z and the
// x, y components of ω added in 3D), chosen once per scene.
std::unique_ptr<Integrator> makeIntegrator(IntegratorKind kind, double dt, bool rotation,
                                           int dimension = 2);

}  // namespace sandpile
