// The freezing effect (effects.h, scene.effects.freezing, 3D only; docs/model.md "Freezing").
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "effects.h"

namespace sandpile {
namespace {

// Freezing (paper §6): a particle of the initial pile at rest (|v| and |omega| r below
// freezing.speed) at every check for freezing.rest_time joins the fixed prefix. The arrays are
// permuted so that the fixed prefix is [table | frozen | newly frozen], the mobile particles
// keep their order; the frozen particle's velocities are zeroed and its inverse mass and
// inertia set to 0 like the table's. What is fixed is never integrated, has no plate contact
// and no pairs with other fixed particles, so it costs only its pairs with mobile ones.
// Only the initial pile qualifies (paper §6): particles with id < ids_ (fed particles have ids
// from there on); rest_checks_[id] counts the consecutive checks (every
// scene.freezing.check_interval) at which the particle was at rest, needed_ of them freeze it.
class Freezing final : public CheckEffect {
 public:
  // Its part of the run fingerprint, absent when off (older checkpoints stay valid).
  static void fingerprint(ByteWriter& w, const JobConfig& c) {
    if (!c.scene.effects.freezing) return;
    w.put<std::uint8_t>(1);
    w.put(c.scene.freezing.speed);
    w.put(c.scene.freezing.rest_time);
    if (c.scene.freezing.check_interval != 0.1) w.put(c.scene.freezing.check_interval);
  }
  Freezing(const JobConfig& c, std::uint64_t every, std::uint64_t ids)
      : CheckEffect(every),
        every_(every),
        needed_(std::max<std::uint64_t>(
            1, static_cast<std::uint64_t>(std::ceil(
                   c.scene.freezing.rest_time / c.scene.freezing.check_interval - 1e-9)))),
        ids_(ids),
        rest_checks_(ids, 0) {}
  void run(CheckView& v) override {
    freeze(v);
    next_ += every_;
  }

 private:
  void saveState(const StateView& v, ByteWriter& w) const override {
    w.put(ids_);
    w.put<std::uint64_t>(v.set(ParticleSet::Frozen).size());
    w.putVector(rest_checks_);
  }
  void loadState(RestoreView& v, ByteReader& r) override {
    ids_ = r.get<std::uint64_t>();
    const auto frozen = r.get<std::uint64_t>();
    r.getVector(rest_checks_);
    if (rest_checks_.size() != ids_ || !v.restoreSet(ParticleSet::Frozen, frozen))
      throw std::runtime_error("checkpoint: freezing counts differ from the particles");
  }
  void freeze(CheckView& v) {
    const JobConfig& cfg = v.config();
    Particles& p = v.particles();
    const double limit2 = cfg.scene.freezing.speed * cfg.scene.freezing.speed;
    std::vector<std::uint32_t> chosen;
    for (std::size_t i = p.fixed; i < p.size(); ++i) {
      const std::uint64_t id = p.id[i];
      if (id >= ids_) continue;
      const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
      const double w2 = (p.omega_x[i] * p.omega_x[i] + p.omega_y[i] * p.omega_y[i] +
                         p.omega[i] * p.omega[i]) * p.radius[i] * p.radius[i];
      if (v2 < limit2 && w2 < limit2) {
        if (++rest_checks_[id] >= needed_) chosen.push_back(static_cast<std::uint32_t>(i));
      } else {
        rest_checks_[id] = 0;
      }
    }
    if (chosen.empty()) return;
    // [table | frozen | newly frozen | sleeping (effects.sleeping) | the other awake ones]
    const IndexRange frozen = v.move(chosen, ParticleSet::Awake, ParticleSet::Frozen).range;
    for (std::size_t i = frozen.begin; i < frozen.end; ++i) {
      p.vx[i] = p.vy[i] = p.vz[i] = 0.0;
      p.omega[i] = p.omega_x[i] = p.omega_y[i] = 0.0;
      p.inv_mass[i] = p.inv_inertia[i] = 0.0;
    }
  }
  std::uint64_t every_, needed_, ids_;
  std::vector<std::uint32_t> rest_checks_;
};

}  // namespace

std::unique_ptr<Effect> makeFreezing(const JobConfig& c, std::uint64_t every, std::uint64_t ids) {
  return std::make_unique<Freezing>(c, every, ids);
}

void putFreezingFingerprint(ByteWriter& w, const JobConfig& c) { Freezing::fingerprint(w, c); }

}  // namespace sandpile
