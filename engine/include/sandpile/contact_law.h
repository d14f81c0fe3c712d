// Contact laws as small value types, composed once per scene into a ContactModel
// (MercuryDPM-style). A law that is switched off is an empty type and compiles away.
//
// Sign conventions (paper §2): n = (x_j - x_i)/|x_j - x_i| points from i to j; the overlap is
// X = r_i + r_j - |x_i - x_j|; the tangent is t = z × n = (-n_y, n_x). The force on i is
// F_n n + F_t t and on j its opposite; the torque on i is r_i F_t and on j r_j F_t
// (r_i n × F_t t = r_i F_t z).
#pragma once

#include <algorithm>
#include <cmath>

namespace sandpile {

// What a law needs to know about one contact, computed once in the contact loop.
struct ContactGeometry {
  double nx, ny;    // unit normal from i to j
  double overlap;   // X > 0
  double vn;        // n·(v_i - v_j): > 0 when approaching
  double vt;        // slip velocity of i's contact point relative to j's along t:
                    // (v_i - v_j)·t + r_i ω_i + r_j ω_j (only filled when the law needs it)
};

// Paper eq. (dem3)-(dem4) without the dashpot: F_n = min(-k_n X, 0).
struct LinearSpring {
  double k_n;
  double force(const ContactGeometry& g) const { return -k_n * g.overlap; }
};

// Paper eq. (dem3)-(dem4): F~ = -k_n X - η_n n·(v_i - v_j), F_n = F~ Θ(-F~): never attractive.
struct LinearSpringDashpot {
  double k_n, eta_n;
  double force(const ContactGeometry& g) const {
    return std::min(-k_n * g.overlap - eta_n * g.vn, 0.0);
  }
};

// Frictionless contacts: no tangential force, no history, no rotation.
struct Frictionless {
  static constexpr bool active = false;
  static constexpr int history_width = 0;
};

// The paper's 2D tangential law read as a clipped Coulomb spring (physics notes §2):
// du_t/dt = -v_t integrated with the step dt, then |k_t u_t| <= μ|F_n| enforced by clipping
// u_t; F_t = k_t u_t. u_t is reset to 0 when the contact opens (done by the contact loop).
struct ClippedCoulombSpring {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  double k_t, mu, dt;
  // Updates the history u_t and returns F_t; the Coulomb coupling shows in the signature.
  double force(const ContactGeometry& g, double normal_force, double& u_t) const {
    const double cap = mu * std::abs(normal_force) / k_t;
    u_t = std::clamp(u_t - g.vt * dt, -cap, cap);
    return k_t * u_t;
  }
};

template <class Normal, class Tangential>
struct ContactModel {
  Normal normal;
  Tangential tangential;
};

}  // namespace sandpile
