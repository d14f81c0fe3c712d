#include "sandpile/integrator.h"

namespace sandpile {
namespace {

// Adams-Bashforth, 2nd order (the paper's integrator, §2), applied to y' = (v, a):
//   x_{n+1} = x_n + dt (3/2 v_n - 1/2 v_{n-1}),  v_{n+1} = v_n + dt (3/2 a_n - 1/2 a_{n-1}),
// with a_n from the forces at (x_n, v_n). Note (physics notes §3): AB2 amplifies an undamped
// oscillation; it is stable here only through the damping of the contact laws.
template <int D, bool Rotation>
class AdamsBashforth2 final : public Integrator {
 public:
  explicit AdamsBashforth2(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::AdamsBashforth2; }
  IntegratorHistory history() const override { return IntegratorHistory::OneStep; }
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
      if constexpr (D == 3) {
        p.vz_prev[i] = p.vz[i];
        p.az_prev[i] = p.fz[i] * p.inv_mass[i];
        if constexpr (Rotation) {
          p.omega_x_prev[i] = p.omega_x[i];
          p.omega_y_prev[i] = p.omega_y[i];
          p.alpha_x_prev[i] = p.torque_x[i] * p.inv_inertia[i];
          p.alpha_y_prev[i] = p.torque_y[i] * p.inv_inertia[i];
        }
      }
    }
  }
  // The previous velocity is the current one plus g dt along gravity; accelerations constant.
  void seedFreeFlight(Particles& p, std::size_t i, double g) const override {
    p.vx_prev[i] = p.vx[i];
    p.ax_prev[i] = 0.0;
    p.vy_prev[i] = D == 3 ? p.vy[i] : p.vy[i] + g * dt_;
    p.ay_prev[i] = D == 3 ? 0.0 : -g;
    if constexpr (Rotation) {
      p.omega_prev[i] = p.omega[i];
      p.alpha_prev[i] = 0.0;
    }
    if constexpr (D == 3) {
      p.vz_prev[i] = p.vz[i] + g * dt_;
      p.az_prev[i] = -g;
      if constexpr (Rotation) {
        p.omega_x_prev[i] = p.omega_x[i];
        p.omega_y_prev[i] = p.omega_y[i];
        p.alpha_x_prev[i] = p.alpha_y_prev[i] = 0.0;
      }
    }
  }
  void beforeForces(Particles&) const override {}
  void afterForces(Particles& p) const override {
    const double c1 = 1.5 * dt_, c0 = 0.5 * dt_;
    const std::size_t from = p.fixed, to = p.size();
    stepCoordinate(from, to, c1, c0, p.x.data(), p.vx.data(), p.vx_prev.data(), p.ax_prev.data(),
                   p.fx.data(), p.inv_mass.data());
    stepCoordinate(from, to, c1, c0, p.y.data(), p.vy.data(), p.vy_prev.data(), p.ay_prev.data(),
                   p.fy.data(), p.inv_mass.data());
    if constexpr (D == 3)
      stepCoordinate(from, to, c1, c0, p.z.data(), p.vz.data(), p.vz_prev.data(),
                     p.az_prev.data(), p.fz.data(), p.inv_mass.data());
    if constexpr (Rotation)
      stepCoordinate(from, to, c1, c0, nullptr, p.omega.data(), p.omega_prev.data(),
                     p.alpha_prev.data(), p.torque.data(), p.inv_inertia.data());
    // A sphere's I is isotropic, so each component of ω obeys I dω/dt = τ on its own.
    if constexpr (D == 3 && Rotation) {
      stepCoordinate(from, to, c1, c0, nullptr, p.omega_x.data(), p.omega_x_prev.data(),
                     p.alpha_x_prev.data(), p.torque_x.data(), p.inv_inertia.data());
      stepCoordinate(from, to, c1, c0, nullptr, p.omega_y.data(), p.omega_y_prev.data(),
                     p.alpha_y_prev.data(), p.torque_y.data(), p.inv_inertia.data());
    }
  }

 private:
  // One coordinate q with velocity v and force f: q += dt(3/2 v - 1/2 v_prev),
  // v += dt(3/2 a - 1/2 a_prev), a = f inv_m (no q for the rotation: its angle is not kept).
  // Restrict parameters, so that the loop vectorises without run-time alias checks; an AVX2
  // clone where the CPU has it (the same IEEE operations, so the same bits).
  [[gnu::target_clones("avx2", "default")]] static void stepCoordinate(
      std::size_t from, std::size_t to, double c1, double c0,
                             double* __restrict q, double* __restrict v, double* __restrict vPrev,
                             double* __restrict aPrev, const double* __restrict f,
                             const double* __restrict invM) {
    if (q)
      for (std::size_t i = from; i < to; ++i) q[i] += c1 * v[i] - c0 * vPrev[i];
    for (std::size_t i = from; i < to; ++i) {
      const double a = f[i] * invM[i];
      vPrev[i] = v[i];
      v[i] += c1 * a - c0 * aPrev[i];
      aPrev[i] = a;
    }
  }

