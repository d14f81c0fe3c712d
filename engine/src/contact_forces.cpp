#include "sandpile/contact_forces.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <utility>

#include "sandpile/contact_law.h"

namespace sandpile {
namespace {

// D = 2: disks in the xy plane, gravity along -y, the scene's walls. D = 3: spheres, gravity
// along -z, the plate (an immovable body filling z <= 0 under the disc of radius plate_radius
// around the z axis; its contact history is wall_history[0]).
template <int D, class Normal, class Tangential>
class ContactForcesOf final : public ContactForces {
 public:
  ContactForcesOf(ContactModel<Normal, Tangential> model, bool gravity, bool avx,
                  double plate_radius = 0)
      : model_(model), gravity_(gravity), avx_(avx), plate_radius_(plate_radius) {}

  int historyWidth() const override { return Tangential::history_width; }

  void compute(Particles& p, NeighbourList& list, const std::vector<Wall>& walls,
               WallHistory& wall_history) const override {
    if constexpr (D == 3) {  // the forces start in the packed rows (pack), not here
      if (candidatesStale(p, list)) selectCandidates(p, list);
      forces3(p, list, wall_history[0]);
    } else {
      resetForces(p);
      pairForces(p, list);
      for (std::size_t w = 0; w < walls.size(); ++w) wallForces(p, walls[w], wall_history[w]);
    }
  }

 private:
  // 2D only: the 3D forces start in the packed rows (pack).
  void resetForces(Particles& p) const {
    const std::size_t n = p.size();
    if (gravity_)
      for (std::size_t i = 0; i < n; ++i) p.fy[i] = -p.mass[i];  // m g, g = 1 along -y
    else
      std::fill(p.fy.begin(), p.fy.end(), 0.0);
    std::fill(p.fx.begin(), p.fx.end(), 0.0);
    if constexpr (Tangential::active) std::fill(p.torque.begin(), p.torque.end(), 0.0);
  }

  // Contact candidates: the pairs of the Verlet list closer than r_i + r_j + margin when they
  // were selected. They are reselected when the list was rebuilt or some particle has moved
  // more than margin/2 since, so every touching pair is a candidate; in a settled w = 80 pile
  // 1547 of 1669 candidates touch (of 2312 listed pairs), so the force loop can treat them
  // all alike, without branching (a candidate out of contact contributes exact zeros, which
  // change no sum, and gets u_t = 0).
  // Candidates keep the list's order: the summation order is that of the sorted list. They are
  // derived state: reselecting at any time gives the same forces, so checkpoints omit them.
  // Measured on the w = 80 pile, settled and fed at T = 2: 0.01 is faster than 0.02 and 0.05
  // (fewer candidates outweigh more frequent reselection); 0.005 is not measurably faster.
  // In 3D (settled w = 30 pile: 7619 candidates at 0.01, 6825 of them touching) 0.004 is a
  // few per cent faster than 0.01 and 0.002 slower.
  static constexpr double kCandidateMargin = D == 3 ? 0.004 : 0.01;  // [d]

  bool candidatesStale(const Particles& p, const NeighbourList& list) const {
    if (candidatesBuild_ != list.builds() || xRef_.size() != p.size()) return true;
    return maxSquaredDisplacement(p, xRef_, yRef_, zRef_) >
           0.25 * kCandidateMargin * kCandidateMargin;
  }

  void selectCandidates(const Particles& p, NeighbourList& list) const {
    const Pair* __restrict pairs = list.pairs().data();
    const std::size_t np = list.pairs().size();
    [[maybe_unused]] double* __restrict hist = list.history().data();
    const double* __restrict x = p.x.data();
    const double* __restrict y = p.y.data();
    [[maybe_unused]] const double* __restrict z = p.z.data();
    const double* __restrict r = p.radius.data();
    candidates_.resize(np);
    std::uint32_t* __restrict out = candidates_.data();
    std::size_t n = 0;
    constexpr int width = Tangential::history_width;
    for (std::size_t k = 0; k < np; ++k) {
      const std::uint32_t i = pairs[k].i, j = pairs[k].j;
      const double dx = x[j] - x[i], dy = y[j] - y[i];
      double d2 = dx * dx + dy * dy;
      if constexpr (D == 3) d2 += (z[j] - z[i]) * (z[j] - z[i]);
      const double reach = r[i] + r[j] + kCandidateMargin;
      const bool near = d2 < reach * reach;
      out[n] = static_cast<std::uint32_t>(k);  // written always, kept by advancing n
      n += near;
      // A pair left out does not touch: u_t = 0 (a multiply, so that no branch is generated).
      if constexpr (Tangential::active)
        for (int c = 0; c < width; ++c) hist[k * width + c] *= static_cast<double>(near);
    }
    candidates_.resize(n);
    xRef_ = p.x;
    yRef_ = p.y;
    if constexpr (D == 3) zRef_ = p.z;
    candidatesBuild_ = list.builds();
  }

