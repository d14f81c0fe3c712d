#include "sandpile/particles.h"

#include <cstdint>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "sandpile/lanes.h"

namespace sandpile {

std::size_t Particles::addDisk(double px, double py, double r, bool immovable) {
  const double m = (2.0 * r) * (2.0 * r);
  const double inertia = 0.5 * m * r * r;
  const std::size_t i = size();
  forEachArray([](std::vector<double>& a) { a.push_back(0.0); });  // 3D arrays too, if 3D
  x[i] = px;
  y[i] = py;
  radius[i] = r;
  mass[i] = m;
  inv_mass[i] = immovable ? 0.0 : 1.0 / m;
  inv_inertia[i] = immovable ? 0.0 : 1.0 / inertia;
  id.push_back(next_id++);
  if (immovable) fixed = size();  // immovable particles are only added before mobile ones
  return i;
}

std::size_t Particles::addSphere(double px, double py, double pz, double r, bool immovable) {
  const double m = (2.0 * r) * (2.0 * r) * (2.0 * r);
  const double inertia = 0.4 * m * r * r;
  const std::size_t i = addDisk(px, py, r, immovable);
  mass[i] = m;
  inv_mass[i] = immovable ? 0.0 : 1.0 / m;
  inv_inertia[i] = immovable ? 0.0 : 1.0 / inertia;
  z[i] = pz;
  return i;
}

std::vector<std::uint32_t> Particles::compact(const std::vector<std::uint8_t>& keep) {
  const std::size_t n = size();
  std::vector<std::uint32_t> map(n, std::numeric_limits<std::uint32_t>::max());
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) map[i] = static_cast<std::uint32_t>(k++);
  forEachArray([&](std::vector<double>& a) {
    std::size_t o = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (keep[i]) a[o++] = a[i];
    a.resize(o);
  });
  std::size_t o = 0, newFixed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    id[o++] = id[i];
    if (i < fixed) ++newFixed;
  }
  id.resize(o);
  fixed = newFixed;
  return map;
}

std::vector<std::uint32_t> Particles::permute(const std::vector<std::uint32_t>& order,
                                              std::size_t new_fixed) {
  const std::size_t n = size();
  std::vector<std::uint32_t> map(n);
  for (std::size_t k = 0; k < n; ++k) map[order[k]] = static_cast<std::uint32_t>(k);
  // Only the window [lo, hi) where the order is not the identity is gathered (a set change
  // moves a block next to its neighbour set: the rest of the arrays stays where it is).
  std::size_t lo = 0, hi = n;
  while (lo < n && order[lo] == lo) ++lo;
  while (hi > lo && order[hi - 1] == hi - 1) --hi;
  std::vector<double> scratch(hi - lo);
  forEachArray([&](std::vector<double>& a) {
    if (a.size() != n) return;
    for (std::size_t k = lo; k < hi; ++k) scratch[k - lo] = a[order[k]];
    std::copy(scratch.begin(), scratch.end(), a.begin() + static_cast<std::ptrdiff_t>(lo));
  });
  std::vector<std::uint64_t> ids(hi - lo);
  for (std::size_t k = lo; k < hi; ++k) ids[k - lo] = id[order[k]];
  std::copy(ids.begin(), ids.end(), id.begin() + static_cast<std::ptrdiff_t>(lo));
  fixed = new_fixed;
  return map;
}

