// The 2D pair kernel: the forces of every contact candidate, resolved in lanes (runInLanes) and
// scattered in candidate order; and the start of a 2D step's forces (gravity, zero torque).
// A template over the contact model: a law that is switched off (Frictionless) has no code here.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>

#include "contact_candidates.h"
#include "lane_rows.h"
#include "sandpile/contact_law.h"
#include "sandpile/neighbour_list.h"
#include "sandpile/particles.h"

namespace sandpile::kernels2d {

// The forces of a 2D step start as the weight m g (g = 1 along -y) and zero torque.
template <class Tangential>
void resetForces(Particles& p, bool gravity) {
  const std::size_t n = p.size();
  if (gravity)
    for (std::size_t i = 0; i < n; ++i) p.fy[i] = -p.mass[i];
  else
    std::fill(p.fy.begin(), p.fy.end(), 0.0);
  std::fill(p.fx.begin(), p.fx.end(), 0.0);
  if constexpr (Tangential::active) std::fill(p.torque.begin(), p.torque.end(), 0.0);
}

// Relative position and velocity of a candidate pair (j relative to i for the position, i
// relative to j for the velocity), reach = r_i + r_j, spin = r_i ω_i + r_j ω_j.
// With a law that reads the previous step's slip (readsPreviousSlip), the same velocities of
// the previous step too (the integrator's vx_prev, vy_prev, omega_prev).
template <class T>
struct PairKinematics {
  T dx, dy, reach, dvx, dvy, spin;
  T dvx_prev{}, dvy_prev{}, spin_prev{};
};
template <class T>
struct PairForce {
  T cx, cy, ft;  // force on i (x, y) and the tangential force F_t
};

// The contact of one candidate pair (or one per lane): geometry, then the laws; zero force
// and u_t = 0 when it does not touch.
template <class T, class Normal, class Tangential>
[[gnu::always_inline]] inline PairForce<T> resolve(const ContactModel<Normal, Tangential>& model,
                                                   const PairKinematics<T>& k, T& u_t) {
  const T d2 = k.dx * k.dx + k.dy * k.dy;
  const T touching = touchingFactor(d2, k.reach * k.reach);  // 1 or 0
  const T d = sqrtOf(d2);
  // Coincident centres (never made by the feeder) give no direction: no force rather than
  // NaN, and the watchdog's overlap check stops the run with a diagnostic.
  const T inv = 1.0 / maxOf(d, T{} + 1e-300);
  ContactGeometryOf<T> g;
  g.nx = k.dx * inv;
  g.ny = k.dy * inv;
  g.overlap = k.reach - d;
  g.vn = g.nx * k.dvx + g.ny * k.dvy;
  const T fn = model.normal.force(g) * touching;
  if constexpr (Tangential::active) u_t *= touching;
  PairForce<T> f{fn * g.nx, fn * g.ny, T{}};
  if constexpr (Tangential::active) {
    g.vt = -g.ny * k.dvx + g.nx * k.dvy + k.spin;
    if constexpr (readsPreviousSlip<Tangential>)
      g.vt_prev = -g.ny * k.dvx_prev + g.nx * k.dvy_prev + k.spin_prev;
    f.ft = model.tangential.force(g, fn, u_t);
    if constexpr (hasNoCap<Tangential>) f.ft = f.ft * touching;
    u_t *= touching;  // open contact: u_t = 0 whatever the law leaves (a dashpot would not)
    f.cx -= f.ft * g.ny;
    f.cy += f.ft * g.nx;
  }
  return f;
}

// The candidates' forces; a kernel for runInLanes. 2D laws keep one value of history per
// contact (u_t).
template <class Normal, class Tangential>
struct PairKernel {
  static_assert(!Tangential::active || Tangential::history_width == 1,
                "a 2D tangential law keeps one value of history (u_t)");
  ContactModel<Normal, Tangential> model;
  Particles& p;
  NeighbourList& list;
  const ContactCandidates& candidates;

  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t run(std::size_t c, std::size_t end,
                                                std::index_sequence<L...>) {
    constexpr std::size_t W = sizeof...(L);
    // A local copy of the laws: the compiler then knows the force stores below cannot change
    // their parameters, and keeps them in registers instead of reloading them per contact.
    const ContactModel<Normal, Tangential> laws = model;
    const Pair* __restrict pairs = list.pairs().data();
    [[maybe_unused]] double* __restrict hist = list.history().data();
    const std::uint32_t* __restrict cand = candidates.pairs.data();
    const double* __restrict x = p.x.data();
    const double* __restrict y = p.y.data();
    const double* __restrict vx = p.vx.data();
    const double* __restrict vy = p.vy.data();
    [[maybe_unused]] const double* __restrict om = p.omega.data();
    // The previous step's velocities: only a law that reads them touches them.
    [[maybe_unused]] const double* __restrict vxp = p.vx_prev.data();
    [[maybe_unused]] const double* __restrict vyp = p.vy_prev.data();
    [[maybe_unused]] const double* __restrict omp = p.omega_prev.data();
    const double* __restrict r = p.radius.data();
    double* __restrict fx = p.fx.data();
    double* __restrict fy = p.fy.data();
    [[maybe_unused]] double* __restrict tq = p.torque.data();
    for (; c + W <= end; c += W) {
      const std::uint32_t k[W] = {cand[c + L]...};
      const std::uint32_t i[W] = {pairs[k[L]].i...};
      const std::uint32_t j[W] = {pairs[k[L]].j...};
      V u{};
      if constexpr (Tangential::active) u = V{hist[k[L]]...};
      PairKinematics<V> kin{V{(x[j[L]] - x[i[L]])...}, V{(y[j[L]] - y[i[L]])...}, V{(r[i[L]] + r[j[L]])...},
                            V{(vx[i[L]] - vx[j[L]])...}, V{(vy[i[L]] - vy[j[L]])...},
                            Tangential::active ? V{(r[i[L]] * om[i[L]] + r[j[L]] * om[j[L]])...} : V{}};
      if constexpr (readsPreviousSlip<Tangential>) {
        kin.dvx_prev = V{(vxp[i[L]] - vxp[j[L]])...};
        kin.dvy_prev = V{(vyp[i[L]] - vyp[j[L]])...};
        kin.spin_prev = V{(r[i[L]] * omp[i[L]] + r[j[L]] * omp[j[L]])...};
      }
      const PairForce<V> f = resolve<V>(laws, kin, u);
      for (std::size_t l = 0; l < W; ++l) {
        // Newton's third law: i gets the force, j its opposite; both get the torque r F_t.
        const double cx = laneOf(f.cx, l), cy = laneOf(f.cy, l);
        fx[i[l]] += cx;
        fy[i[l]] += cy;
        fx[j[l]] -= cx;
        fy[j[l]] -= cy;
        if constexpr (Tangential::active) {
          hist[k[l]] = laneOf(u, l);
          const double ft = laneOf(f.ft, l);
          tq[i[l]] += r[i[l]] * ft;
          tq[j[l]] += r[j[l]] * ft;
        }
      }
    }
    return c;
  }
};

template <class Normal, class Tangential>
void pairForces(const ContactModel<Normal, Tangential>& model, Particles& p, NeighbourList& list,
                const ContactCandidates& candidates, bool avx) {
  PairKernel<Normal, Tangential> kernel{model, p, list, candidates};
  runInLanes(kernel, avx, 0, candidates.pairs.size());
}

}  // namespace sandpile::kernels2d