  // Forces of all candidates: four at a time in AVX lanes where the CPU has them, then two in
  // SSE2 lanes, then one alone. Every width performs the same IEEE operations on each contact
  // (no FMA), so the results do not depend on the CPU; the sums are scattered in list order.
  void pairForces(Particles& p, NeighbourList& list) const {
    if (candidatesStale(p, list)) selectCandidates(p, list);
    const std::size_t nc = candidates_.size();
    std::size_t c = 0;
    if (avx_) c = contactsAvx(p, list, c, nc);
    c = contacts<Lanes2>(p, list, c, nc, std::make_index_sequence<2>{});
    contacts<double>(p, list, c, nc, std::make_index_sequence<1>{});
  }

  [[gnu::target("avx")]] std::size_t contactsAvx(Particles& p, NeighbourList& list,
                                                 std::size_t c, std::size_t end) const {
    return contacts<Lanes4>(p, list, c, end, std::make_index_sequence<4>{});
  }

  // Candidates [c, end) in groups of W = sizeof...(L) lanes of type V; returns where it
  // stopped (end rounded down to a group).
  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t contacts(Particles& p, NeighbourList& list,
                                                     std::size_t c, std::size_t end,
                                                     std::index_sequence<L...>) const {
    constexpr std::size_t W = sizeof...(L);
    // A local copy of the laws: the compiler then knows the force stores below cannot change
    // their parameters, and keeps them in registers instead of reloading them per contact.
    const ContactModel<Normal, Tangential> model = model_;
    const Pair* __restrict pairs = list.pairs().data();
    [[maybe_unused]] double* __restrict hist = list.history().data();
    const std::uint32_t* __restrict cand = candidates_.data();
    const double* __restrict x = p.x.data();
    const double* __restrict y = p.y.data();
    const double* __restrict vx = p.vx.data();
    const double* __restrict vy = p.vy.data();
    [[maybe_unused]] const double* __restrict om = p.omega.data();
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
      const PairForce<V> f = resolve<V>(
          model,
          {V{(x[j[L]] - x[i[L]])...}, V{(y[j[L]] - y[i[L]])...}, V{(r[i[L]] + r[j[L]])...},
           V{(vx[i[L]] - vx[j[L]])...}, V{(vy[i[L]] - vy[j[L]])...},
           Tangential::active ? V{(r[i[L]] * om[i[L]] + r[j[L]] * om[j[L]])...} : V{}},
          u);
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

  // Relative position and velocity of a touching pair (j relative to i for the position,
  // i relative to j for the velocity), reach = r_i + r_j, spin = r_i ω_i + r_j ω_j.
  template <class T>
  struct PairKinematics {
    T dx, dy, reach, dvx, dvy, spin;
  };
  template <class T>
  struct PairForce {
    T cx, cy, ft;  // force on i (x, y) and the tangential force F_t
  };

  // The contact of one candidate pair (or two in lanes): geometry, then the laws; zero force
  // and u_t = 0 when it does not touch.
  template <class T>
  [[gnu::always_inline]] static PairForce<T> resolve(const ContactModel<Normal, Tangential>& model,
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
      f.ft = model.tangential.force(g, fn, u_t);
      u_t *= touching;  // open contact: u_t = 0 whatever the law leaves (a dashpot would not)
      f.cx -= f.ft * g.ny;
      f.cy += f.ft * g.nx;
    }
    return f;
  }

  // A wall is an immovable body: the normal from particle i to the wall is -wall.normal.
  void wallForces(Particles& p, const Wall& wall, std::vector<double>& hist) const {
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
      const double fn = model_.normal.force(g);
      double cx = fn * g.nx, cy = fn * g.ny;
      if constexpr (Tangential::active) {
        g.vt = -g.ny * p.vx[i] + g.nx * p.vy[i] + p.radius[i] * p.omega[i];
        const double ft = model_.tangential.force(g, fn, hist[i]);
        cx -= ft * g.ny;
        cy += ft * g.nx;
        p.torque[i] += p.radius[i] * ft;
      }
      p.fx[i] += cx;
      p.fy[i] += cy;
    }
  }


  // --- 3D (paper §6) -------------------------------------------------------------------
  // As in 2D: four at a time in AVX lanes where the CPU has them, then two in SSE2 lanes,
  // then one alone, the same IEEE operations on each contact at every width.
  // Per particle, packed once per step so that a contact reads three 32-byte rows per
  // particle instead of ten arrays: (x, y, z, r), (vx, vy, vz, r), (r ωx, r ωy, r ωz, 0); the
  // forces and torques are summed into packed rows (fx, fy, fz, 0), (tx, ty, tz, 0) and
  // unpacked after the loop. Each component gets the same IEEE operations in the same order
  // as when summed in place, so the packing changes no bit.
  struct alignas(32) Row {
    double v[4];
  };

