// The 3D kernels' scratch, owned by the contact stage and handed to each kernel explicitly:
// the per-particle rows packed once per step, the block columns of the pair passes, the plate's
// touching list and the contact candidates. All of it is derived state (rebuilt from the
// particles at any time), so checkpoints omit it.
//
// Rows: (x, y, z, r), (vx, vy, vz, r), (r ωx, r ωy, r ωz, 0); the forces and torques are summed
// into rows (fx, fy, fz, 0), (tx, ty, tz, 0) and unpacked after the kernels. Each component
// gets the same IEEE operations in the same order as when summed in place, so the packing
// changes no bit.
#pragma once

#include <cstdint>
#include <vector>

#include "contact_candidates.h"
#include "lane_rows.h"
#include "sandpile/particles.h"

namespace sandpile::kernels3d {

struct Workspace {
  std::vector<Row> pos, vel, spin, force, torque;  // per particle (spin, torque: with friction)
  std::vector<double> geometry;  // per candidate of a block: the geometry pass's columns
  std::vector<double> stage;     // per candidate of a block: the trial pass's columns (friction)
  std::vector<std::uint32_t> plate_touching;  // the particles on the plate this step
  ContactCandidates candidates;
};

// The rows of this step; the force rows start as gravity (m g, g = 1 along -z) and the torque
// rows as 0 (what resetForces does in 2D: unpack then overwrites every 3D force and torque).
// Local pointers: the rows' stores cannot then change where the arrays are, and the loops keep
// them in registers.
template <bool Friction>
[[gnu::noinline]] void pack(const Particles& p, Workspace& ws, bool gravity) {
  const std::size_t n = p.size();
  ws.pos.resize(n);
  ws.vel.resize(n);
  ws.force.resize(n);
  if constexpr (Friction) {
    ws.spin.resize(n);
    ws.torque.resize(n);
  }
  const double *__restrict x = p.x.data(), *__restrict y = p.y.data(), *__restrict z = p.z.data();
  const double *__restrict vx = p.vx.data(), *__restrict vy = p.vy.data(),
               *__restrict vz = p.vz.data(), *__restrict rad = p.radius.data();
  const double* __restrict mass = p.mass.data();
  Row *__restrict pos = ws.pos.data(), *__restrict vel = ws.vel.data(),
      *__restrict force = ws.force.data();
  const double g = gravity ? 1.0 : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    pos[i] = {{x[i], y[i], z[i], rad[i]}};
    vel[i] = {{vx[i], vy[i], vz[i], rad[i]}};  // r here too: the torques need it
    force[i] = {{0.0, 0.0, g > 0 ? -mass[i] : 0.0, 0.0}};
  }
  if constexpr (Friction) {
    const double *__restrict wx = p.omega_x.data(), *__restrict wy = p.omega_y.data(),
                 *__restrict wz = p.omega.data();
    Row *__restrict spin = ws.spin.data(), *__restrict torque = ws.torque.data();
    for (std::size_t i = 0; i < n; ++i) {
      const double r = rad[i];
      spin[i] = {{r * wx[i], r * wy[i], r * wz[i], 0.0}};
      torque[i] = {{0.0, 0.0, 0.0, 0.0}};
    }
  }
}

template <bool Friction>
[[gnu::noinline]] void unpack(Particles& p, const Workspace& ws) {
  const std::size_t n = p.size();
  double *__restrict fx = p.fx.data(), *__restrict fy = p.fy.data(), *__restrict fz = p.fz.data();
  const Row* __restrict force = ws.force.data();
  for (std::size_t i = 0; i < n; ++i) {
    fx[i] = force[i].v[0];
    fy[i] = force[i].v[1];
    fz[i] = force[i].v[2];
  }
  if constexpr (Friction) {
    double *__restrict tx = p.torque_x.data(), *__restrict ty = p.torque_y.data(),
           *__restrict tz = p.torque.data();
    const Row* __restrict torque = ws.torque.data();
    for (std::size_t i = 0; i < n; ++i) {
      tx[i] = torque[i].v[0];
      ty[i] = torque[i].v[1];
      tz[i] = torque[i].v[2];
    }
  }
}

}  // namespace sandpile::kernels3d
