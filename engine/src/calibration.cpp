#include "sandpile/calibration.h"
#include "sandpile/contact_law_table.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "sandpile/simulation.h"

namespace sandpile {
namespace {

struct Collision {
  double restitution, contact_time;
};

// Head-on collision along y (3D: z) at closing speed 1 (no gravity, no friction effects:
// head-on), the contact starting `onset` (in [0, 1)) of a step after a step boundary. The
// fixed target is a table disk in 2D and the plate in 3D.
Collision collide(const JobConfig& scene, double dt, bool fixedTarget, double onset,
                  const CancelToken* cancel) {
  JobConfig c = scene;
  c.run.dt = dt;
  c.run.transient = 0;
  c.run.duration = 1.0;
  c.scene.effects.gravity = false;
  c.scene.effects.feeding = false;
  c.scene.effects.removal = false;
  c.scene.walls.clear();
  c.observables = Observables{false, false, false, false, false};
  SimulationState s;
  const double v = fixedTarget ? 1.0 : 0.5;
  const double gap = (10.0 + onset) * dt;  // closing speed 1: touches after 10 + onset steps
  const bool sphere = c.scene.dimension == 3;
  s.particles.dimension = c.scene.dimension;
  if (sphere) c.scene.table = fixedTarget;  // 3D: the plate (its surface z = 0) is the target
  // 3D: a ghost "target" at z = -0.5 stands for the plate's surface, so that the gap reads the
  // same as in 2D; it is a free sphere far from everything in the fixed-target case.
  if (sphere) {
    const std::size_t target = s.particles.addSphere(fixedTarget ? 100.0 : 0.0, 0, 0, 0.5, false);
    if (!fixedTarget) s.particles.vz[target] = v;
    const std::size_t mover = s.particles.addSphere(0, 0, (fixedTarget ? 0.5 : 1.0) + gap, 0.5, false);
    s.particles.vz[mover] = -v;
  } else if (fixedTarget) {
    s.particles.addDisk(0, 0, 0.5, true);
  } else {
    const std::size_t target = s.particles.addDisk(0, 0, 0.5, false);
    s.particles.vy[target] = v;
  }
  if (!sphere) {
    const std::size_t mover = s.particles.addDisk(0, 1.0 + gap, 0.5, false);
    s.particles.vy[mover] = -v;
  }
  Simulation sim(c, std::move(s));
  sim.setTiming(false);
  const Particles& p = sim.particles();
  // The coordinate along the collision, and the target's (the plate's surface sits at the
  // position of a diameter-1 disk's centre 0.5 below it).
  const std::vector<double>& q = sphere ? p.z : p.y;
  const std::vector<double>& vq = sphere ? p.vz : p.vy;
  const bool plate = sphere && fixedTarget;
  auto target = [&] { return plate ? -0.5 : q[0]; };
  auto targetSpeed = [&] { return plate ? 0.0 : vq[0]; };
  // The contact lasts while the normal force is non-zero: the overlap outlives it, since the
  // cut-off (paper eq. dem3) ends the force while the disks still overlap and separate.
  const bool damping = lawInfo(c.scene.contact.normal).damped;
  auto pushing = [&] {
    const double overlap = 1.0 - (q[1] - target());
    const double approach = targetSpeed() - vq[1];  // n·(v_i - v_j) with i the upper disk
    return overlap > 0 &&
           -c.scene.contact.k_n * overlap - (damping ? c.scene.contact.eta_n * approach : 0.0) < 0;
  };
  std::uint64_t first = 0, forceEnd = 0;
  bool touched = false;
  const std::uint64_t maxSteps = static_cast<std::uint64_t>(10.0 / dt);
  for (std::uint64_t k = 0; k < maxSteps; ++k) {
    throwIfCancelled(cancel);
    sim.step();
    const bool inContact = pushing();
    if (inContact && !touched) {
      touched = true;
      first = k;
    }
    if (touched && !inContact && forceEnd == 0) forceEnd = k;
    if (touched && q[1] - target() >= 1.0) break;  // separated
  }
  sim.run(4);  // let multi-step integrators forget the contact
  // Closing speed before was 1; the separation speed after is e.
  return {vq[1] - targetSpeed(), static_cast<double>(forceEnd - first) * dt};
}

RestitutionAtDt overOnsets(const JobConfig& c, bool fixedTarget, int onsets,
                           const CancelToken* cancel) {
  RestitutionAtDt r{0, 1e300, -1e300};
  for (int k = 0; k < onsets; ++k) {
    const double e = collide(c, c.run.dt, fixedTarget, (k + 0.5) / onsets, cancel).restitution;
    r.mean += e / onsets;
    r.min = std::min(r.min, e);
    r.max = std::max(r.max, e);
  }
  return r;
}

// One step of the integrator as a linear map on the history it keeps.
Eigen::MatrixXd stepMatrix(IntegratorKind kind, double h, double k, double c) {
  Eigen::Matrix2d A;
  A << 0, 1, -k, -c;
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  switch (kind) {
    case IntegratorKind::AdamsBashforth2: {
      Eigen::MatrixXd M = Eigen::MatrixXd::Zero(4, 4);
      M.block<2, 2>(0, 0) = I + 1.5 * h * A;
      M.block<2, 2>(0, 2) = -0.5 * h * A;
      M.block<2, 2>(2, 0) = I;
      return M;
    }
    case IntegratorKind::AdamsBashforth3: {
      Eigen::MatrixXd M = Eigen::MatrixXd::Zero(6, 6);
      M.block<2, 2>(0, 0) = I + (23.0 / 12.0) * h * A;
      M.block<2, 2>(0, 2) = (-16.0 / 12.0) * h * A;
      M.block<2, 2>(0, 4) = (5.0 / 12.0) * h * A;
      M.block<2, 2>(2, 0) = I;
      M.block<2, 2>(4, 2) = I;
      return M;
    }
    case IntegratorKind::VelocityVerlet: {
      // state (x, v, a_prev): v += h/2 a_prev; x += h v; a = -k x - c v; v += h/2 a.
      Eigen::MatrixXd M(3, 3);
      for (int col = 0; col < 3; ++col) {
        double x = col == 0, v = col == 1, a = col == 2;
        v += 0.5 * h * a;
        x += h * v;
        a = -k * x - c * v;
        v += 0.5 * h * a;
        M(0, col) = x;
        M(1, col) = v;
        M(2, col) = a;
      }
      return M;
    }
    case IntegratorKind::SymplecticEuler: {
      Eigen::MatrixXd M(2, 2);
      for (int col = 0; col < 2; ++col) {
        double x = col == 0, v = col == 1;
        v += h * (-k * x - c * v);
        x += h * v;
        M(0, col) = x;
        M(1, col) = v;
      }
      return M;
    }
  }
  return Eigen::MatrixXd::Identity(2, 2);
}

}  // namespace

double amplification(IntegratorKind kind, double dt, double k_over_m, double c_over_m) {
  const Eigen::MatrixXd M = stepMatrix(kind, dt, k_over_m, c_over_m);
  return M.eigenvalues().cwiseAbs().maxCoeff();
}

double restitutionClosedForm(double k, double eta, double m) {
  const double beta = eta / (2 * m);
  const double w2 = k / m - beta * beta;
  if (w2 <= 0) return 0.0;  // overdamped: the cut-off ends the contact at rest
  const double w = std::sqrt(w2);
  // Angle of atan2 kept in (0, π): the contact ends when the force, not the overlap, vanishes.
  double angle = std::atan2(2 * beta * w, w2 - beta * beta);
  if (angle < 0) angle += std::numbers::pi;
  return std::exp(-beta / w * (std::numbers::pi - angle));
}

double tangentialAmplification(IntegratorKind kind, double h, double k, double c, bool ab2_history) {
  // One step of the tangential spring as the engine integrates it: the history u by forward
  // Euler inside the force evaluation, u <- u - h v_f, with the slip velocity v_f the force
  // sees, then a = k u - c v_f, and the integrator's velocity update.
  Eigen::MatrixXd M;
  auto columns = [&](int n, auto&& step) {
    M.resize(n, n);
    for (int col = 0; col < n; ++col) {
      Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
      z(col) = 1;
      const auto image = step(z);  // a fixed-size vector: copied by element (GCC 12 misreads
      for (int row = 0; row < n; ++row) M(row, col) = image(row);  // a packet copy's bounds)
    }
  };
  if (ab2_history && kind == IntegratorKind::AdamsBashforth2) {
    // (u, v, a_prev, v_prev): a from this step's u, then u and v both by AB2.
    columns(4, [&](const Eigen::VectorXd& z) {
      const double a = k * z(0) - c * z(1);
      return Eigen::Vector4d(z(0) - h * (1.5 * z(1) - 0.5 * z(3)), z(1) + h * (1.5 * a - 0.5 * z(2)), a, z(1))
          .eval();
    });
    return M.eigenvalues().cwiseAbs().maxCoeff();
  }
  switch (kind) {
    case IntegratorKind::AdamsBashforth2:  // (u, v, a_prev)
      columns(3, [&](const Eigen::VectorXd& z) {
        const double u = z(0) - h * z(1), a = k * u - c * z(1);
        return Eigen::Vector3d(u, z(1) + h * (1.5 * a - 0.5 * z(2)), a).eval();
      });
      break;
    case IntegratorKind::AdamsBashforth3:  // (u, v, a_prev, a_prev2)
      columns(4, [&](const Eigen::VectorXd& z) {
        const double u = z(0) - h * z(1), a = k * u - c * z(1);
        return Eigen::Vector4d(u, z(1) + h * (23 * a - 16 * z(2) + 5 * z(3)) / 12, a, z(2)).eval();
      });
      break;
    case IntegratorKind::VelocityVerlet:  // (u, v, a_prev): the force sees the half-step v
      columns(3, [&](const Eigen::VectorXd& z) {
        const double vh = z(1) + 0.5 * h * z(2), u = z(0) - h * vh, a = k * u - c * vh;
        return Eigen::Vector3d(u, vh + 0.5 * h * a, a).eval();
      });
      break;
    case IntegratorKind::SymplecticEuler:  // (u, v)
      columns(2, [&](const Eigen::VectorXd& z) {
        const double u = z(0) - h * z(1), a = k * u - c * z(1);
        return Eigen::Vector2d(u, z(1) + h * a).eval();
      });
      break;
  }
  return M.eigenvalues().cwiseAbs().maxCoeff();
}

namespace {

// Largest dt in (0, 1] with spectral radius <= 1 (bisection); 0 when unstable at every dt,
// judged at dt = 0.01/omega: an undamped mode under pure AB2 grows there by (dt omega)^4/4
// = 2.5e-9 per step, while a damped mode is well inside its stable range.
template <class Amplification>
double stableLimit(Amplification rho, double k) {
  if (rho(0.01 / std::sqrt(k)) > 1.0 + 1e-12) return 0.0;
  if (rho(1.0) <= 1.0 + 1e-12) return std::numeric_limits<double>::infinity();
  double lo = 0, hi = 1.0;
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (rho(mid) <= 1.0 + 1e-12 ? lo : hi) = mid;
  }
  return lo;
}

}  // namespace

