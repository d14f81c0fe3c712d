// One 3D contact (or one per lane) from its geometry and kinematics: the normal law, then the
// tangential law in its two stages (trial, then limit). Shared by the pair and plate kernels.
// With friction the pair kernel runs the stages in separate passes, handing them a Stage,
// whose layout is the law's own types (its Trial<T>), so a new 3D law needs no kernel edit.
#pragma once

#include "sandpile/contact_law.h"

namespace sandpile::kernels3d {

template <class T>
struct PairForce {
  Vec3Of<T> f;   // force on i
  Vec3Of<T> nt;  // n × F_t: the torque on i is r_i n × F_t, on j r_j n × F_t
};

// What the first stage of a contact with friction hands the second, with the two radii for
// the torques.
template <class Tangential, class T>
struct Stage {
  T fn;          // F_n (0 when apart)
  Vec3Of<T> vt;  // the slip velocity
  typename Tangential::template Trial<T> trial;
  T ri, rj;
};

template <class T, class Normal, class Tangential>
[[gnu::always_inline]] inline Stage<Tangential, T> trial(
    const ContactModel<Normal, Tangential>& model, const ContactGeometry3Of<T>& g0,
    const Vec3Of<T>& dv, const Vec3Of<T>& spin, T touching, Vec3Of<T> psi) {
  ContactGeometry3Of<T> g = g0;
  const T fn = model.normal.force(g) * touching;
  psi = {psi.x * touching, psi.y * touching, psi.z * touching};
  // v_t = dv - vn n + spin × n
  g.vt = {dv.x - g.vn * g.nx + (spin.y * g.nz - spin.z * g.ny),
          dv.y - g.vn * g.ny + (spin.z * g.nx - spin.x * g.nz),
          dv.z - g.vn * g.nz + (spin.x * g.ny - spin.y * g.nx)};
  Stage<Tangential, T> s;
  s.fn = fn;
  s.vt = g.vt;
  s.trial = model.tangential.trial(g, fn, psi);
  s.ri = s.rj = T{};  // filled by the caller that stores the stage
  return s;
}

template <class T, class Normal, class Tangential>
[[gnu::always_inline]] inline PairForce<T> limit(const ContactModel<Normal, Tangential>& model,
                                                 T nx, T ny, T nz,
                                                 const Stage<Tangential, T>& s, T touching,
                                                 Vec3Of<T>& psi) {
  const Vec3Of<T> ft = model.tangential.limit(s.trial, s.vt, psi);
  psi = {psi.x * touching, psi.y * touching, psi.z * touching};
  return {{s.fn * nx + ft.x, s.fn * ny + ft.y, s.fn * nz + ft.z},
          {ny * ft.z - nz * ft.y, nz * ft.x - nx * ft.z, nx * ft.y - ny * ft.x}};
}

// The whole contact; zero force and Ψ = 0 when apart.
template <class T, class Normal, class Tangential>
[[gnu::always_inline]] inline PairForce<T> contact(const ContactModel<Normal, Tangential>& model,
                                                   const ContactGeometry3Of<T>& g,
                                                   const Vec3Of<T>& dv, const Vec3Of<T>& spin,
                                                   T touching, Vec3Of<T>& psi) {
  if constexpr (Tangential::active) {
    return limit<T>(model, g.nx, g.ny, g.nz, trial<T>(model, g, dv, spin, touching, psi),
                    touching, psi);
  } else {
    const T fn = model.normal.force(g) * touching;
    PairForce<T> f;
    f.f = {fn * g.nx, fn * g.ny, fn * g.nz};
    return f;
  }
}

}  // namespace sandpile::kernels3d