  double dt_;
};

// Adams-Bashforth, 3rd order: y_{n+1} = y_n + dt (23 f_n - 16 f_{n-1} + 5 f_{n-2}) / 12 for
// y = (x, v). Unlike AB2 its stability region contains a stretch of the imaginary axis
// (dt omega < 0.72), so an undamped oscillation such as the 2D tangential spring does not grow.
// Primed like AB2: its first steps use the current derivative for the missing history.
template <int D, bool Rotation>
class AdamsBashforth3 final : public Integrator {
 public:
  explicit AdamsBashforth3(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::AdamsBashforth3; }
  IntegratorHistory history() const override { return IntegratorHistory::TwoSteps; }
  void prime(Particles& p, std::size_t from, std::size_t to) const override {
    for (std::size_t i = std::max(from, p.fixed); i < to; ++i) {
      p.vx_prev[i] = p.vx_prev2[i] = p.vx[i];
      p.vy_prev[i] = p.vy_prev2[i] = p.vy[i];
      p.ax_prev[i] = p.ax_prev2[i] = p.fx[i] * p.inv_mass[i];
      p.ay_prev[i] = p.ay_prev2[i] = p.fy[i] * p.inv_mass[i];
      if constexpr (Rotation) {
        p.omega_prev[i] = p.omega_prev2[i] = p.omega[i];
        p.alpha_prev[i] = p.alpha_prev2[i] = p.torque[i] * p.inv_inertia[i];
      }
      if constexpr (D == 3) {
        p.vz_prev[i] = p.vz_prev2[i] = p.vz[i];
        p.az_prev[i] = p.az_prev2[i] = p.fz[i] * p.inv_mass[i];
        if constexpr (Rotation) {
          p.omega_x_prev[i] = p.omega_x_prev2[i] = p.omega_x[i];
          p.omega_y_prev[i] = p.omega_y_prev2[i] = p.omega_y[i];
          p.alpha_x_prev[i] = p.alpha_x_prev2[i] = p.torque_x[i] * p.inv_inertia[i];
          p.alpha_y_prev[i] = p.alpha_y_prev2[i] = p.torque_y[i] * p.inv_inertia[i];
        }
      }
    }
  }
  // Velocities one and two steps back along gravity; accelerations constant.
  void seedFreeFlight(Particles& p, std::size_t i, double g) const override {
    const double up1 = g * dt_, up2 = 2.0 * g * dt_;
    p.vx_prev[i] = p.vx_prev2[i] = p.vx[i];
    p.ax_prev[i] = p.ax_prev2[i] = 0.0;
    p.vy_prev[i] = D == 3 ? p.vy[i] : p.vy[i] + up1;
    p.vy_prev2[i] = D == 3 ? p.vy[i] : p.vy[i] + up2;
    p.ay_prev[i] = p.ay_prev2[i] = D == 3 ? 0.0 : -g;
    if constexpr (Rotation) {
      p.omega_prev[i] = p.omega_prev2[i] = p.omega[i];
      p.alpha_prev[i] = p.alpha_prev2[i] = 0.0;
    }
    if constexpr (D == 3) {
      p.vz_prev[i] = p.vz[i] + up1;
      p.vz_prev2[i] = p.vz[i] + up2;
      p.az_prev[i] = p.az_prev2[i] = -g;
      if constexpr (Rotation) {
        p.omega_x_prev[i] = p.omega_x_prev2[i] = p.omega_x[i];
        p.omega_y_prev[i] = p.omega_y_prev2[i] = p.omega_y[i];
        p.alpha_x_prev[i] = p.alpha_x_prev2[i] = p.alpha_y_prev[i] = p.alpha_y_prev2[i] = 0.0;
      }
    }
  }
  void beforeForces(Particles&) const override {}
  void afterForces(Particles& p) const override {
    const double c0 = 23.0 / 12.0 * dt_, c1 = -16.0 / 12.0 * dt_, c2 = 5.0 / 12.0 * dt_;
    const std::size_t from = p.fixed, to = p.size();
    stepCoordinate(from, to, c0, c1, c2, p.x.data(), p.vx.data(), p.vx_prev.data(),
                   p.vx_prev2.data(), p.ax_prev.data(), p.ax_prev2.data(), p.fx.data(),
                   p.inv_mass.data());
    stepCoordinate(from, to, c0, c1, c2, p.y.data(), p.vy.data(), p.vy_prev.data(),
                   p.vy_prev2.data(), p.ay_prev.data(), p.ay_prev2.data(), p.fy.data(),
                   p.inv_mass.data());
    if constexpr (D == 3)
      stepCoordinate(from, to, c0, c1, c2, p.z.data(), p.vz.data(), p.vz_prev.data(),
                     p.vz_prev2.data(), p.az_prev.data(), p.az_prev2.data(), p.fz.data(),
                     p.inv_mass.data());
    if constexpr (Rotation)
      stepCoordinate(from, to, c0, c1, c2, nullptr, p.omega.data(), p.omega_prev.data(),
                     p.omega_prev2.data(), p.alpha_prev.data(), p.alpha_prev2.data(),
                     p.torque.data(), p.inv_inertia.data());
    if constexpr (D == 3 && Rotation) {
      stepCoordinate(from, to, c0, c1, c2, nullptr, p.omega_x.data(), p.omega_x_prev.data(),
                     p.omega_x_prev2.data(), p.alpha_x_prev.data(), p.alpha_x_prev2.data(),
                     p.torque_x.data(), p.inv_inertia.data());
      stepCoordinate(from, to, c0, c1, c2, nullptr, p.omega_y.data(), p.omega_y_prev.data(),
                     p.omega_y_prev2.data(), p.alpha_y_prev.data(), p.alpha_y_prev2.data(),
                     p.torque_y.data(), p.inv_inertia.data());
    }
  }

