// The feeding effect (effects.h, paper §2) and the mode-memory pauses (scene.feed.pauses,
// paper §4.3; docs/analysis.md "Mode memory").
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "effects.h"
#include "sandpile/rng.h"

namespace sandpile {
namespace {

// Feeding (paper §2): one disk every T, its lowest point H above where it first touches the
// pile at x_f. Draw order per drop: radius, then x_f (and side for case B).
// Its own random stream (RngStream::Feed), so feeding draws nothing from any other stream.
//
// With scene.feed.pauses (the mode-memory experiment, paper §4.3; config.h FeedPauses) it also
// stops and restarts: the stop steps are sample steps drawn from a stream of their own
// (RngStream::FeedPauses), so the drops' radii and positions stay those of the run without
// pauses; while paused it runs at every sample, computes k_l and k_r as Sampling does, and
// restarts at the first sample where both are <= k_star or the pause has lasted max_pause.
class Feeding final : public PopulationEffect {
 public:
  // Its part of the run fingerprint (whether on or off, as the stored jobs have it); the
  // pauses only when on, so that every job without them keeps its fingerprint.
  static void fingerprint(ByteWriter& w, const JobConfig& c) {
    w.put<std::uint8_t>(c.scene.effects.feeding);
    w.put(c.scene.feed.interval);
    w.put(c.scene.feed.height);
    w.put<std::int32_t>(static_cast<std::int32_t>(c.scene.feed.position));
    w.put(c.scene.feed.exclusion);
    const FeedPauses& q = c.scene.feed.pauses;
    if (c.scene.effects.feeding && q.enabled) {
      w.put<std::uint32_t>(0x7061'7573);  // "paus"
      w.put(q.cycles);
      w.put(q.k_star);
      w.put(q.feed_time_min);
      w.put(q.feed_time_max);
      w.put(q.max_pause);
    }
  }
  Feeding(const JobConfig& c)
      : PopulationEffect(std::max<std::uint64_t>(1, stepsFor(c.scene.feed.interval, c.run.dt))),
        rng_(makeRng(c.run.seed, RngStream::Feed)),
        pauses_(c.scene.feed.pauses.enabled),
        pause_rng_(makeRng(c.run.seed, RngStream::FeedPauses)) {
    if (!pauses_) return;
    const RunConfig& r = c.run;
    sample_ = std::max<std::uint64_t>(1, stepsFor(r.sample_interval, r.dt));
    max_pause_ = stepsFor(c.scene.feed.pauses.max_pause * c.scene.feed.interval, r.dt);
    // The first feeding time counts from the end of the transient, where the series begins.
    stop_ = c.scene.feed.pauses.cycles > 0 ? stepsFor(r.transient, r.dt) + feedingSteps(c) : kNever;
    next_ = std::min(next_, stop_);
  }
  void run(PopulationView& v) override {
    const JobConfig& cfg = v.config();
    const double T = cfg.scene.feed.interval, dt = cfg.run.dt;
    if (!pauses_) {
      drop(v);
      next_ = stepsFor(static_cast<double>(v.records().fed + 1) * T, dt);
      return;
    }
    const std::uint64_t now = v.step();
    if (!paused_) {
      if (now == stop_) {  // a drop due at the stop step is not made
        paused_ = true;
        v.records().feeding_on = false;
        ++cycle_;
        pause_start_ = now;
        next_ = now + sample_;
        return;
      }
      drop(v);
      ++slots_;
      next_ = std::min(origin_ + stepsFor(static_cast<double>(slots_) * T, dt), stop_);
      return;
    }
    const Particles& p = v.particles();
    const std::vector<std::uint8_t> inPile =
        cfg.observables.k_lr_counts == KlrCounts::Pile ? v.contactFlags() : std::vector<std::uint8_t>{};
    const SideEnergies k = sideEnergies(p, cfg, inPile);
    const double k_star = cfg.scene.feed.pauses.k_star;
    if (!(k.left <= k_star && k.right <= k_star) && now - pause_start_ < max_pause_) {
      next_ = now + sample_;
      return;
    }
    // Restart: a drop now, then one every T from here.
    paused_ = false;
    v.records().feeding_on = true;
    origin_ = now;
    drop(v);
    slots_ = 1;
    stop_ = cycle_ < cfg.scene.feed.pauses.cycles ? now + feedingSteps(cfg) : kNever;
    next_ = std::min(origin_ + stepsFor(T, dt), stop_);
  }

 private:
  static constexpr std::uint64_t kNever = ~0ULL;
  // One feeding time before a stop, uniform in [feed_time_min, feed_time_max] T, in whole
  // sample intervals (rounded up, at least one), so that a stop falls on a sample.
  std::uint64_t feedingSteps(const JobConfig& c) {
    const FeedPauses& q = c.scene.feed.pauses;
    const double u = pause_rng_.uniform(q.feed_time_min, q.feed_time_max);
    const std::uint64_t steps = stepsFor(u * c.scene.feed.interval, c.run.dt);
    return std::max<std::uint64_t>(1, (steps + sample_ - 1) / sample_) * sample_;
  }
  void drop(PopulationView& v) {
    const SceneConfig& s = v.config().scene;
    const double half = 0.5 * s.table_width;
    const double r = rng_.uniform(s.radius_min, s.radius_max);
    if (s.dimension == 3) {
      // 3D (paper §6): above the origin, the sphere's lowest point H' above the plate, lifted
      // above any sphere it would overlap (the previous drop still in flight).
      const Particles& p = v.particles();
      double z = s.feed.height + r;
      for (bool moved = true; moved;) {
        moved = false;
        for (std::size_t i = 0; i < p.size(); ++i) {
          const double rho2 = p.x[i] * p.x[i] + p.y[i] * p.y[i], dz = z - p.z[i];
          const double reach = p.radius[i] + r;
          if (rho2 + dz * dz < reach * reach) {
            z = p.z[i] + std::sqrt(reach * reach - rho2) + 1e-9;
            moved = true;
          }
        }
      }
      v.spawn(0.0, 0.0, z, r);
      ++v.records().fed;
      return;
    }
    double xf = 0.0;
    switch (s.feed.position) {
      case FeedPosition::Centre: break;
      case FeedPosition::Uniform: xf = rng_.uniform(-half, half); break;
      case FeedPosition::Excluded: {
        const double side = rng_.uniform() < 0.5 ? -1.0 : 1.0;
        xf = side * rng_.uniform(s.feed.exclusion, half);
        break;
      }
    }
    double y = v.landingHeight(xf, r) + s.feed.height;
    // Never spawn overlapping another particle (e.g. the previous drop still in flight):
    // lift the new disk just above any disk it would overlap, until it overlaps none.
    const Particles& p = v.particles();
    for (bool moved = true; moved;) {
      moved = false;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double dx = xf - p.x[i], dy = y - p.y[i], reach = p.radius[i] + r;
        if (dx * dx + dy * dy < reach * reach) {
          y = p.y[i] + std::sqrt(reach * reach - dx * dx) + 1e-9;
          moved = true;
        }
      }
    }
    v.spawn(xf, y, 0.0, r);
    ++v.records().fed;
  }
  // The pauses' state follows the old section only when they are on (their fingerprint).
  void saveState(const StateView& v, ByteWriter& w) const override {
    w.put(v.records().fed);
    w.put(rng_.state());
    if (!pauses_) return;
    w.put<std::uint8_t>(paused_);
    w.put(cycle_);
    w.put(origin_);
    w.put(slots_);
    w.put(stop_);
    w.put(pause_start_);
    w.put(pause_rng_.state());
  }
  void loadState(RestoreView& v, ByteReader& r) override {
    v.records().fed = r.get<std::uint64_t>();
    rng_.setState(r.get<std::array<std::uint64_t, 4>>());
    if (!pauses_) return;
    paused_ = r.get<std::uint8_t>() != 0;
    cycle_ = r.get<std::uint64_t>();
    origin_ = r.get<std::uint64_t>();
    slots_ = r.get<std::uint64_t>();
    stop_ = r.get<std::uint64_t>();
    pause_start_ = r.get<std::uint64_t>();
    pause_rng_.setState(r.get<std::array<std::uint64_t, 4>>());
    v.records().feeding_on = !paused_;
  }
  Rng rng_;
  // scene.feed.pauses only.
  bool pauses_ = false;
  Rng pause_rng_;
  std::uint64_t sample_ = 1;        // steps between samples: pauses are checked at samples
  std::uint64_t max_pause_ = 0;     // [steps]
  bool paused_ = false;
  std::uint64_t cycle_ = 0;         // stops made so far
  std::uint64_t origin_ = 0;        // the drop grid's origin: 0, then the last restart [step]
  std::uint64_t slots_ = 1;         // the next drop is at origin_ + slots_ T
  std::uint64_t stop_ = kNever;     // the next stop [step]
  std::uint64_t pause_start_ = 0;   // [step]
};

}  // namespace

std::unique_ptr<Effect> makeFeeding(const JobConfig& c) { return std::make_unique<Feeding>(c); }

void putFeedingFingerprint(ByteWriter& w, const JobConfig& c) { Feeding::fingerprint(w, c); }

}  // namespace sandpile