std::vector<StabilityLimit> stabilityLimits(const JobConfig& config) {
  const SceneConfig& s = config.scene;
  const bool sphere = s.dimension == 3;
  const double m = std::pow(2 * s.radius_min, s.dimension);  // the smallest disk or sphere
  const double eta_n = lawInfo(s.contact.normal).damped ? s.contact.eta_n : 0.0;
  std::vector<StabilityLimit> modes;
  const IntegratorKind kind = config.run.integrator;
  const bool ab2History = lawInfo(s.contact.tangential).previous_slip;
  auto add = [&](std::string name, double k, double c, bool tangential) {
    auto rho = [&](double h) {
      return tangential ? tangentialAmplification(kind, h, k, c, ab2History) : amplification(kind, h, k, c);
    };
    StabilityLimit l{std::move(name), k, c, stableLimit(rho, k), false, 0};
    l.rate = std::log(rho(config.run.dt)) / config.run.dt;
    l.unstable_at_every_dt = l.dt_limit == 0.0;
    modes.push_back(std::move(l));
  };
  // 1/m_eff: 2/m for two free disks of mass m, 1/m against an immovable disk.
  // (3D: the plate is the immovable body.)
  for (const auto& [who, invMass] :
       {std::pair<const char*, double>{sphere ? "two spheres of radius_min" : "two disks of radius_min", 2 / m},
        {sphere ? "a sphere of radius_min on the plate" : "a disk of radius_min on a fixed one", 1 / m}}) {
    add(std::string("normal spring") + (eta_n > 0 ? "-dashpot" : "") + ", " + who,
        s.contact.k_n * invMass, eta_n * invMass, false);
    if (lawInfo(s.contact.tangential).spring) {
      // 1 + r^2 m / I: 3 for a disk (I = m r^2/2), 3.5 for a sphere (I = 2 m r^2/5)
      const double coupling = s.effects.rotation ? (sphere ? 3.5 : 3.0) : 1.0;
      add(std::string("tangential spring") + (s.contact.eta_t > 0 ? "-dashpot" : "") +
              " with rotation, " + who,
          s.contact.k_t * invMass * coupling, s.contact.eta_t * invMass * coupling, true);
    }
  }
  return modes;
}