 private:
  static void stepCoordinate(std::size_t from, std::size_t to, double c0, double c1, double c2,
                             double* __restrict q, double* __restrict v, double* __restrict v1,
                             double* __restrict v2, double* __restrict a1, double* __restrict a2,
                             const double* __restrict f, const double* __restrict invM) {
    if (q)
      for (std::size_t i = from; i < to; ++i) q[i] += c0 * v[i] + c1 * v1[i] + c2 * v2[i];
    for (std::size_t i = from; i < to; ++i) {
      const double a = f[i] * invM[i];
      v2[i] = v1[i];
      v1[i] = v[i];
      v[i] += c0 * a + c1 * a1[i] + c2 * a2[i];
      a2[i] = a1[i];
      a1[i] = a;
    }
  }

  double dt_;
};

// Velocity Verlet (kick-drift-kick). Velocity-dependent forces see the half-step velocity,
// as is usual in DEM codes.
template <int D, bool Rotation>
class VelocityVerlet final : public Integrator {
 public:
  explicit VelocityVerlet(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::VelocityVerlet; }
  IntegratorHistory history() const override { return IntegratorHistory::Accelerations; }
  void prime(Particles& p, std::size_t from, std::size_t to) const override {
    for (std::size_t i = std::max(from, p.fixed); i < to; ++i) {
      p.ax_prev[i] = p.fx[i] * p.inv_mass[i];
      p.ay_prev[i] = p.fy[i] * p.inv_mass[i];
      if constexpr (Rotation) p.alpha_prev[i] = p.torque[i] * p.inv_inertia[i];
      if constexpr (D == 3) {
        p.az_prev[i] = p.fz[i] * p.inv_mass[i];
        if constexpr (Rotation) {
          p.alpha_x_prev[i] = p.torque_x[i] * p.inv_inertia[i];
          p.alpha_y_prev[i] = p.torque_y[i] * p.inv_inertia[i];
        }
      }
    }
  }
  // The previous acceleration is the weight's.
  void seedFreeFlight(Particles& p, std::size_t i, double g) const override {
    p.ax_prev[i] = 0.0;
    p.ay_prev[i] = D == 3 ? 0.0 : -g;
    if constexpr (Rotation) p.alpha_prev[i] = 0.0;
    if constexpr (D == 3) {
      p.az_prev[i] = -g;
      if constexpr (Rotation) p.alpha_x_prev[i] = p.alpha_y_prev[i] = 0.0;
    }
  }
  // One loop per coordinate (each element gets the same operations as in one loop over
  // particles, so the same bits), so that each vectorises.
  void beforeForces(Particles& p) const override {
    const double h = dt_, hh = 0.5 * dt_;
    const std::size_t from = p.fixed, to = p.size();
    kickDrift(from, to, hh, h, p.x.data(), p.vx.data(), p.ax_prev.data());
    kickDrift(from, to, hh, h, p.y.data(), p.vy.data(), p.ay_prev.data());
    if constexpr (D == 3) kickDrift(from, to, hh, h, p.z.data(), p.vz.data(), p.az_prev.data());
    if constexpr (Rotation) kickDrift(from, to, hh, h, nullptr, p.omega.data(), p.alpha_prev.data());
    if constexpr (D == 3 && Rotation) {
      kickDrift(from, to, hh, h, nullptr, p.omega_x.data(), p.alpha_x_prev.data());
      kickDrift(from, to, hh, h, nullptr, p.omega_y.data(), p.alpha_y_prev.data());
    }
  }
  void afterForces(Particles& p) const override {
    const double hh = 0.5 * dt_;
    const std::size_t from = p.fixed, to = p.size();
    kick(from, to, hh, p.vx.data(), p.ax_prev.data(), p.fx.data(), p.inv_mass.data());
    kick(from, to, hh, p.vy.data(), p.ay_prev.data(), p.fy.data(), p.inv_mass.data());
    if constexpr (D == 3) kick(from, to, hh, p.vz.data(), p.az_prev.data(), p.fz.data(), p.inv_mass.data());
    if constexpr (Rotation)
      kick(from, to, hh, p.omega.data(), p.alpha_prev.data(), p.torque.data(), p.inv_inertia.data());
    if constexpr (D == 3 && Rotation) {
      kick(from, to, hh, p.omega_x.data(), p.alpha_x_prev.data(), p.torque_x.data(),
           p.inv_inertia.data());
      kick(from, to, hh, p.omega_y.data(), p.alpha_y_prev.data(), p.torque_y.data(),
           p.inv_inertia.data());
    }
  }

