// The 2D wall kernel: the contacts of the mobile particles with one flat wall, an immovable
// body; the same laws as particle pairs. One contact at a time (walls are few and short).
#pragma once

#include <vector>

#include "sandpile/config.h"
#include "sandpile/contact_law.h"
#include "sandpile/particles.h"

namespace sandpile::kernels2d {

// The normal from particle i to the wall is -wall.normal; hist holds u_t per particle.
template <class Normal, class Tangential>
void wallForces(const ContactModel<Normal, Tangential>& model, Particles& p, const Wall& wall,
                std::vector<double>& hist) {
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    const double s = (p.x[i] - wall.px) * wall.nx + (p.y[i] - wall.py) * wall.ny;
    const double overlap = p.radius[i] - s;
    if (overlap <= 0) {
      if constexpr (Tangential::active) hist[i] = 0.0;
      continue;
    }
    ContactGeometry g;
    g.nx = -wall.nx;
    g.ny = -wall.ny;
    g.overlap = overlap;
    g.vn = g.nx * p.vx[i] + g.ny * p.vy[i];
    const double fn = model.normal.force(g);
    double cx = fn * g.nx, cy = fn * g.ny;
    if constexpr (Tangential::active) {
      g.vt = -g.ny * p.vx[i] + g.nx * p.vy[i] + p.radius[i] * p.omega[i];
      if constexpr (readsPreviousSlip<Tangential>)
        g.vt_prev = -g.ny * p.vx_prev[i] + g.nx * p.vy_prev[i] + p.radius[i] * p.omega_prev[i];
      const double ft = model.tangential.force(g, fn, hist[i]);
      cx -= ft * g.ny;
      cy += ft * g.nx;
      p.torque[i] += p.radius[i] * ft;
    }
    p.fx[i] += cx;
    p.fy[i] += cy;
  }
}

}  // namespace sandpile::kernels2d
