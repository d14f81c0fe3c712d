#include "sandpile/contact_forces.h"

#include <algorithm>
#include <cmath>

#include "sandpile/contact_law.h"

namespace sandpile {
namespace {

template <class Normal, class Tangential>
class ContactForcesOf final : public ContactForces {
 public:
  ContactForcesOf(ContactModel<Normal, Tangential> model, bool gravity)
      : model_(model), gravity_(gravity) {}

  int historyWidth() const override { return Tangential::history_width; }

  void compute(Particles& p, NeighbourList& list, const std::vector<Wall>& walls,
               WallHistory& wall_history) const override {
    resetForces(p);
    pairForces(p, list);
    for (std::size_t w = 0; w < walls.size(); ++w) wallForces(p, walls[w], wall_history[w]);
  }

 private:
  void resetForces(Particles& p) const {
    const std::size_t n = p.size();
    if (gravity_)
      for (std::size_t i = 0; i < n; ++i) p.fy[i] = -p.mass[i];  // m g, g = 1 along -y
    else
      std::fill(p.fy.begin(), p.fy.end(), 0.0);
    std::fill(p.fx.begin(), p.fx.end(), 0.0);
    if constexpr (Tangential::active) std::fill(p.torque.begin(), p.torque.end(), 0.0);
  }

  // Pairs grouped by their first particle i: i's sums stay in registers, and the body is
  // branch-free (a pair out of contact contributes an exact zero and gets u_t = 0), because
  // whether a listed pair touches is close to a coin toss and mispredictions cost more than
  // the arithmetic.
  void pairForces(Particles& p, NeighbourList& list) const {
    const Pair* __restrict pairs = list.pairs().data();
    const std::uint32_t* __restrict first = list.first().data();
    [[maybe_unused]] double* __restrict hist = list.history().data();
    const double* __restrict x = p.x.data();
    const double* __restrict y = p.y.data();
    const double* __restrict vx = p.vx.data();
    const double* __restrict vy = p.vy.data();
    [[maybe_unused]] const double* __restrict om = p.omega.data();
    const double* __restrict r = p.radius.data();
    double* __restrict fx = p.fx.data();
    double* __restrict fy = p.fy.data();
    [[maybe_unused]] double* __restrict tq = p.torque.data();
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t kEnd = first[i + 1];
      if (first[i] == kEnd) continue;
      const double xi = x[i], yi = y[i], vxi = vx[i], vyi = vy[i], ri = r[i];
      [[maybe_unused]] const double spin_i = Tangential::active ? ri * om[i] : 0.0;
      double fxi = 0, fyi = 0;
      [[maybe_unused]] double tqi = 0;
      for (std::uint32_t k = first[i]; k < kEnd; ++k) {
        const std::uint32_t j = pairs[k].j;
        const double dx = x[j] - xi, dy = y[j] - yi;
        const double d2 = dx * dx + dy * dy;
        const double reach = ri + r[j];
        const bool touching = d2 < reach * reach;
        const double d = std::sqrt(d2);
        const double inv = 1.0 / d;
        ContactGeometry g;
        g.nx = dx * inv;
        g.ny = dy * inv;
        g.overlap = reach - d;
        const double dvx = vxi - vx[j], dvy = vyi - vy[j];
        g.vn = g.nx * dvx + g.ny * dvy;
        const double fn = touching ? model_.normal.force(g) : 0.0;
        double cx = fn * g.nx, cy = fn * g.ny;
        if constexpr (Tangential::active) {
          g.vt = -g.ny * dvx + g.nx * dvy + spin_i + r[j] * om[j];
          double u = touching ? hist[k] : 0.0;
          const double ft = model_.tangential.force(g, fn, u);
          hist[k] = u;  // 0 when the contact is open: the cap mu|F_n| is 0
          cx -= ft * g.ny;
          cy += ft * g.nx;
          tqi += ri * ft;
          tq[j] += r[j] * ft;
        }
        fxi += cx;
        fyi += cy;
        fx[j] -= cx;
        fy[j] -= cy;
      }
      fx[i] += fxi;
      fy[i] += fyi;
      if constexpr (Tangential::active) tq[i] += tqi;
    }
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

  ContactModel<Normal, Tangential> model_;
  bool gravity_;
};

template <class Normal>
std::unique_ptr<ContactForces> withTangential(Normal normal, const SceneConfig& s, double dt) {
  const bool g = s.effects.gravity;
  switch (s.effects.friction) {
    case FrictionLaw::None:
      return std::make_unique<ContactForcesOf<Normal, Frictionless>>(
          ContactModel<Normal, Frictionless>{normal, {}}, g);
    case FrictionLaw::ClippedSpring:
      return std::make_unique<ContactForcesOf<Normal, ClippedCoulombSpring>>(
          ContactModel<Normal, ClippedCoulombSpring>{
              normal, {s.contact.k_t, s.contact.mu, dt}},
          g);
  }
  return nullptr;
}

}  // namespace

std::unique_ptr<ContactForces> makeContactForces(const SceneConfig& s, double dt) {
  if (s.effects.normal_damping)
    return withTangential(LinearSpringDashpot{s.contact.k_n, s.contact.eta_n}, s, dt);
  return withTangential(LinearSpring{s.contact.k_n}, s, dt);
}

}  // namespace sandpile