 private:
  // Half kick with the previous acceleration, then the drift (no q for a rotation).
  [[gnu::target_clones("avx2", "default")]] static void kickDrift(
      std::size_t from, std::size_t to, double hh, double h, double* __restrict q,
      double* __restrict v, const double* __restrict aPrev) {
    for (std::size_t i = from; i < to; ++i) v[i] += hh * aPrev[i];
    if (q)
      for (std::size_t i = from; i < to; ++i) q[i] += h * v[i];
  }
  // The new acceleration a = f inv_m, kept for the next step, and the second half kick.
  [[gnu::target_clones("avx2", "default")]] static void kick(
      std::size_t from, std::size_t to, double hh, double* __restrict v, double* __restrict aPrev,
      const double* __restrict f, const double* __restrict invM) {
    for (std::size_t i = from; i < to; ++i) {
      aPrev[i] = f[i] * invM[i];
      v[i] += hh * aPrev[i];
    }
  }

  double dt_;
};

// Symplectic (semi-implicit) Euler: v += dt a, then x += dt v. First order, no history.
template <int D, bool Rotation>
class SymplecticEuler final : public Integrator {
 public:
  explicit SymplecticEuler(double dt) : dt_(dt) {}
  IntegratorKind kind() const override { return IntegratorKind::SymplecticEuler; }
  IntegratorHistory history() const override { return IntegratorHistory::None; }
  void prime(Particles&, std::size_t, std::size_t) const override {}
  void seedFreeFlight(Particles&, std::size_t, double) const override {}  // no history
  void beforeForces(Particles&) const override {}
  void afterForces(Particles& p) const override {
    const double h = dt_;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      p.vx[i] += h * p.fx[i] * p.inv_mass[i];
      p.vy[i] += h * p.fy[i] * p.inv_mass[i];
      p.x[i] += h * p.vx[i];
      p.y[i] += h * p.vy[i];
      if constexpr (Rotation) p.omega[i] += h * p.torque[i] * p.inv_inertia[i];
      if constexpr (D == 3) {
        p.vz[i] += h * p.fz[i] * p.inv_mass[i];
        p.z[i] += h * p.vz[i];
        if constexpr (Rotation) {
          p.omega_x[i] += h * p.torque_x[i] * p.inv_inertia[i];
          p.omega_y[i] += h * p.torque_y[i] * p.inv_inertia[i];
        }
      }
    }
  }

 private:
  double dt_;
};

template <template <int, bool> class I, int D>
std::unique_ptr<Integrator> withRotation(double dt, bool rotation) {
  if (rotation) return std::make_unique<I<D, true>>(dt);
  return std::make_unique<I<D, false>>(dt);
}

template <int D>
std::unique_ptr<Integrator> inDimension(IntegratorKind kind, double dt, bool rotation) {
  switch (kind) {
    case IntegratorKind::AdamsBashforth2: return withRotation<AdamsBashforth2, D>(dt, rotation);
    case IntegratorKind::VelocityVerlet: return withRotation<VelocityVerlet, D>(dt, rotation);
    case IntegratorKind::SymplecticEuler: return withRotation<SymplecticEuler, D>(dt, rotation);
    case IntegratorKind::AdamsBashforth3: return withRotation<AdamsBashforth3, D>(dt, rotation);
  }
  return nullptr;
}

}  // namespace

std::unique_ptr<Integrator> makeIntegrator(IntegratorKind kind, double dt, bool rotation,
                                           int dimension) {
  if (dimension == 3) return inDimension<3>(kind, dt, rotation);
  return inDimension<2>(kind, dt, rotation);
}

}  // namespace sandpile
