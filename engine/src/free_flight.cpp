// The jump over quiet time: how far it may go and the closed-form flight (free_flight.h).
#include "free_flight.h"

#include <algorithm>
#include <limits>

namespace sandpile {

FreeFlight::FreeFlight(const JobConfig& c)
    : margin_(c.scene.sleeping.margin),
      dt_(c.run.dt),
      g_(c.scene.effects.gravity ? 1.0 : 0.0),
      walls_(c.scene.walls),
      plate_(c.scene.dimension == 3 && c.scene.table ? 0.5 * c.scene.table_width : -1.0) {}

bool FreeFlight::inFlightOnly(const Particles& p, const std::vector<Pair>& pairs) const {
  if (p.size() - p.fixed > kMostInFlight) return false;
  for (const Pair& q : pairs)  // every listed pair has an awake end
    if (distance(p, q.i, q.j) - p.radius[q.i] - p.radius[q.j] < margin_) return false;
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    for (const Wall& w : walls_)
      if ((p.x[i] - w.px) * w.nx + (p.y[i] - w.py) * w.ny - p.radius[i] < margin_) return false;
    if (plate_ > 0 && p.z[i] - p.radius[i] < margin_ && std::hypot(p.x[i], p.y[i]) < plate_ + margin_)
      return false;
  }
  return true;
}

std::uint64_t FreeFlight::plan(const Particles& p, std::uint64_t now, std::uint64_t limit) const {
  if (limit <= now + 1) return 0;
  if (p.fixed == p.size()) return limit;  // nothing awake
  // The free particles' displacements are below vmax t + g t^2 / 2 each: the jump keeps
  // every gap involving one of them above the margin, so that no approach would have woken
  // anything in the steps it jumps over.
  double vmax = 0, gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = p.fixed; i < p.size(); ++i) {
    vmax = std::max(vmax, std::sqrt(speed2(p, i)));
    gap = std::min(gap, gapOf(p, i));
  }
  const double budget = 0.5 * (gap - margin_);  // each end may use half
  if (!(budget > 0)) return 0;
  const double t = g_ > 0 ? (std::sqrt(vmax * vmax + 2 * g_ * budget) - vmax) / g_
                 : vmax > 0 ? budget / vmax
                            : std::numeric_limits<double>::infinity();
  const double steps = std::floor(t / dt_);
  if (!(steps >= 2)) return 0;
  return steps >= static_cast<double>(limit - now) ? limit : now + static_cast<std::uint64_t>(steps);
}

double FreeFlight::gapOf(const Particles& p, std::size_t i) const {
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < p.size(); ++j)
    if (j != i) gap = std::min(gap, distance(p, i, j) - p.radius[i] - p.radius[j]);
  for (const Wall& w : walls_)
    gap = std::min(gap, (p.x[i] - w.px) * w.nx + (p.y[i] - w.py) * w.ny - p.radius[i]);
  if (plate_ > 0)  // contact needs z < r over the disc: both gaps must close
    gap = std::min(gap, std::max(p.z[i] - p.radius[i], std::hypot(p.x[i], p.y[i]) - plate_));
  return gap;
}

void FreeFlight::anchor(const Particles& p, std::uint64_t now) {
  anchor_step_ = now;
  anchor_.clear();
  for (std::size_t i = p.fixed; i < p.size(); ++i)
    anchor_.insert(anchor_.end(), {p.x[i], p.y[i], p.dimension == 3 ? p.z[i] : 0.0, p.vx[i], p.vy[i],
                                   p.dimension == 3 ? p.vz[i] : 0.0});
}

void FreeFlight::fly(Particles& p, std::uint64_t to) const {
  const double t = static_cast<double>(to - anchor_step_) * dt_;
  const bool sphere = p.dimension == 3;
  for (std::size_t i = p.fixed, k = 0; i < p.size(); ++i, k += kAnchorWidth) {
    const double* a = anchor_.data() + k;  // x, y, z, vx, vy, vz at the jump's start
    p.x[i] = a[0] + a[3] * t;
    if (sphere) {
      p.y[i] = a[1] + a[4] * t;
      p.z[i] = a[2] + a[5] * t - 0.5 * g_ * t * t;
      p.vz[i] = a[5] - g_ * t;
    } else {
      p.y[i] = a[1] + a[4] * t - 0.5 * g_ * t * t;
      p.vy[i] = a[4] - g_ * t;
    }
  }
}

}  // namespace sandpile
