// The 3D pair kernel (paper §6): the forces of every contact candidate, in blocks of
// kBlock candidates and two or three passes per block, each run in lanes (runInLanes):
//  1. geometry: n, X and the touching factor into the block's geometry columns. Its square
//     root and division then stand in no chain with the force sums and run back to back at
//     the divider's throughput; the block stays in the L1 cache between the passes.
//  2. with friction, trial: F_n, v_t and the tangential law's trial into the block's stage
//     columns (Stage: the law's own types decide the column count).
//  3. forces: the law's limit (square root and division again back to back), the sums into
//     the rows in candidate order, and the new history.
// The same IEEE operations as one pass per contact, so the split changes no bit.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>

#include "contact_3d.h"
#include "lane_rows.h"
#include "rows_3d.h"
#include "sandpile/neighbour_list.h"

namespace sandpile::kernels3d {

inline constexpr std::size_t kBlock = 128;          // candidates per block
inline constexpr std::size_t kGeometryColumns = 5;  // n_x, n_y, n_z, X, touching (1 or 0)

// The candidates c, c + 1, ... of a group of W: list indices k and their pairs (i, j).
template <std::size_t W>
struct Group {
  std::uint32_t k[W], i[W], j[W];
};
// The passes load every array pointer into a local before their loop: their stores (memcpy)
// may alias anything, so a pointer read through a reference would be reloaded per group.
template <std::size_t... L>
[[gnu::always_inline]] inline Group<sizeof...(L)> groupAt(const Pair* __restrict pairs,
                                                          const std::uint32_t* __restrict cand,
                                                          std::size_t c,
                                                          std::index_sequence<L...>) {
  return {{cand[c + L]...}, {pairs[cand[c + L]].i...}, {pairs[cand[c + L]].j...}};
}

// The velocities' columns of a group's pairs: v_i - v_j, r_i ω_i + r_j ω_j and the radii.
template <class V>
struct PairMotion {
  Vec3Of<V> dv, spin;
  V ri, rj;
};
template <class V, bool Friction, std::size_t W>
[[gnu::always_inline]] inline PairMotion<V> motionOf(const Row* __restrict vel,
                                                     [[maybe_unused]] const Row* __restrict spin,
                                                     const std::uint32_t (&i)[W],
                                                     const std::uint32_t (&j)[W]) {
  const Row* vi[W];
  const Row* vj[W];
  for (std::size_t l = 0; l < W; ++l) {
    vi[l] = &vel[i[l]];
    vj[l] = &vel[j[l]];
  }
  const Columns<V> Vi = columnsOf<V, W>(vi), Vj = columnsOf<V, W>(vj);
  PairMotion<V> m{{Vi.c0 - Vj.c0, Vi.c1 - Vj.c1, Vi.c2 - Vj.c2}, {}, Vi.c3, Vj.c3};
  if constexpr (Friction) {
    const Row* si[W];
    const Row* sj[W];
    for (std::size_t l = 0; l < W; ++l) {
      si[l] = &spin[i[l]];
      sj[l] = &spin[j[l]];
    }
    const Columns<V> Si = columnsOf<V, W>(si), Sj = columnsOf<V, W>(sj);
    m.spin = {Si.c0 + Sj.c0, Si.c1 + Sj.c1, Si.c2 + Sj.c2};
  }
  return m;
}

// The geometry of a group from the block's columns, with v_n = n·(v_i - v_j).
template <class V>
[[gnu::always_inline]] inline ContactGeometry3Of<V> geometryAt(const double* geo, std::size_t o,
                                                               const Vec3Of<V>& dv) {
  constexpr std::size_t nc = kBlock;
  ContactGeometry3Of<V> g;
  g.nx = loadLanes<V>(geo + o);
  g.ny = loadLanes<V>(geo + nc + o);
  g.nz = loadLanes<V>(geo + 2 * nc + o);
  g.overlap = loadLanes<V>(geo + 3 * nc + o);
  g.vn = g.nx * dv.x + g.ny * dv.y + g.nz * dv.z;
  return g;
}

// What the three passes share: the laws, the list, the scratch and the block being resolved.
template <class Normal, class Tangential>
struct BlockPass {
  ContactModel<Normal, Tangential> model;
  NeighbourList& list;
  Workspace& ws;
  std::size_t block;  // the block's first candidate
};

// Pass 1.
template <class Normal, class Tangential>
struct GeometryPass : BlockPass<Normal, Tangential> {
  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t run(std::size_t c, std::size_t end,
                                                std::index_sequence<L...>) {
    constexpr std::size_t W = sizeof...(L);
    constexpr std::size_t nc = kBlock;
    const Row* __restrict pos = this->ws.pos.data();
    double* __restrict geo = this->ws.geometry.data();
    const Pair* __restrict pairs = this->list.pairs().data();
    const std::uint32_t* __restrict cand = this->ws.candidates.pairs.data();
    const std::size_t block = this->block;
    for (; c + W <= end; c += W) {
      const std::size_t o = c - block;
      const Group<W> at = groupAt(pairs, cand, c, std::index_sequence<L...>{});
      const Row* const pi[W] = {&pos[at.i[L]]...};
      const Row* const pj[W] = {&pos[at.j[L]]...};
      const Columns<V> Pi = columnsOf<V, W>(pi), Pj = columnsOf<V, W>(pj);
      const V dx = Pj.c0 - Pi.c0, dy = Pj.c1 - Pi.c1, dz = Pj.c2 - Pi.c2, reach = Pi.c3 + Pj.c3;
      const V d2 = dx * dx + dy * dy + dz * dz;
      const V d = sqrtOf(d2);
      const V inv = 1.0 / maxOf(d, V{} + 1e-300);  // coincident centres: no force, no NaN
      storeLanes(geo + o, dx * inv);
      storeLanes(geo + nc + o, dy * inv);
      storeLanes(geo + 2 * nc + o, dz * inv);
      storeLanes(geo + 3 * nc + o, reach - d);
      storeLanes(geo + 4 * nc + o, touchingFactor(d2, reach * reach));
    }
    return c;
  }
};

// Pass 2 (friction): everything up to the tangential law's trial, into the stage columns.
template <class Normal, class Tangential>
struct TrialPass : BlockPass<Normal, Tangential> {
  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t run(std::size_t c, std::size_t end,
                                                std::index_sequence<L...>) {
    constexpr std::size_t W = sizeof...(L);
    constexpr int hw = Tangential::history_width;
    constexpr std::size_t nc = kBlock;
    static_assert(hw == 3, "a 3D tangential law keeps a history vector Ψ");
    const ContactModel<Normal, Tangential> model = this->model;
    const double* __restrict hist = this->list.history().data();
    const double* __restrict geo = this->ws.geometry.data();
    double* __restrict st = this->ws.stage.data();
    const Pair* __restrict pairs = this->list.pairs().data();
    const std::uint32_t* __restrict cand = this->ws.candidates.pairs.data();
    const Row* __restrict vel = this->ws.vel.data();
    const Row* __restrict spin = this->ws.spin.data();
    const std::size_t block = this->block;
    for (; c + W <= end; c += W) {
      const Group<W> at = groupAt(pairs, cand, c, std::index_sequence<L...>{});
      const Vec3Of<V> psi{V{hist[at.k[L] * hw]...}, V{hist[at.k[L] * hw + 1]...},
                          V{hist[at.k[L] * hw + 2]...}};
      const PairMotion<V> m = motionOf<V, true>(vel, spin, at.i, at.j);
      const std::size_t o = c - block;
      const ContactGeometry3Of<V> g = geometryAt<V>(geo, o, m.dv);
      Stage<Tangential, V> s =
          trial<V>(model, g, m.dv, m.spin, loadLanes<V>(geo + 4 * nc + o), psi);
      s.ri = m.ri;
      s.rj = m.rj;
      storeColumns<V, nc>(st, o, s);
    }
    return c;
  }
};

// Pass 3: the forces (with friction: the limit, from the stage columns), summed into the rows
// in candidate order.
template <class Normal, class Tangential>
struct ForcePass : BlockPass<Normal, Tangential> {
  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t run(std::size_t c, std::size_t end,
                                                std::index_sequence<L...>) {
    constexpr std::size_t W = sizeof...(L);
    constexpr bool friction = Tangential::active;
    constexpr int hw = Tangential::history_width;
    constexpr std::size_t nc = kBlock;
    const ContactModel<Normal, Tangential> model = this->model;
    [[maybe_unused]] double* __restrict hist = this->list.history().data();
    Row* __restrict force = this->ws.force.data();
    [[maybe_unused]] Row* __restrict torque = this->ws.torque.data();
    const double* __restrict geo = this->ws.geometry.data();
    [[maybe_unused]] const double* __restrict st = this->ws.stage.data();
    const Pair* __restrict pairs = this->list.pairs().data();
    const std::uint32_t* __restrict cand = this->ws.candidates.pairs.data();
    [[maybe_unused]] const Row* __restrict vel = this->ws.vel.data();
    [[maybe_unused]] const Row* __restrict spin = this->ws.spin.data();
    const std::size_t block = this->block;
    for (; c + W <= end; c += W) {
      const Group<W> at = groupAt(pairs, cand, c, std::index_sequence<L...>{});
      const auto& k = at.k;
      const auto& i = at.i;
      const auto& j = at.j;
      const std::size_t o = c - block;
      const V touching = loadLanes<V>(geo + 4 * nc + o);
      PairForce<V> f;
      [[maybe_unused]] Vec3Of<V> psi;
      [[maybe_unused]] V ri, rj;
      if constexpr (friction) {
        const auto s = loadColumns<V, nc, Stage<Tangential, V>>(st, o);
        ri = s.ri;
        rj = s.rj;
        f = limit<V>(model, loadLanes<V>(geo + o), loadLanes<V>(geo + nc + o),
                     loadLanes<V>(geo + 2 * nc + o), s, touching, psi);
      } else {
        const PairMotion<V> m = motionOf<V, false>(vel, spin, i, j);
        Vec3Of<V> none{};
        f = contact<V>(model, geometryAt<V>(geo, o, m.dv), m.dv, m.spin, touching, none);
      }
      Row fr[W];
      rowsOf<V, W>(f.f.x, f.f.y, f.f.z, fr);
      [[maybe_unused]] Row tr[W];
      if constexpr (friction) rowsOf<V, W>(f.nt.x, f.nt.y, f.nt.z, tr);
      for (std::size_t l = 0; l < W; ++l) {
        addRow<V>(force[i[l]], fr[l]);
        subRow<V>(force[j[l]], fr[l]);
        if constexpr (friction) {
          hist[k[l] * hw] = laneOf(psi.x, l);
          hist[k[l] * hw + 1] = laneOf(psi.y, l);
          hist[k[l] * hw + 2] = laneOf(psi.z, l);
          addScaledRow<V>(torque[i[l]], laneOf(ri, l), tr[l]);
          addScaledRow<V>(torque[j[l]], laneOf(rj, l), tr[l]);
        }
      }
    }
    return c;
  }
};

// Every candidate's forces into the rows (packed already).
template <class Normal, class Tangential>
void pairForces(const ContactModel<Normal, Tangential>& model, NeighbourList& list,
                Workspace& ws, bool avx) {
  const std::size_t nc = ws.candidates.pairs.size();
  ws.geometry.resize(kGeometryColumns * kBlock);
  if constexpr (Tangential::active)
    ws.stage.resize(columnCount<Stage<Tangential, double>, double>() * kBlock);
  for (std::size_t b = 0; b < nc; b += kBlock) {
    const std::size_t e = std::min(nc, b + kBlock);
    const BlockPass<Normal, Tangential> block{model, list, ws, b};
    GeometryPass<Normal, Tangential> geometry{block};
    runInLanes(geometry, avx, b, e);
    if constexpr (Tangential::active) {
      TrialPass<Normal, Tangential> trials{block};
      runInLanes(trials, avx, b, e);
    }
    ForcePass<Normal, Tangential> forces{block};
    runInLanes(forces, avx, b, e);
  }
}

}  // namespace sandpile::kernels3d