namespace {
// AB2 or AB3 in 3D and the tangential spring-dashpot (docs/model.md "dt guard in 3D"): the pair's
// limit (0.99856e-3 for the paper's spheres) is not conservative for spheres with several
// contacts. Measured on a small cone left at rest, kinetic energy per sphere over time units
// 41-60, mean (max): AB2 at dt = 5e-4 2.9e-6 (3.0e-6), steady, the spin about z of spheres on
// the plate that nothing resists (velocity Verlet at 2.5e-4 shows the same 2.2e-6); at 7e-4
// 4.1e-6 (8.4e-6) and at 9e-4 4.4e-5 (3.4e-4), fluctuating: chatter. AB3 (limit 5.49e-4): at
// 2.5e-4 7.5e-7, at 5e-4 2.5e-4 (docs/accuracy-cost.md). So above half the limit the results
// warn.
constexpr double kManyContactFraction = 0.5;
bool manyContactHazard(const JobConfig& config, const StabilityLimit& l) {
  const IntegratorKind k = config.run.integrator;
  return config.scene.dimension == 3 &&
         (k == IntegratorKind::AdamsBashforth2 || k == IntegratorKind::AdamsBashforth3) &&
         l.mode.find("tangential") != std::string::npos;
}
}  // namespace

std::vector<std::string> stabilityWarnings(const JobConfig& config) {
  std::vector<std::string> out;
  if (lawInfo(config.scene.contact.tangential).hazard)
    out.push_back(
        "scene.contact.tangential = literal_freeze is a HAZARD law, for stability tests only "
        "(physics notes §2, docs/model.md): u_t is frozen at the Coulomb cap instead of clipped, "
        "so a sliding disk accelerates backwards without bound; use clipped_spring for physics");
  char buf[640];
  const RunConfig& run = config.run;
  if (run.accuracy != AccuracyPreset::Custom) {
    const PresetChoice p = presetChoice(run.accuracy);
    if (p.integrator != run.integrator || p.dt != run.dt) {
      std::snprintf(buf, sizeof buf,
                    "run.accuracy = %s chooses %s at dt = %.6g, but run.integrator = %s and "
                    "run.dt = %.6g override it: the preset's measured error and cost "
                    "(docs/accuracy-cost.md) do not apply",
                    toString(run.accuracy), toString(p.integrator), p.dt, toString(run.integrator),
                    run.dt);
      out.push_back(buf);
    }
  }
  for (const StabilityLimit& l : stabilityLimits(config)) {
    if (l.unstable_at_every_dt) {
      std::snprintf(buf, sizeof buf,
                    "%s: unstable under %s at every dt, it grows as exp(%.3g t) at dt = %.3g "
                    "(physics notes §3)",
                    l.mode.c_str(), toString(config.run.integrator), l.rate, config.run.dt);
      out.push_back(buf);
    } else if (config.run.dt > 0.8 * l.dt_limit) {
      std::snprintf(buf, sizeof buf, "run.dt = %.6g is within 20 %% of the stability limit %.6g of %s for %s",
                    config.run.dt, l.dt_limit, toString(config.run.integrator), l.mode.c_str());
      out.push_back(buf);
    } else if (manyContactHazard(config, l) && config.run.dt > kManyContactFraction * l.dt_limit) {
      std::snprintf(buf, sizeof buf,
                    "run.dt = %.6g is above %.0f %% of the stability limit %.6g of %s for %s: "
                    "a sphere with several contacts damps faster than the pair analysed, and "
                    "measured, a 3D pile at rest keeps chattering under Adams-Bashforth above "
                    "about 0.6 of that limit (docs/model.md \"dt guard in 3D\"); run.dt <= %.3g "
                    "or run.integrator velocity_verlet (the 3D default) avoids it",
                    config.run.dt, 100 * kManyContactFraction, l.dt_limit,
                    toString(config.run.integrator), l.mode.c_str(),
                    kManyContactFraction * l.dt_limit);
      out.push_back(buf);
    }
  }
  return out;
}

