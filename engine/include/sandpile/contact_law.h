// Contact laws as small value types, composed once per scene into a ContactModel
// (MercuryDPM-style). A law that is switched off is an empty type and compiles away. Each is
// chosen by its keyword through its row of the law table (contact_law_table.h).
//
// Sign conventions (paper §2): n = (x_j - x_i)/|x_j - x_i| points from i to j; the overlap is
// X = r_i + r_j - |x_i - x_j|; the tangent is t = z × n = (-n_y, n_x). The force on i is
// F_n n + F_t t and on j its opposite; the torque on i is r_i F_t and on j r_j F_t
// (r_i n × F_t t = r_i F_t z).
// 3D (paper §6): the same n and X; the tangential force F_t is a vector in the tangent plane
// and the torque on i is r_i n × F_t, on j r_j n × F_t.
#pragma once

#include "sandpile/lanes.h"

namespace sandpile {

// What a law needs to know about one contact (or two, in lanes), computed once in the
// contact loop.
template <class T>
struct ContactGeometryOf {
  T nx, ny;    // unit normal from i to j
  T overlap;   // X > 0
  T vn;        // n·(v_i - v_j): > 0 when approaching
  T vt;        // slip velocity of i's contact point relative to j's along t:
               // (v_i - v_j)·t + r_i ω_i + r_j ω_j (only filled when the law needs it)
  T vt_prev;   // the same from the particles' velocities of the previous step, along the
               // current t (only filled for a law with previous_slip: readsPreviousSlip)
};
using ContactGeometry = ContactGeometryOf<double>;

// A vector of three components (one contact, or one per lane).
template <class T>
struct Vec3Of {
  T x, y, z;
};

// The 3D contact: the normal part as in 2D, and the slip velocity as a vector.
template <class T>
struct ContactGeometry3Of {
  T nx, ny, nz;  // unit normal from i to j
  T overlap;     // X > 0
  T vn;          // n·(v_i - v_j): > 0 when approaching
  // Tangential slip velocity of i's contact point relative to j's:
  // v_t = (v_i - v_j) - vn n + (r_i ω_i + r_j ω_j) × n (only filled when the law needs it)
  Vec3Of<T> vt;
};

// Paper eq. (dem3)-(dem4) without the dashpot: F_n = -k_n X (never attractive for X > 0).
// The normal laws read only overlap and vn, so they serve both dimensions' geometries.
struct LinearSpring {
  double k_n;
  template <class P> static LinearSpring from(const P& c) { return {c.k_n}; }
  template <class G>
  auto force(const G& g) const { return -k_n * g.overlap; }
};

// Paper eq. (dem3)-(dem4): F~ = -k_n X - η_n n·(v_i - v_j), F_n = F~ Θ(-F~): never attractive.
struct LinearSpringDashpot {
  double k_n, eta_n;
  template <class P> static LinearSpringDashpot from(const P& c) { return {c.k_n, c.eta_n}; }
  template <class G>
  auto force(const G& g) const {
    return minOf(-k_n * g.overlap - eta_n * g.vn, decltype(g.overlap){});
  }
};

// A 2D tangential law that integrates its history by Adams-Bashforth reads the slip of the
// previous step too (ContactGeometryOf::vt_prev, from the integrator's previous velocities);
// the kernels compute it only for such a law.
template <class Law>
constexpr bool readsPreviousSlip = requires { requires Law::previous_slip; };

// A 2D tangential law whose force is not bounded by μ|F_n| gives a force on a candidate out of
// contact; the pair kernel zeroes it there (the capped laws give exact zeros by themselves, so
// their code is unchanged).
template <class Law>
constexpr bool hasNoCap = requires { requires Law::no_cap; };

// Frictionless contacts: no tangential force, no history, no rotation.
struct Frictionless {
  static constexpr bool active = false;
  static constexpr int history_width = 0;
  template <class P> static Frictionless from(const P&, double) { return {}; }
};

// The paper's 2D tangential law read as a clipped Coulomb spring (physics notes §2):
// du_t/dt = -v_t integrated with the step dt, then |k_t u_t| <= μ|F_n| enforced by clipping
// u_t; F_t = k_t u_t. u_t is reset to 0 when the contact opens (done by the contact loop).
struct ClippedCoulombSpring {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  double k_t, mu, dt;
  double mu_over_k_t = mu / k_t;  // resolved once: no division per contact
  template <class P> static ClippedCoulombSpring from(const P& c, double dt) {
    return {c.k_t, c.mu, dt};
  }
  // Updates the history u_t and returns F_t; the Coulomb coupling shows in the signature.
  template <class T>
  T force(const ContactGeometryOf<T>& g, T normal_force, T& u_t) const {
    const T cap = mu_over_k_t * absOf(normal_force);
    u_t = maxOf(minOf(u_t - g.vt * dt, cap), -cap);
    return k_t * u_t;
  }
};

// A HAZARD, for the stability tests only (physics notes §2; docs/model.md "Hazard law"): the
// paper's du_t/dt = -v_t Θ(μ|F_n| - |F_t|) read literally. u_t integrates the slip while the
// spring force is below the Coulomb cap and is frozen (not clipped) from the step it reaches
// it, so the first step of a slide overshoots the cap by k_t|v_t|dt and the frozen force stays
// after the slip reverses: a sliding disk accelerates backwards without bound. Never a default.
struct LiteralFreezeSpring {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  double k_t, mu, dt;
  template <class P> static LiteralFreezeSpring from(const P& c, double dt) {
    return {c.k_t, c.mu, dt};
  }
  template <class T>
  T force(const ContactGeometryOf<T>& g, T normal_force, T& u_t) const {
    // Θ(μ|F_n| - |F_t|) with the F_t of the stored u_t: 1 below the cap, else 0
    // (touchingFactor is the lanes' branch-free a < b).
    const T below = touchingFactor(absOf(k_t * u_t), mu * absOf(normal_force));
    u_t = u_t - g.vt * dt * below;
    return k_t * u_t;
  }
};

// The clipped spring with its history integrated by AB2 like the positions (issue 29, a reading
// beside ClippedCoulombSpring, whose u_t is forward Euler inside the force evaluation): the
// force of step n is the spring u_n of step n, clipped to the cap of this step's F_n,
//   F_t = k_t u_n,  u_n <- clip(u_n, ±μ|F_n|/k_t),
// and the history then advances as the positions do,
//   u_{n+1} = u_n - dt (3/2 v_t,n - 1/2 v_t,n-1),
// with v_t,n-1 from the particles' previous velocities (so it needs run.integrator ab2, whose
// history holds them). A new contact starts at u = 0 with no force in its first step. The
// undamped spring is then AB2's undamped oscillator, which grows (physics notes §3: e^{0.009 t}
// for a disk rolling on the table), where forward Euler inside the force damps it.
struct ClippedCoulombSpringAB2 {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  static constexpr bool previous_slip = true;
  double k_t, mu, dt;
  double mu_over_k_t = mu / k_t;
  double c1 = 1.5 * dt, c0 = 0.5 * dt;
  template <class P> static ClippedCoulombSpringAB2 from(const P& c, double dt) {
    return {c.k_t, c.mu, dt};
  }
  template <class T>
  T force(const ContactGeometryOf<T>& g, T normal_force, T& u_t) const {
    const T cap = mu_over_k_t * absOf(normal_force);
    const T u = maxOf(minOf(u_t, cap), -cap);
    u_t = u - (g.vt * c1 - g.vt_prev * c0);
    return k_t * u;
  }
};

// The paper's Θ rule read as a freeze that knows the sign of the slip (issue 29, a reading
// beside the clipped spring; docs/model.md "Tangential force (2D)"): du_t/dt = -v_t while
// |k_t u_t| < μ|F_n| (the F_t of the stored u_t) or while the slip unwinds the spring
// (u_t v_t > 0, so |u_t| shrinks); frozen otherwise; never clipped; F_t = k_t u_t. As the literal
// reading, the first step of a slide overshoots the cap by k_t|v_t|dt; unlike it, the force
// lets go as soon as the slip reverses, so a sliding disk ends rolling.
struct SignAwareFreezeSpring {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  double k_t, mu, dt;
  template <class P> static SignAwareFreezeSpring from(const P& c, double dt) {
    return {c.k_t, c.mu, dt};
  }
  template <class T>
  T force(const ContactGeometryOf<T>& g, T normal_force, T& u_t) const {
    const T step = -(g.vt * dt);
    // 1 below the cap, or when the step shrinks |u_t| (u_t step < 0); else 0.
    const T below = touchingFactor(absOf(k_t * u_t), mu * absOf(normal_force));
    const T unwinding = touchingFactor(u_t * step, T{});
    u_t = u_t + step * maxOf(below, unwinding);
    return k_t * u_t;
  }
};

// The paper's Θ rule dropped (issue 29, "no clipping"): u_t integrates the slip every step and
// F_t = k_t u_t without any Coulomb limit (μ is not read), a linear tangential spring. A contact
// then never slides; the reading that bounds how much the Coulomb limit matters.
struct UnclippedSpring {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  // No cap: a candidate out of contact (F_n = 0, u_t = 0) would still get -k_t v_t dt, so the
  // kernel masks its force with the contact (hasNoCap).
  static constexpr bool no_cap = true;
  double k_t, dt;
  template <class P> static UnclippedSpring from(const P& c, double dt) { return {c.k_t, dt}; }
  template <class T>
  T force(const ContactGeometryOf<T>& g, T, T& u_t) const {
    u_t = u_t - g.vt * dt;
    return k_t * u_t;
  }
};

// The clipped spring with a tangential dashpot (Table 1's eta_t; 0 in the paper's 2D model,
// where ClippedCoulombSpring is used): the trial force k_t u_t - eta_t v_t is clipped to
// mu|F_n|, and u_t is then set so that the spring and dashpot give the clipped force (as
// LAMMPS' gran/hooke/history does), so the spring never stores more than slip allows.
struct ClippedCoulombSpringDashpot {
  static constexpr bool active = true;
  static constexpr int history_width = 1;
  double k_t, eta_t, mu, dt;
  template <class P> static ClippedCoulombSpringDashpot from(const P& c, double dt) {
    return {c.k_t, c.eta_t, c.mu, dt};
  }
  template <class T>
  T force(const ContactGeometryOf<T>& g, T normal_force, T& u_t) const {
    u_t = u_t - g.vt * dt;
    const T cap = mu * absOf(normal_force);
    const T ft = maxOf(minOf(k_t * u_t - eta_t * g.vt, cap), -cap);
    u_t = (ft + eta_t * g.vt) / k_t;
    return ft;
  }
};

// The paper's 3D tangential law (§6, physics notes §2; docs/model.md "3D tangential law"), as
// LAMMPS' gran/hooke/history: the history Ψ integrates the slip and is projected into the
// current tangent plane every step,
//   Ψ' = Ψ - v_t dt,   Ψ'' = Ψ' - (Ψ'·n) n,
// the trial force F* = k_t Ψ'' - η_t v_t is capped at μ|F_n| along its own direction,
//   F_t = F* min(1, μ|F_n| / |F*|),
// and Ψ = (F_t + η_t v_t)/k_t, so that on slip the spring holds what the cap allows (it is
// rescaled, not reset). Ψ is reset to 0 when the contact opens (done by the contact loop).
struct ProjectedSpringDashpot {
  static constexpr bool active = true;
  static constexpr int history_width = 3;
  double k_t, eta_t, mu, dt;
  template <class P> static ProjectedSpringDashpot from(const P& c, double dt) {
    return {c.k_t, c.eta_t, c.mu, dt};
  }
  // The law in two stages, so that a contact loop can run the square root and division of the
  // second for many contacts back to back: the trial force F* = k_t Ψ'' - η_t v_t with |F*|²
  // and the cap μ|F_n|, then the capped force and the new Ψ.
  template <class T>
  struct Trial {
    Vec3Of<T> f;    // F*
    T magnitude2;   // |F*|²
    T cap;          // μ|F_n|
  };
  template <class T>
  Trial<T> trial(const ContactGeometry3Of<T>& g, T normal_force, const Vec3Of<T>& psi) const {
    T px = psi.x - g.vt.x * dt, py = psi.y - g.vt.y * dt, pz = psi.z - g.vt.z * dt;
    const T along = px * g.nx + py * g.ny + pz * g.nz;
    px = px - along * g.nx;
    py = py - along * g.ny;
    pz = pz - along * g.nz;
    const T fx = k_t * px - eta_t * g.vt.x, fy = k_t * py - eta_t * g.vt.y,
            fz = k_t * pz - eta_t * g.vt.z;
    return {{fx, fy, fz}, fx * fx + fy * fy + fz * fz, mu * absOf(normal_force)};
  }
  template <class T>
  Vec3Of<T> limit(const Trial<T>& t, const Vec3Of<T>& vt, Vec3Of<T>& psi) const {
    const T magnitude = sqrtOf(t.magnitude2);
    const T scale = minOf(T{} + 1.0, t.cap / maxOf(magnitude, T{} + 1e-300));
    const T fx = t.f.x * scale, fy = t.f.y * scale, fz = t.f.z * scale;
    const double inv_k_t = 1.0 / k_t;
    psi = {(fx + eta_t * vt.x) * inv_k_t, (fy + eta_t * vt.y) * inv_k_t,
           (fz + eta_t * vt.z) * inv_k_t};
    return {fx, fy, fz};
  }
  template <class T>
  Vec3Of<T> force(const ContactGeometry3Of<T>& g, T normal_force, Vec3Of<T>& psi) const {
    return limit(trial(g, normal_force, psi), g.vt, psi);
  }
};

// The paper's 3D tangential law as written (§6: "there is no limit on the shear in the
// three-dimensional system"; physics notes §2): the same projected history and capped force
// as ProjectedSpringDashpot, but the shear Ψ is never rescaled on slip,
//   Ψ = Ψ'' = (Ψ - v_t dt) - ((Ψ - v_t dt)·n) n,   F_t = F* min(1, μ|F_n| / |F*|),
// so a sustained slip winds up |Ψ| without bound while |F_t| stays at μ|F_n|, and after the
// slip reverses the force keeps its sign until the stored shear has unwound below the cap.
// An option beside the capped history, never a default. Ψ is reset to 0 when the contact opens.
struct ProjectedSpringDashpotUnbounded {
  static constexpr bool active = true;
  static constexpr int history_width = 3;
  double k_t, eta_t, mu, dt;
  template <class P> static ProjectedSpringDashpotUnbounded from(const P& c, double dt) {
    return {c.k_t, c.eta_t, c.mu, dt};
  }
  template <class T>
  struct Trial {
    Vec3Of<T> f;    // F*
    T magnitude2;   // |F*|²
    T cap;          // μ|F_n|
    Vec3Of<T> psi;  // Ψ'', the new history whatever the cap
  };
  template <class T>
  Trial<T> trial(const ContactGeometry3Of<T>& g, T normal_force, const Vec3Of<T>& psi) const {
    T px = psi.x - g.vt.x * dt, py = psi.y - g.vt.y * dt, pz = psi.z - g.vt.z * dt;
    const T along = px * g.nx + py * g.ny + pz * g.nz;
    px = px - along * g.nx;
    py = py - along * g.ny;
    pz = pz - along * g.nz;
    const T fx = k_t * px - eta_t * g.vt.x, fy = k_t * py - eta_t * g.vt.y,
            fz = k_t * pz - eta_t * g.vt.z;
    return {{fx, fy, fz}, fx * fx + fy * fy + fz * fz, mu * absOf(normal_force), {px, py, pz}};
  }
  template <class T>
  Vec3Of<T> limit(const Trial<T>& t, const Vec3Of<T>&, Vec3Of<T>& psi) const {
    const T magnitude = sqrtOf(t.magnitude2);
    const T scale = minOf(T{} + 1.0, t.cap / maxOf(magnitude, T{} + 1e-300));
    psi = t.psi;
    return {t.f.x * scale, t.f.y * scale, t.f.z * scale};
  }
  template <class T>
  Vec3Of<T> force(const ContactGeometry3Of<T>& g, T normal_force, Vec3Of<T>& psi) const {
    return limit(trial(g, normal_force, psi), g.vt, psi);
  }
};

template <class Normal, class Tangential>
struct ContactModel {
  Normal normal;
  Tangential tangential;
};

}  // namespace sandpile
