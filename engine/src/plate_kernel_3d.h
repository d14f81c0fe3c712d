// The 3D plate kernel: the plate is an immovable body at rest filling z <= 0 under the disc of
// radius R around the z axis; the normal from particle i to it is -z. A particle touches it
// when its centre is above the disc (x² + y² <= R²) and z < r. The particles touching it are
// listed first (Ψ = 0 for the others), then resolved in lanes (runInLanes) and summed into the
// rows. Its history is 3 values per particle whatever the law (wall_history[0]).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "contact_3d.h"
#include "lane_rows.h"
#include "rows_3d.h"
#include "sandpile/particles.h"

namespace sandpile::kernels3d {

inline constexpr std::size_t kPlateHistoryWidth = 3;

template <class Normal, class Tangential>
struct PlateKernel {
  ContactModel<Normal, Tangential> model;
  std::vector<double>& hist;
  Workspace& ws;

  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t run(std::size_t c, std::size_t end,
                                                std::index_sequence<L...>) {
    constexpr std::size_t W = sizeof...(L);
    constexpr std::size_t hw = kPlateHistoryWidth;
    const ContactModel<Normal, Tangential> laws = model;
    const std::uint32_t* __restrict idx = ws.plate_touching.data();
    double* __restrict h = hist.data();
    const Row* __restrict pos = ws.pos.data();
    const Row* __restrict vel = ws.vel.data();
    [[maybe_unused]] const Row* __restrict spin = ws.spin.data();
    Row* __restrict force = ws.force.data();
    [[maybe_unused]] Row* __restrict torque = ws.torque.data();
    for (; c + W <= end; c += W) {
      const std::uint32_t i[W] = {idx[c + L]...};
      const Row* const pi[W] = {&pos[i[L]]...};
      const Row* const vi[W] = {&vel[i[L]]...};
      const Columns<V> P = columnsOf<V, W>(pi), Vi = columnsOf<V, W>(vi);
      Vec3Of<V> psi{V{h[i[L] * hw]...}, V{h[i[L] * hw + 1]...}, V{h[i[L] * hw + 2]...}};
      ContactGeometry3Of<V> g{};
      g.nx = V{};
      g.ny = V{};
      g.nz = V{} - 1.0;
      g.overlap = P.c3 - P.c2;  // r - z
      g.vn = -Vi.c2;
      Vec3Of<V> spinOf{};
      if constexpr (Tangential::active) {
        const Row* const si[W] = {&spin[i[L]]...};
        const Columns<V> S = columnsOf<V, W>(si);
        spinOf = {S.c0, S.c1, S.c2};
      }
      const PairForce<V> f = contact<V>(laws, g, {Vi.c0, Vi.c1, Vi.c2}, spinOf, V{} + 1.0, psi);
      Row fr[W];
      rowsOf<V, W>(f.f.x, f.f.y, f.f.z, fr);
      [[maybe_unused]] Row tr[W];
      if constexpr (Tangential::active) rowsOf<V, W>(f.nt.x, f.nt.y, f.nt.z, tr);
      for (std::size_t l = 0; l < W; ++l) {
        addRow<V>(force[i[l]], fr[l]);
        if constexpr (Tangential::active) {
          h[i[l] * hw] = laneOf(psi.x, l);
          h[i[l] * hw + 1] = laneOf(psi.y, l);
          h[i[l] * hw + 2] = laneOf(psi.z, l);
          addScaledRow<V>(torque[i[l]], vel[i[l]].v[3], tr[l]);
        }
      }
    }
    return c;
  }
};

// The plate's forces into the rows (packed already); hist: kPlateHistoryWidth per particle.
template <class Normal, class Tangential>
void plateForces(const ContactModel<Normal, Tangential>& model, const Particles& p,
                 double plate_radius, std::vector<double>& hist, Workspace& ws, bool avx) {
  constexpr std::size_t hw = kPlateHistoryWidth;
  const std::size_t n = p.size();
  const double r2 = plate_radius * plate_radius;
  ws.plate_touching.resize(n);
  std::size_t m = 0;
  {
    const double *__restrict x = p.x.data(), *__restrict y = p.y.data(),
                 *__restrict z = p.z.data(), *__restrict rad = p.radius.data();
    double* __restrict h = hist.data();
    std::uint32_t* __restrict out = ws.plate_touching.data();
    for (std::size_t i = p.fixed; i < n; ++i) {
      const bool touching = rad[i] - z[i] > 0 && x[i] * x[i] + y[i] * y[i] <= r2;
      out[m] = static_cast<std::uint32_t>(i);  // written always, kept by advancing m
      m += touching;
      for (std::size_t c = 0; c < hw; ++c) h[i * hw + c] = touching ? h[i * hw + c] : 0.0;
    }
  }
  PlateKernel<Normal, Tangential> kernel{model, hist, ws};
  runInLanes(kernel, avx, 0, m);
}

}  // namespace sandpile::kernels3d