ContactCalibration calibrateContacts(const JobConfig& config, const CancelToken* cancel) {
  ContactCalibration out;
  const ContactParams& cp = config.scene.contact;
  const double eta = lawInfo(cp.normal).damped ? cp.eta_n : 0.0;
  JobConfig fine = config;
  fine.run.dt = std::min(config.run.dt, out.dt_converged);
  out.dt_converged = fine.run.dt;
  const Collision table = collide(fine, fine.run.dt, true, 0.5, cancel);
  out.restitution_table = table.restitution;
  out.contact_time = table.contact_time;
  out.restitution_pair = collide(fine, fine.run.dt, false, 0.5, cancel).restitution;
  out.restitution_table_at_dt = overOnsets(config, true, out.onsets, cancel);
  out.restitution_pair_at_dt = overOnsets(config, false, out.onsets, cancel);
  out.restitution_table_closed_form = restitutionClosedForm(cp.k_n, eta, 1.0);
  out.restitution_pair_closed_form = restitutionClosedForm(cp.k_n, eta, 0.5);

  // Stiffest normal contact: two disks of radius_min (the first mode of stabilityLimits).
  const IntegratorKind kind = config.run.integrator;
  out.dt_stable = stabilityLimits(config).front().dt_limit;

  // Rolling disk d = 1 on the table: the tangential spring acts on v_t = v + r ω with
  // 1/m_t = 1/m + r^2/I = 3/m for a disk (eta_t = 0 in the paper's 2D law), integrated as the
  // engine does (tangentialAmplification).
  if (lawInfo(cp.tangential).spring) {
    const double coupling = config.scene.dimension == 3 ? 3.5 : 3.0;  // sphere: 1/m + r^2/I = 3.5/m
    const double rho =
        tangentialAmplification(kind, config.run.dt, coupling * cp.k_t / 1.0, coupling * cp.eta_t / 1.0);
    out.tangential_rate = std::log(rho) / config.run.dt;
  }
  return out;
}

}  // namespace sandpile