  // Pairs, then the plate, summed into the packed rows.
  void forces3(Particles& p, NeighbourList& list, std::vector<double>& plate_history) const {
    const std::size_t n = p.size();
    pos_.resize(n);
    vel_.resize(n);
    force_.resize(n);
    if constexpr (Tangential::active) {
      spin_.resize(n);
      torque_.resize(n);
    }
    pack(p);
    const std::size_t nc = candidates_.size();
    geometry_.resize(kGeometryColumns * kGeometryBlock);
    if constexpr (Tangential::active) stage_.resize(kStageColumns * kGeometryBlock);
    for (std::size_t b = 0; b < nc; b += kGeometryBlock) {
      const std::size_t e = std::min(nc, b + kGeometryBlock);
      std::size_t c = b;
      if (avx_) c = geometryAvx3(list, c, e, b);
      c = geometry3<Lanes2>(list, c, e, b, std::make_index_sequence<2>{});
      geometry3<double>(list, c, e, b, std::make_index_sequence<1>{});
      if constexpr (Tangential::active) {
        c = b;
        if (avx_) c = trialsAvx3(list, c, e, b);
        c = trials3<Lanes2>(list, c, e, b, std::make_index_sequence<2>{});
        trials3<double>(list, c, e, b, std::make_index_sequence<1>{});
      }
      c = b;
      if (avx_) c = contactsAvx3(list, c, e, b);
      c = contacts3<Lanes2>(list, c, e, b, std::make_index_sequence<2>{});
      contacts3<double>(list, c, e, b, std::make_index_sequence<1>{});
    }
    if (plate_radius_ > 0) plateForces(p, plate_history);
    unpack(p);
  }

  // The rows of this step; the force rows start as gravity and the torque rows as 0 (what
  // resetForces does in 2D: unpack then overwrites every 3D force and torque). Local
  // pointers: the rows' stores cannot then change where the arrays are, and the loops keep
  // them in registers.
  [[gnu::noinline]] void pack(Particles& p) const {
    const std::size_t n = p.size();
    const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
    const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
                 *__restrict vz = p.vz.data(), *__restrict rad = p.radius.data();
    const double* __restrict mass = p.mass.data();
    Row *__restrict pos = pos_.data(), *__restrict vel = vel_.data(),
        *__restrict force = force_.data();
    const double g = gravity_ ? 1.0 : 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      pos[i] = {{x[i], y[i], z[i], rad[i]}};
      vel[i] = {{vx[i], vy[i], vz[i], rad[i]}};  // r here too: the torques need it
      force[i] = {{0.0, 0.0, g > 0 ? -mass[i] : 0.0, 0.0}};  // m g, g = 1 along -z
    }
    if constexpr (Tangential::active) {
      const double *__restrict wx = p.omega_x.data(), *__restrict wy = p.omega_y.data(),
                   *__restrict wz = p.omega.data();
      Row *__restrict spin = spin_.data(), *__restrict torque = torque_.data();
      for (std::size_t i = 0; i < n; ++i) {
        const double r = rad[i];
        spin[i] = {{r * wx[i], r * wy[i], r * wz[i], 0.0}};
        torque[i] = {{0.0, 0.0, 0.0, 0.0}};
      }
    }
  }

  [[gnu::noinline]] void unpack(Particles& p) const {
    const std::size_t n = p.size();
    double *__restrict fx = p.fx.data(), *__restrict fy = p.fy.data(), *__restrict fz = p.fz.data();
    const Row* __restrict force = force_.data();
    for (std::size_t i = 0; i < n; ++i) {
      fx[i] = force[i].v[0];
      fy[i] = force[i].v[1];
      fz[i] = force[i].v[2];
    }
    if constexpr (Tangential::active) {
      double *__restrict tx = p.torque_x.data(), *__restrict ty = p.torque_y.data(),
             *__restrict tz = p.torque.data();
      const Row* __restrict torque = torque_.data();
      for (std::size_t i = 0; i < n; ++i) {
        tx[i] = torque[i].v[0];
        ty[i] = torque[i].v[1];
        tz[i] = torque[i].v[2];
      }
    }
  }

  [[gnu::target("avx")]] std::size_t contactsAvx3(NeighbourList& list, std::size_t c,
                                                  std::size_t end, std::size_t block) const {
    return contacts3<Lanes4>(list, c, end, block, std::make_index_sequence<4>{});
  }
  [[gnu::target("avx")]] std::size_t geometryAvx3(NeighbourList& list, std::size_t c,
                                                  std::size_t end, std::size_t block) const {
    return geometry3<Lanes4>(list, c, end, block, std::make_index_sequence<4>{});
  }
  [[gnu::target("avx")]] std::size_t trialsAvx3(NeighbourList& list, std::size_t c,
                                                std::size_t end, std::size_t block) const {
    return trials3<Lanes4>(list, c, end, block, std::make_index_sequence<4>{});
  }

