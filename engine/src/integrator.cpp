#include "sandpile/integrator.h"

namespace sandpile {
namespace {

// Adams-Bashforth, 2nd order (the paper's integrator, §2), applied to y' = (v, a):
//   x_{n+1} = x_n + dt (3/2 v_n - 1/2 v_{n-1}),  v_{n+1} = v_n + dt (3/2 a_n - 1/2 a_{n-1}),
// with a_n from the forces at (x_n, v_n). Note (physics notes §3): AB2 amplifies an undamped
// oscillation; it is stable here only through the damping of the contact laws.
template <bool Rotation>
class AdamsBashforth2 final : public Integrator {
 public:
  explicit AdamsBashforth2(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::AdamsBashforth2; }
  void prime(Particles& p, std::size_t from, std::size_t to) const override {
    for (std::size_t i = std::max(from, p.fixed); i < to; ++i) {
      p.vx_prev[i] = p.vx[i];
      p.vy_prev[i] = p.vy[i];
      p.ax_prev[i] = p.fx[i] * p.inv_mass[i];
      p.ay_prev[i] = p.fy[i] * p.inv_mass[i];
      if constexpr (Rotation) {
        p.omega_prev[i] = p.omega[i];
        p.alpha_prev[i] = p.torque[i] * p.inv_inertia[i];
      }
    }
  }
  void beforeForces(Particles&) const override {}
  void afterForces(Particles& p) const override {
    const double h = dt_, c1 = 1.5 * h, c0 = 0.5 * h;
    const std::size_t n = p.size();
    double* __restrict x = p.x.data();
    double* __restrict y = p.y.data();
    double* __restrict vx = p.vx.data();
    double* __restrict vy = p.vy.data();
    double* __restrict vxp = p.vx_prev.data();
    double* __restrict vyp = p.vy_prev.data();
    double* __restrict axp = p.ax_prev.data();
    double* __restrict ayp = p.ay_prev.data();
    const double* __restrict fx = p.fx.data();
    const double* __restrict fy = p.fy.data();
    const double* __restrict im = p.inv_mass.data();
    for (std::size_t i = p.fixed; i < n; ++i) {
      const double ax = fx[i] * im[i], ay = fy[i] * im[i];
      x[i] += c1 * vx[i] - c0 * vxp[i];
      y[i] += c1 * vy[i] - c0 * vyp[i];
      vxp[i] = vx[i];
      vyp[i] = vy[i];
      vx[i] += c1 * ax - c0 * axp[i];
      vy[i] += c1 * ay - c0 * ayp[i];
      axp[i] = ax;
      ayp[i] = ay;
    }
    if constexpr (Rotation) {
      double* __restrict w = p.omega.data();
      double* __restrict wp = p.omega_prev.data();
      double* __restrict alp = p.alpha_prev.data();
      const double* __restrict tq = p.torque.data();
      const double* __restrict ii = p.inv_inertia.data();
      for (std::size_t i = p.fixed; i < n; ++i) {
        const double al = tq[i] * ii[i];
        wp[i] = w[i];
        w[i] += c1 * al - c0 * alp[i];
        alp[i] = al;
      }
    }
  }

 private:
  double dt_;
};

// Velocity Verlet (kick-drift-kick). Velocity-dependent forces see the half-step velocity,
// as is usual in DEM codes.
template <bool Rotation>
class VelocityVerlet final : public Integrator {
 public:
  explicit VelocityVerlet(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::VelocityVerlet; }
  void prime(Particles& p, std::size_t from, std::size_t to) const override {
    for (std::size_t i = std::max(from, p.fixed); i < to; ++i) {
      p.ax_prev[i] = p.fx[i] * p.inv_mass[i];
      p.ay_prev[i] = p.fy[i] * p.inv_mass[i];
      if constexpr (Rotation) p.alpha_prev[i] = p.torque[i] * p.inv_inertia[i];
    }
  }
  void beforeForces(Particles& p) const override {
    const double h = dt_, hh = 0.5 * dt_;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      p.vx[i] += hh * p.ax_prev[i];
      p.vy[i] += hh * p.ay_prev[i];
      p.x[i] += h * p.vx[i];
      p.y[i] += h * p.vy[i];
      if constexpr (Rotation) p.omega[i] += hh * p.alpha_prev[i];
    }
  }
  void afterForces(Particles& p) const override {
    const double hh = 0.5 * dt_;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      p.ax_prev[i] = p.fx[i] * p.inv_mass[i];
      p.ay_prev[i] = p.fy[i] * p.inv_mass[i];
      p.vx[i] += hh * p.ax_prev[i];
      p.vy[i] += hh * p.ay_prev[i];
      if constexpr (Rotation) {
        p.alpha_prev[i] = p.torque[i] * p.inv_inertia[i];
        p.omega[i] += hh * p.alpha_prev[i];
      }
    }
  }

 private:
  double dt_;
};

// Symplectic (semi-implicit) Euler: v += dt a, then x += dt v. First order, no history.
template <bool Rotation>
class SymplecticEuler final : public Integrator {
 public:
  explicit SymplecticEuler(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::SymplecticEuler; }
  void prime(Particles&, std::size_t, std::size_t) const override {}
  void beforeForces(Particles&) const override {}
  void afterForces(Particles& p) const override {
    const double h = dt_;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      p.vx[i] += h * p.fx[i] * p.inv_mass[i];
      p.vy[i] += h * p.fy[i] * p.inv_mass[i];
      p.x[i] += h * p.vx[i];
      p.y[i] += h * p.vy[i];
      if constexpr (Rotation) p.omega[i] += h * p.torque[i] * p.inv_inertia[i];
    }
  }

 private:
  double dt_;
};

template <template <bool> class I>
std::unique_ptr<Integrator> withRotation(double dt, bool rotation) {
  if (rotation) return std::make_unique<I<true>>(dt);
  return std::make_unique<I<false>>(dt);
}

}  // namespace

std::unique_ptr<Integrator> makeIntegrator(IntegratorKind kind, double dt, bool rotation) {
  switch (kind) {
    case IntegratorKind::AdamsBashforth2: return withRotation<AdamsBashforth2>(dt, rotation);
    case IntegratorKind::VelocityVerlet: return withRotation<VelocityVerlet>(dt, rotation);
    case IntegratorKind::SymplecticEuler: return withRotation<SymplecticEuler>(dt, rotation);
  }
  return nullptr;
}

}  // namespace sandpile
