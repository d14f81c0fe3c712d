#include "sandpile/initial_pile.h"

#include <cmath>
#include <numbers>

#include "sandpile/rng.h"

namespace sandpile {
Particles makeTable(const SceneConfig& scene) {
  Particles p;
  p.dimension = scene.dimension;
  if (!scene.table) return p;
  if (scene.dimension == 3) {
    // The plate itself is a body of the contact model; the rim is a ring of fixed spheres of
    // diameter 0.8 resting on the plate's edge (centres 0.4 inside it, 0.4 above it), as
    // many as fit touching.
    const double ring = 0.5 * scene.table_width - 0.4;
    const int n = static_cast<int>(std::floor(2 * std::numbers::pi * ring / 0.8 + 1e-9));
    for (int k = 0; k < n; ++k) {
      const double a = 2 * std::numbers::pi * k / n;
      p.addSphere(ring * std::cos(a), ring * std::sin(a), 0.4, 0.4, true);
    }
    return p;
  }
  const int n = static_cast<int>(std::floor(scene.table_width + 1e-9));
  for (int k = 0; k < n; ++k) p.addDisk(-0.5 * (n - 1) + k, 0.0, 0.5, true);
  return p;
}

namespace {

// 3D: a simple cubic lattice filling the cone z - z0 <= slope (R' - rho) over the plate (as
// the LAMMPS peer's in.pile3d_build.lmp), bottom layer clear of the plate, and every site clear
// of the rim spheres: R' = R - 0.8 - radius_max - 0.05.
void fillCone(const JobConfig& config, Particles& p, const CancelToken* cancel) {
  const SceneConfig& s = config.scene;
  Rng rng = makeRng(pileSeed(config), RngStream::Pile);
  const double a = s.pile.lattice_spacing;
  const double half = 0.5 * s.table_width - 0.8 - s.radius_max - 0.05;
  const double z0 = 0.5 * a + 0.05;
  for (int layer = 0;; ++layer) {
    const double z = z0 + layer * a;
    const double reach = half - (z - z0) / s.pile.slope;
    if (reach < 0) break;
    throwIfCancelled(cancel);
    const int k = static_cast<int>(std::floor(reach / a));
    for (int iy = -k; iy <= k; ++iy)
      for (int ix = -k; ix <= k; ++ix) {
        const double x = ix * a, y = iy * a;
        if (x * x + y * y > reach * reach) continue;
        const double r = rng.uniform(s.radius_min, s.radius_max);
        const std::size_t id = p.addSphere(x, y, z, r, false);
        p.vx[id] = rng.uniform(-0.05, 0.05);
        p.vy[id] = rng.uniform(-0.05, 0.05);
        p.vz[id] = rng.uniform(-0.05, 0.05);
      }
  }
}

}  // namespace

SimulationState buildLatticePile(const JobConfig& config, const CancelToken* cancel) {
  const SceneConfig& s = config.scene;
  SimulationState state;
  state.particles = makeTable(s);
  if (!s.initial_pile) return state;
  if (s.dimension == 3) fillCone(config, state.particles, cancel);

  // Hex lattice inside the heap y - y0 <= slope (w/2 - 1 - |x|), bottom row clear of the table.
  Rng rng = makeRng(pileSeed(config), RngStream::Pile);
  const double a = s.pile.lattice_spacing, rowHeight = a * std::sqrt(3.0) / 2;
  const double half = 0.5 * s.table_width - 1.0;
  const double y0 = 0.5 + 0.5 * a + 0.05;
  Particles& p = state.particles;
  for (int row = 0; s.dimension == 2; ++row) {
    const double y = y0 + row * rowHeight;
    const double reach = half - (y - y0) / s.pile.slope;
    if (reach < 0) break;
    throwIfCancelled(cancel);
    const double offset = (row % 2) * 0.5 * a;
    const int k = static_cast<int>(std::floor((reach + offset) / a));
    for (int i = -k; i <= k; ++i) {
      const double x = i * a - offset;
      if (std::abs(x) > reach) continue;
      const double r = rng.uniform(s.radius_min, s.radius_max);
      const std::size_t id = p.addDisk(x, y, r, false);
      // A loose, kicked heap: never an exactly static start.
      p.vx[id] = rng.uniform(-0.05, 0.05);
      p.vy[id] = rng.uniform(-0.05, 0.05);
    }
  }

  JobConfig settle = config;
  settle.scene.effects.feeding = false;
  settle.scene.effects.freezing = false;  // the pile does not depend on it (nor does its key)
  settle.scene.effects.sleeping = false;  // nor on sleeping
  settle.observables = Observables{false, false, false, false, false, false};
  settle.run.transient = 0;
  settle.run.duration = s.pile.settle_time;
  Simulation sim(settle, std::move(state));
  sim.setTiming(false);
  // Step by step, so that a cancellation is seen within one step (the same steps as run()).
  while (!sim.finished()) {
    throwIfCancelled(cancel);
    sim.step();
  }
  return sim.state();
}

SimulationState buildInitialPile(const JobConfig& config, const CancelToken* cancel) {
  return preparePile(config, cancel).state;
}

}  // namespace sandpile