  // The contact geometry of every candidate, computed in a pass of its own before the forces:
  // its square root and division then stand in no chain with the force sums, and run back to
  // back at the divider's throughput instead of delaying each group's forces by their
  // latency. The candidates go in blocks of kGeometryBlock, geometry then forces, so that the
  // geometry stays in the L1 cache between the two passes. Stored per candidate of the block
  // starting at `block`, one column per quantity: n_x, n_y, n_z, the overlap X and the
  // touching factor (1 or 0). The same IEEE operations as when computed in the force loop, so
  // the split changes no bit.
  static constexpr std::size_t kGeometryColumns = 5;
  static constexpr std::size_t kGeometryBlock = 128;
  // With friction the forces take one more pass per block, for the same reason: the
  // tangential law's trial (trials3: F_n, v_t, F*, |F*|², the cap and the two radii, stored
  // per candidate in kStageColumns), then its limit with the square root and division, and
  // the sums (contacts3).
  static constexpr std::size_t kStageColumns = 11;

  template <class V>
  [[gnu::always_inline]] static V loadLanes(const double* from) {
    if constexpr (std::is_same_v<V, double>) {
      return *from;
    } else {
      V v;
      std::memcpy(&v, from, sizeof(V));
      return v;
    }
  }
  template <class V>
  [[gnu::always_inline]] static void storeLanes(double* to, V v) {
    std::memcpy(to, &v, sizeof(V));
  }

  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t geometry3(NeighbourList& list, std::size_t c,
                                                      std::size_t end, std::size_t block,
                                                      std::index_sequence<L...>) const {
    constexpr std::size_t W = sizeof...(L);
    constexpr std::size_t nc = kGeometryBlock;
    const Row* __restrict pos = pos_.data();
    double* __restrict geo = geometry_.data();
    for (; c + W <= end; c += W) {
      const std::size_t o = c - block;
      const Group<W> at = groupAt(list, c, std::index_sequence<L...>{});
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

  template <class T>
  struct PairForce3 {
    Vec3Of<T> f;   // force on i
    Vec3Of<T> nt;  // n × F_t: the torque on i is r_i n × F_t, on j r_j n × F_t
  };

  template <class V>
  struct Columns {
    V c0, c1, c2, c3;
  };

  // The columns of W rows: component c of row l in lane l of column c.
  template <class V, std::size_t W>
  [[gnu::always_inline]] static Columns<V> columnsOf(const Row* const (&rows)[W]) {
    if constexpr (std::is_same_v<V, Lanes4>) {
      Lanes4 a, b, c, d;
      std::memcpy(&a, rows[0]->v, 32);
      std::memcpy(&b, rows[1]->v, 32);
      std::memcpy(&c, rows[2]->v, 32);
      std::memcpy(&d, rows[3]->v, 32);
      using M = Lanes4Mask;
      const Lanes4 t0 = __builtin_shuffle(a, b, M{0, 4, 2, 6});  // a0 b0 a2 b2
      const Lanes4 t1 = __builtin_shuffle(a, b, M{1, 5, 3, 7});  // a1 b1 a3 b3
      const Lanes4 t2 = __builtin_shuffle(c, d, M{0, 4, 2, 6});
      const Lanes4 t3 = __builtin_shuffle(c, d, M{1, 5, 3, 7});
      return {__builtin_shuffle(t0, t2, M{0, 1, 4, 5}), __builtin_shuffle(t1, t3, M{0, 1, 4, 5}),
              __builtin_shuffle(t0, t2, M{2, 3, 6, 7}), __builtin_shuffle(t1, t3, M{2, 3, 6, 7})};
    } else if constexpr (std::is_same_v<V, Lanes2>) {
      return {V{rows[0]->v[0], rows[1]->v[0]}, V{rows[0]->v[1], rows[1]->v[1]},
              V{rows[0]->v[2], rows[1]->v[2]}, V{rows[0]->v[3], rows[1]->v[3]}};
    } else {
      return {rows[0]->v[0], rows[0]->v[1], rows[0]->v[2], rows[0]->v[3]};
    }
  }

  // Row l of the columns (a, b, c, 0): the transpose of columnsOf.
  template <class V, std::size_t W>
  [[gnu::always_inline]] static void rowsOf(V a, V b, V c, Row (&out)[W]) {
    if constexpr (std::is_same_v<V, Lanes4>) {
      using M = Lanes4Mask;
      const Lanes4 d{};
      const Lanes4 t0 = __builtin_shuffle(a, b, M{0, 4, 2, 6});
      const Lanes4 t1 = __builtin_shuffle(a, b, M{1, 5, 3, 7});
      const Lanes4 t2 = __builtin_shuffle(c, d, M{0, 4, 2, 6});
      const Lanes4 t3 = __builtin_shuffle(c, d, M{1, 5, 3, 7});
      const Lanes4 r0 = __builtin_shuffle(t0, t2, M{0, 1, 4, 5});
      const Lanes4 r1 = __builtin_shuffle(t1, t3, M{0, 1, 4, 5});
      const Lanes4 r2 = __builtin_shuffle(t0, t2, M{2, 3, 6, 7});
      const Lanes4 r3 = __builtin_shuffle(t1, t3, M{2, 3, 6, 7});
      std::memcpy(out[0].v, &r0, 32);
      std::memcpy(out[1].v, &r1, 32);
      std::memcpy(out[2].v, &r2, 32);
      std::memcpy(out[3].v, &r3, 32);
    } else {
      for (std::size_t l = 0; l < W; ++l) out[l] = {{laneOf(a, l), laneOf(b, l), laneOf(c, l), 0.0}};
    }
  }

  // acc += s * row (s = 1: acc += row; s = -1 is not used: subtraction is its own call).
  template <class V>
  [[gnu::always_inline]] static void addRow(Row& acc, const Row& row) {
    if constexpr (std::is_same_v<V, Lanes4>) {
      Lanes4 a, b;
      std::memcpy(&a, acc.v, 32);
      std::memcpy(&b, row.v, 32);
      a = a + b;
      std::memcpy(acc.v, &a, 32);
    } else {
      for (int c = 0; c < 3; ++c) acc.v[c] += row.v[c];
    }
  }
  template <class V>
  [[gnu::always_inline]] static void subRow(Row& acc, const Row& row) {
    if constexpr (std::is_same_v<V, Lanes4>) {
      Lanes4 a, b;
      std::memcpy(&a, acc.v, 32);
      std::memcpy(&b, row.v, 32);
      a = a - b;
      std::memcpy(acc.v, &a, 32);
    } else {
      for (int c = 0; c < 3; ++c) acc.v[c] -= row.v[c];
    }
  }
  template <class V>
  [[gnu::always_inline]] static void addScaledRow(Row& acc, double s, const Row& row) {
    if constexpr (std::is_same_v<V, Lanes4>) {
      Lanes4 a, b;
      std::memcpy(&a, acc.v, 32);
      std::memcpy(&b, row.v, 32);
      a = a + s * b;
      std::memcpy(acc.v, &a, 32);
    } else {
      for (int c = 0; c < 3; ++c) acc.v[c] += s * row.v[c];
    }
  }

  // The candidates c, c + 1, ... of a group of W: list indices k and their pairs (i, j).
  template <std::size_t W>
  struct Group {
    std::uint32_t k[W], i[W], j[W];
  };
  template <std::size_t... L>
  [[gnu::always_inline]] Group<sizeof...(L)> groupAt(const NeighbourList& list, std::size_t c,
                                                     std::index_sequence<L...>) const {
    const Pair* __restrict pairs = list.pairs().data();
    const std::uint32_t* __restrict cand = candidates_.data();
    return {{cand[c + L]...}, {pairs[cand[c + L]].i...}, {pairs[cand[c + L]].j...}};
  }

  // What the first stage of a contact with friction hands the second, with the two radii
  // for the torques; stored in and read from the block's kStageColumns stage columns.
  template <class T>
  struct Stage3 {
    T fn;          // F_n (0 when apart)
    Vec3Of<T> vt;  // the slip velocity
    typename Tangential::template Trial<T> trial;
    T ri, rj;
  };
  template <class V>
  [[gnu::always_inline]] static void storeStage(double* st, std::size_t o, const Stage3<V>& s) {
    constexpr std::size_t nc = kGeometryBlock;
    const V out[kStageColumns] = {s.fn,          s.vt.x,       s.vt.y,         s.vt.z,
                                  s.trial.f.x,   s.trial.f.y,  s.trial.f.z,
                                  s.trial.magnitude2, s.trial.cap, s.ri,   s.rj};
    for (std::size_t q = 0; q < kStageColumns; ++q) storeLanes(st + q * nc + o, out[q]);
  }
  template <class V>
  [[gnu::always_inline]] static Stage3<V> loadStage(const double* st, std::size_t o) {
    constexpr std::size_t nc = kGeometryBlock;
    V in[kStageColumns];
    for (std::size_t q = 0; q < kStageColumns; ++q) in[q] = loadLanes<V>(st + q * nc + o);
    return {in[0], {in[1], in[2], in[3]}, {{in[4], in[5], in[6]}, in[7], in[8]}, in[9], in[10]};
  }

  // The velocities' columns of a group's pairs: v_i - v_j, r_i ω_i + r_j ω_j and the radii.
  template <class V>
  struct PairMotion {
    Vec3Of<V> dv, spin;
    V ri, rj;
  };
  template <class V, std::size_t W>
  [[gnu::always_inline]] PairMotion<V> motionOf(const std::uint32_t (&i)[W],
                                                const std::uint32_t (&j)[W]) const {
    const Row* __restrict vel = vel_.data();
    [[maybe_unused]] const Row* __restrict spin = spin_.data();
    const Row* vi[W];
    const Row* vj[W];
    for (std::size_t l = 0; l < W; ++l) {
      vi[l] = &vel[i[l]];
      vj[l] = &vel[j[l]];
    }
    const Columns<V> Vi = columnsOf<V, W>(vi), Vj = columnsOf<V, W>(vj);
    PairMotion<V> m{{Vi.c0 - Vj.c0, Vi.c1 - Vj.c1, Vi.c2 - Vj.c2}, {}, Vi.c3, Vj.c3};
    if constexpr (Tangential::active) {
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
  [[gnu::always_inline]] static ContactGeometry3Of<V> geometryAt(const double* geo,
                                                                 std::size_t o,
                                                                 const Vec3Of<V>& dv) {
    constexpr std::size_t nc = kGeometryBlock;
    ContactGeometry3Of<V> g;
    g.nx = loadLanes<V>(geo + o);
    g.ny = loadLanes<V>(geo + nc + o);
    g.nz = loadLanes<V>(geo + 2 * nc + o);
    g.overlap = loadLanes<V>(geo + 3 * nc + o);
    g.vn = g.nx * dv.x + g.ny * dv.y + g.nz * dv.z;
    return g;
  }

  // Stage 1 with friction: everything up to the tangential law's trial, into the block's
  // stage columns.
  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t trials3(NeighbourList& list, std::size_t c,
                                                    std::size_t end, std::size_t block,
                                                    std::index_sequence<L...>) const {
    constexpr std::size_t W = sizeof...(L);
    constexpr int hw = Tangential::history_width;
    constexpr std::size_t nc = kGeometryBlock;
    const ContactModel<Normal, Tangential> model = model_;
    const double* __restrict hist = list.history().data();
    const double* __restrict geo = geometry_.data();
    double* __restrict st = stage_.data();
    for (; c + W <= end; c += W) {
      const Group<W> at = groupAt(list, c, std::index_sequence<L...>{});
      const Vec3Of<V> psi{V{hist[at.k[L] * hw]...}, V{hist[at.k[L] * hw + 1]...},
                          V{hist[at.k[L] * hw + 2]...}};
      const PairMotion<V> m = motionOf<V, W>(at.i, at.j);
      const std::size_t o = c - block;
      const ContactGeometry3Of<V> g = geometryAt<V>(geo, o, m.dv);
      Stage3<V> s = trial3<V>(model, g, m.dv, m.spin, loadLanes<V>(geo + 4 * nc + o), psi);
      s.ri = m.ri;
      s.rj = m.rj;
      storeStage(st, o, s);
    }
    return c;
  }

  // The forces of a block's candidates (with friction: stage 2, from the stage columns), summed
  // into the rows in candidate order.
  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t contacts3(NeighbourList& list, std::size_t c,
                                                      std::size_t end, std::size_t block,
                                                      std::index_sequence<L...>) const {
    constexpr std::size_t W = sizeof...(L);
    constexpr int hw = Tangential::history_width;
    constexpr std::size_t nc = kGeometryBlock;
    const ContactModel<Normal, Tangential> model = model_;
    [[maybe_unused]] double* __restrict hist = list.history().data();
    Row* __restrict force = force_.data();
    [[maybe_unused]] Row* __restrict torque = torque_.data();
    const double* __restrict geo = geometry_.data();
    [[maybe_unused]] const double* __restrict st = stage_.data();
    for (; c + W <= end; c += W) {
      const Group<W> at = groupAt(list, c, std::index_sequence<L...>{});
      const auto& k = at.k;
      const auto& i = at.i;
      const auto& j = at.j;
      const std::size_t o = c - block;
      const V touching = loadLanes<V>(geo + 4 * nc + o);
      PairForce3<V> f;
      [[maybe_unused]] Vec3Of<V> psi;
      [[maybe_unused]] V ri, rj;
      if constexpr (Tangential::active) {
        const Stage3<V> s = loadStage<V>(st, o);
        ri = s.ri;
        rj = s.rj;
        f = limit3<V>(model, loadLanes<V>(geo + o), loadLanes<V>(geo + nc + o),
                      loadLanes<V>(geo + 2 * nc + o), s, touching, psi);
      } else {
        const PairMotion<V> m = motionOf<V, W>(i, j);
        Vec3Of<V> none{};
        f = contact3<V>(model, geometryAt<V>(geo, o, m.dv), m.dv, m.spin, touching, none);
      }
      Row fr[W];
      rowsOf<V, W>(f.f.x, f.f.y, f.f.z, fr);
      [[maybe_unused]] Row tr[W];
      if constexpr (Tangential::active) rowsOf<V, W>(f.nt.x, f.nt.y, f.nt.z, tr);
      for (std::size_t l = 0; l < W; ++l) {
        addRow<V>(force[i[l]], fr[l]);
        subRow<V>(force[j[l]], fr[l]);
        if constexpr (Tangential::active) {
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

  // The 3D contact from the normal and the kinematics; zero force and Ψ = 0 when apart. With
  // friction it is trial3 then limit3 (the pair loop runs them in separate passes).
  template <class T>
  [[gnu::always_inline]] static PairForce3<T> contact3(const ContactModel<Normal, Tangential>& model,
                                                       const ContactGeometry3Of<T>& g,
                                                       const Vec3Of<T>& dv, const Vec3Of<T>& spin,
                                                       T touching, Vec3Of<T>& psi) {
    if constexpr (Tangential::active) {
      return limit3<T>(model, g.nx, g.ny, g.nz, trial3<T>(model, g, dv, spin, touching, psi),
                       touching, psi);
    } else {
      const T fn = model.normal.force(g) * touching;
      PairForce3<T> f;
      f.f = {fn * g.nx, fn * g.ny, fn * g.nz};
      return f;
    }
  }

  template <class T>
  [[gnu::always_inline]] static Stage3<T> trial3(const ContactModel<Normal, Tangential>& model,
                                                 const ContactGeometry3Of<T>& g0,
                                                 const Vec3Of<T>& dv, const Vec3Of<T>& spin,
                                                 T touching, Vec3Of<T> psi) {
    ContactGeometry3Of<T> g = g0;
    const T fn = model.normal.force(g) * touching;
    psi = {psi.x * touching, psi.y * touching, psi.z * touching};
    // v_t = dv - vn n + spin × n
    g.vt = {dv.x - g.vn * g.nx + (spin.y * g.nz - spin.z * g.ny),
            dv.y - g.vn * g.ny + (spin.z * g.nx - spin.x * g.nz),
            dv.z - g.vn * g.nz + (spin.x * g.ny - spin.y * g.nx)};
    Stage3<T> s;
    s.fn = fn;
    s.vt = g.vt;
    s.trial = model.tangential.trial(g, fn, psi);
    s.ri = s.rj = T{};  // filled by the caller that stores the stage
    return s;
  }

  template <class T>
  [[gnu::always_inline]] static PairForce3<T> limit3(const ContactModel<Normal, Tangential>& model,
                                                     T nx, T ny, T nz, const Stage3<T>& s,
                                                     T touching, Vec3Of<T>& psi) {
    const Vec3Of<T> ft = model.tangential.limit(s.trial, s.vt, psi);
    psi = {psi.x * touching, psi.y * touching, psi.z * touching};
    return {{s.fn * nx + ft.x, s.fn * ny + ft.y, s.fn * nz + ft.z},
            {ny * ft.z - nz * ft.y, nz * ft.x - nx * ft.z, nx * ft.y - ny * ft.x}};
  }

  // The plate: the normal from particle i to the plate is -z; it is immovable and at rest.
  // A particle touches it when its centre is above the disc (x² + y² <= R²) and z < r.
  // The particles touching it are listed first (Ψ = 0 for the others), then resolved four at
  // a time in AVX lanes, two, then one: the same IEEE operations at every width.
  void plateForces(Particles& p, std::vector<double>& hist) const {
    constexpr std::size_t hw = 3;  // the plate's history is 3 wide whatever the law
    const std::size_t n = p.size();
    const double r2 = plate_radius_ * plate_radius_;
    plateTouching_.resize(n);
    {
      const double *__restrict x = p.x.data(), *__restrict y = p.y.data(),
                   *__restrict z = p.z.data(), *__restrict rad = p.radius.data();
      double* __restrict h = hist.data();
      std::uint32_t* __restrict out = plateTouching_.data();
      std::size_t m = 0;
      for (std::size_t i = p.fixed; i < n; ++i) {
        const bool touching = rad[i] - z[i] > 0 && x[i] * x[i] + y[i] * y[i] <= r2;
        out[m] = static_cast<std::uint32_t>(i);  // written always, kept by advancing m
        m += touching;
        for (std::size_t c = 0; c < hw; ++c) h[i * hw + c] = touching ? h[i * hw + c] : 0.0;
      }
      plateCount_ = m;
    }
    std::size_t c = 0;
    if (avx_) c = plateAvx(hist, c, plateCount_);
    c = plateLanes<Lanes2>(hist, c, plateCount_, std::make_index_sequence<2>{});
    plateLanes<double>(hist, c, plateCount_, std::make_index_sequence<1>{});
  }

  [[gnu::target("avx")]] std::size_t plateAvx(std::vector<double>& hist, std::size_t c,
                                              std::size_t end) const {
    return plateLanes<Lanes4>(hist, c, end, std::make_index_sequence<4>{});
  }

  template <class V, std::size_t... L>
  [[gnu::always_inline]] inline std::size_t plateLanes(std::vector<double>& hist,
                                                       std::size_t c, std::size_t end,
                                                       std::index_sequence<L...>) const {
    constexpr std::size_t W = sizeof...(L);
    constexpr std::size_t hw = 3;
    const ContactModel<Normal, Tangential> model = model_;
    const std::uint32_t* __restrict idx = plateTouching_.data();
    double* __restrict h = hist.data();
    const Row* __restrict pos = pos_.data();
    const Row* __restrict vel = vel_.data();
    [[maybe_unused]] const Row* __restrict spin = spin_.data();
    Row* __restrict force = force_.data();
    [[maybe_unused]] Row* __restrict torque = torque_.data();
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
      const PairForce3<V> f =
          contact3<V>(model, g, {Vi.c0, Vi.c1, Vi.c2}, spinOf, V{} + 1.0, psi);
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

  ContactModel<Normal, Tangential> model_;
  bool gravity_;
  bool avx_;  // four lanes where the CPU has AVX: the same bits, sooner
  double plate_radius_;  // 3D: the plate's radius, 0 without a plate
  mutable std::vector<Row> pos_, vel_, spin_, force_, torque_;  // 3D: packed per particle
  mutable std::vector<double> geometry_;  // 3D: per candidate of a block (geometry3)
  mutable std::vector<double> stage_;     // 3D with friction: per candidate of a block (trials3)
  mutable std::vector<std::uint32_t> plateTouching_;  // 3D: the particles on the plate
  mutable std::size_t plateCount_ = 0;               // (the first plateCount_ of them)
  mutable std::vector<std::uint32_t> candidates_;  // list indices of contact candidates
  mutable std::vector<double> xRef_, yRef_, zRef_; // positions when they were selected
  mutable std::uint64_t candidatesBuild_ = ~0ULL;  // the list build they were selected from
};

// 3D: frictionless or the paper's 3D law (validation refuses the 2D-only hazard law in 3D).
template <class Normal>
std::unique_ptr<ContactForces> withTangential3(Normal normal, const SceneConfig& s, double dt,
                                               bool avx) {
  const bool g = s.effects.gravity;
  const double plate = s.table ? 0.5 * s.table_width : 0.0;
  if (s.effects.friction == FrictionLaw::None)
    return std::make_unique<ContactForcesOf<3, Normal, Frictionless>>(
        ContactModel<Normal, Frictionless>{normal, {}}, g, avx, plate);
  return std::make_unique<ContactForcesOf<3, Normal, ProjectedSpringDashpot>>(
      ContactModel<Normal, ProjectedSpringDashpot>{
          normal, {s.contact.k_t, s.contact.eta_t, s.contact.mu, dt}},
      g, avx, plate);
}

template <class Normal>
std::unique_ptr<ContactForces> withTangential(Normal normal, const SceneConfig& s, double dt,
                                              bool avx) {
  if (s.dimension == 3) return withTangential3(normal, s, dt, avx);
  const bool g = s.effects.gravity;
  switch (s.effects.friction) {
    case FrictionLaw::None:
      return std::make_unique<ContactForcesOf<2, Normal, Frictionless>>(
          ContactModel<Normal, Frictionless>{normal, {}}, g, avx);
    case FrictionLaw::ClippedSpring:
      // Without a tangential dashpot (the paper's 2D law) the dashpot's code is not there.
      if (s.contact.eta_t > 0)
        return std::make_unique<ContactForcesOf<2, Normal, ClippedCoulombSpringDashpot>>(
            ContactModel<Normal, ClippedCoulombSpringDashpot>{
                normal, {s.contact.k_t, s.contact.eta_t, s.contact.mu, dt}},
            g, avx);
      return std::make_unique<ContactForcesOf<2, Normal, ClippedCoulombSpring>>(
          ContactModel<Normal, ClippedCoulombSpring>{
              normal, {s.contact.k_t, s.contact.mu, dt}},
          g, avx);
    case FrictionLaw::LiteralFreeze:  // the hazard law: only when a spec names it
      return std::make_unique<ContactForcesOf<2, Normal, LiteralFreezeSpring>>(
          ContactModel<Normal, LiteralFreezeSpring>{normal, {s.contact.k_t, s.contact.mu, dt}},
          g, avx);
  }
  return nullptr;
}

}  // namespace

std::unique_ptr<ContactForces> makeContactForces(const SceneConfig& s, double dt,
                                                 ContactLanes lanes) {
  const bool avx = lanes == ContactLanes::Widest && __builtin_cpu_supports("avx");
  if (s.effects.normal_damping)
    return withTangential(LinearSpringDashpot{s.contact.k_n, s.contact.eta_n}, s, dt, avx);
  return withTangential(LinearSpring{s.contact.k_n}, s, dt, avx);
}

}  // namespace sandpile