namespace {
Lanes2 load2(const double* p) {
  Lanes2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// Two lanes by hand: the compiler does not vectorise a floating-point max on its own. The z
// terms exist only in 3D, so the 2D loop is the 2D arithmetic.
template <int D>
double maxSquaredDisplacementIn(const Particles& p, const std::vector<double>& x_ref,
                                const std::vector<double>& y_ref,
                                const std::vector<double>& z_ref) {
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  [[maybe_unused]] const double* __restrict z = p.z.data();
  const double* __restrict xr = x_ref.data();
  const double* __restrict yr = y_ref.data();
  [[maybe_unused]] const double* __restrict zr = z_ref.data();
  const std::size_t n = p.size();
  std::size_t i = p.fixed;
  Lanes2 worst{0.0, 0.0};
  for (; i + 1 < n; i += 2) {
    const Lanes2 dx = load2(x + i) - load2(xr + i), dy = load2(y + i) - load2(yr + i);
    Lanes2 d2 = dx * dx + dy * dy;
    if constexpr (D == 3) {
      const Lanes2 dz = load2(z + i) - load2(zr + i);
      d2 = d2 + dz * dz;
    }
    worst = maxOf(worst, d2);
  }
  double m = maxOf(worst[0], worst[1]);
  for (; i < n; ++i) {
    const double dx = x[i] - xr[i], dy = y[i] - yr[i];
    double d2 = dx * dx + dy * dy;
    if constexpr (D == 3) d2 += (z[i] - zr[i]) * (z[i] - zr[i]);
    m = maxOf(m, d2);
  }
  return m;
}

}  // namespace

// One branch per call, outside the loops: each dimension has its own loop.
double maxSquaredDisplacement(const Particles& p, const std::vector<double>& x_ref,
                              const std::vector<double>& y_ref,
                              const std::vector<double>& z_ref) {
  if (p.dimension == 3) return maxSquaredDisplacementIn<3>(p, x_ref, y_ref, z_ref);
  return maxSquaredDisplacementIn<2>(p, x_ref, y_ref, z_ref);
}

void Particles::setHistory(IntegratorHistory level) {
  const std::size_t n = size();
  history = level;
  forEachArrayWithLevel([&](std::vector<double>& a, IntegratorHistory need) {
    if (need > level) {
      a.clear();
      a.shrink_to_fit();
    } else if (a.size() != n) {
      a.assign(n, 0.0);
    }
  });
}

void Particles::stop(std::size_t i) {
  forEachArrayWithLevel([&](std::vector<double>& a, IntegratorHistory level) {
    if (level != IntegratorHistory::None && a.size() > i) a[i] = 0.0;
  });
  vx[i] = vy[i] = omega[i] = 0.0;
  if (dimension == 3) vz[i] = omega_x[i] = omega_y[i] = 0.0;
}

void Particles::setSleepState(bool last_force) {
  sleep_state = true;
  rest_checks.assign(size(), 0.0);
  const double pending = std::nan("");
  fx_ref.assign(size(), pending);
  fy_ref.assign(size(), pending);
  fz_ref.assign(dimension == 3 ? size() : 0, pending);
  sleep_last = last_force;
  fx_last.assign(last_force ? size() : 0, pending);
  fy_last.assign(last_force ? size() : 0, pending);
  fz_last.assign(last_force && dimension == 3 ? size() : 0, pending);
}

// Every array in the fixed order, the unallocated history as empty vectors: the layout of
// every earlier version, whatever the level.
void Particles::serialize(ByteWriter& w) const {
  w.put<std::int32_t>(dimension);
  w.put<std::uint64_t>(fixed);
  w.put<std::uint64_t>(next_id);
  const_cast<Particles*>(this)->forEachArrayWithLevel(
      [&](std::vector<double>& a, IntegratorHistory) { w.putVector(a); });
  w.putVector(id);
}

void Particles::deserialize(ByteReader& r) {
  dimension = r.get<std::int32_t>();
  if (dimension != 2 && dimension != 3) throw std::runtime_error("particles: bad dimension");
  fixed = r.get<std::uint64_t>();
  next_id = r.get<std::uint64_t>();
  forEachArrayWithLevel([&](std::vector<double>& a, IntegratorHistory) { r.getVector(a); });
  r.getVector(id);
  // Damaged bytes must not leave arrays of different lengths behind (the kernels index them
  // all by particle): every array holds one value per particle (or none, when unused).
  const std::size_t n = x.size();
  bool consistent = id.size() == n && fixed <= n && next_id >= n;  // ids below next_id
  forEachArrayWithLevel([&](std::vector<double>& a, IntegratorHistory) { consistent = consistent && (a.size() == n || a.empty()); });
  for (const auto* a : {&y, &vx, &vy, &omega, &radius, &mass, &inv_mass, &inv_inertia})
    consistent = consistent && a->size() == n;
  if (dimension == 3) consistent = consistent && z.size() == n && vz.size() == n;
  if (!consistent) throw std::runtime_error("particles: arrays of different lengths");
  // The level the arrays were written with (a simulation then sets its integrator's).
  using H = IntegratorHistory;
  history = x.empty() || !vx_prev2.empty() ? H::TwoSteps
            : !vx_prev.empty()              ? H::OneStep
            : !ax_prev.empty()              ? H::Accelerations
                                            : H::None;
}

}  // namespace sandpile
