// The slip of the contact points (contactSlip2, simulation.h): what the sleeping effect's rest
// measure "slip" compares with its rest speed. Contact point of i on a pair with unit normal n
// (from i to j): v_i + omega_i x (r_i n); of j: v_j + omega_j x (-r_j n); of i on a static body
// (a 2D wall, the 3D plate) on the side n: v_i + omega_i x (r_i n).
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "sandpile/simulation.h"

namespace sandpile {

std::vector<double> contactSlip2(const SimulationState& st, const SceneConfig& scene) {
  const Particles& p = st.particles;
  const std::size_t n = p.size();
  std::vector<double> slip2(n, 0.0);
  const bool sphere = p.dimension == 3;
  using V = std::array<double, 3>;
  const auto spinOf = [&](std::size_t i) {
    return sphere ? V{p.omega_x[i], p.omega_y[i], p.omega[i]} : V{0.0, 0.0, p.omega[i]};
  };
  const auto cross = [](const V& a, const V& b) {
    return V{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  const auto velocity = [&](std::size_t i) { return V{p.vx[i], p.vy[i], sphere ? p.vz[i] : 0.0}; };
  // The tangential part of the relative velocity rel with the unit normal nn.
  const auto tangential2 = [](const V& rel, const V& nn) {
    const double along = rel[0] * nn[0] + rel[1] * nn[1] + rel[2] * nn[2];
    const V t{rel[0] - along * nn[0], rel[1] - along * nn[1], rel[2] - along * nn[2]};
    return t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
  };
  const auto keep = [&](std::size_t i, double s2) { slip2[i] = std::max(slip2[i], s2); };
  for (const Pair& q : st.neighbours.pairs()) {
    const V d{p.x[q.j] - p.x[q.i], p.y[q.j] - p.y[q.i], sphere ? p.z[q.j] - p.z[q.i] : 0.0};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(len < p.radius[q.i] + p.radius[q.j]) || len == 0.0) continue;
    const V nn{d[0] / len, d[1] / len, d[2] / len};
    const V ai = cross(spinOf(q.i), V{p.radius[q.i] * nn[0], p.radius[q.i] * nn[1], p.radius[q.i] * nn[2]});
    const V aj = cross(spinOf(q.j), V{-p.radius[q.j] * nn[0], -p.radius[q.j] * nn[1], -p.radius[q.j] * nn[2]});
    const V vi = velocity(q.i), vj = velocity(q.j);
    const V rel{vi[0] + ai[0] - vj[0] - aj[0], vi[1] + ai[1] - vj[1] - aj[1], vi[2] + ai[2] - vj[2] - aj[2]};
    const double s2 = tangential2(rel, nn);
    keep(q.i, s2);
    keep(q.j, s2);
  }
  for (std::size_t i = p.fixed; i < n; ++i) {
    const V vi = velocity(i), w = spinOf(i);
    const auto against = [&](const V& nn) {  // a static body on the side nn (from i to it)
      const V a = cross(w, V{p.radius[i] * nn[0], p.radius[i] * nn[1], p.radius[i] * nn[2]});
      keep(i, tangential2(V{vi[0] + a[0], vi[1] + a[1], vi[2] + a[2]}, nn));
    };
    if (sphere && scene.table) {
      const double plate = 0.5 * scene.table_width;
      if (p.z[i] < p.radius[i] && p.x[i] * p.x[i] + p.y[i] * p.y[i] <= plate * plate) against(V{0.0, 0.0, -1.0});
    }
    if (!sphere)
      for (const Wall& wall : scene.walls)
        if ((p.x[i] - wall.px) * wall.nx + (p.y[i] - wall.py) * wall.ny < p.radius[i]) against(V{-wall.nx, -wall.ny, 0.0});
  }
  return slip2;
}

}  // namespace sandpile
