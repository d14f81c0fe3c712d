// The sleeping effect (effects.h, scene.effects.sleeping; docs/model.md "Sleeping"): reversible
// sleep of the particles at rest, and the jump over quiet time.
//
// Layout: [table | frozen | sleeping | awake]. A sleeper is in the fixed prefix, so nothing
// integrates it and the neighbour list holds no pair of it with another fixed particle: it
// costs only its pairs with awake particles, which are evaluated as usual (an awake particle
// resting on a sleeper feels it). The pairs a sleeper had with other fixed particles are kept
// aside by the neighbour list with their contact histories (NeighbourList::keepAside: renumbered
// with every regrouping, freezing's and removal's too) and listed again when one of their ends
// wakes, so a woken contact keeps its spring.
//
// Each step: a sleeper wakes when an awake particle within sleeping.margin of it closes in
// faster than sleeping.speed and would touch it within check_interval, or when the force on it
// (its weight plus its awake contacts: the contact stage sums them into its force) differs from the one it had
// after it fell asleep by more than wake_force times its weight; the sleepers touching a
// woken one wake with it. A sleeper's reference force is taken again (NaN: pending) whenever
// the set of its awake contacts changes by a sleep or a wake, not by motion. Every
// check_interval: an awake particle in contact, with |v| and |omega| r below speed at every
// check for rest_time, falls asleep (velocities and integrator history zeroed).
// Quiet time: when nothing is awake, or only particles in free flight (no contact within the
// margin for two steps), the simulation jumps to the next step any other effect runs at (a
// drop, a sample, a check), moving the free particles in closed form; they stay farther than
// the margin from anything during the jump, so nothing it jumps over would have woken a
// sleeper, and the rest checks it jumps over would have found them out of contact.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "effects.h"
#include "free_flight.h"

namespace sandpile {
namespace {

class Sleeping final : public CheckEffect {
 public:
  // Its part of the run fingerprint, absent when off (older checkpoints stay valid).
  static void fingerprint(ByteWriter& w, const JobConfig& c) {
    if (!c.scene.effects.sleeping) return;
    const SleepingConfig& s = c.scene.sleeping;
    w.put<std::uint8_t>(2);
    w.put(s.speed);
    w.put(s.rest_time);
    w.put(s.check_interval);
    w.put(s.wake_force);
    w.put(s.margin);
    w.put<std::uint8_t>(s.skip);
    // Later fields, only where they differ from the value they had before they existed.
    if (s.wake_hops != 1) {
      w.put<std::uint8_t>(3);
      w.put<std::int32_t>(s.wake_hops);
    }
    if (s.rest_measure != RestMeasure::Speed) {
      w.put<std::uint8_t>(4);
      w.put<std::uint8_t>(static_cast<std::uint8_t>(s.rest_measure));
    }
    if (s.force_steps != 1) {
      w.put<std::uint8_t>(5);
      w.put<std::int32_t>(s.force_steps);
    }
  }
  explicit Sleeping(const JobConfig& c)
      : CheckEffect(1),
        cfg_(c.scene.sleeping),
        g_(c.scene.effects.gravity ? 1.0 : 0.0),
        every_(std::max<std::uint64_t>(1, stepsFor(c.scene.sleeping.check_interval, c.run.dt))),
        needed_(std::max(1.0, std::ceil(c.scene.sleeping.rest_time / c.scene.sleeping.check_interval - 1e-9))),
        flight_(c),
        next_check_(every_) {}

  void run(CheckView& v) override {
    account(v);
    wakeTest(v);
    if (v.step() >= next_check_) {
      sleepTest(v);
      next_check_ += every_;
    }
    free_steps_ = flight_.inFlightOnly(v.particles(), v.state().neighbours.pairs()) ? free_steps_ + 1 : 0;
    next_ = v.step() + 1;
  }

  std::uint64_t quietUntil(CheckView& v, std::uint64_t limit) override {
    const std::uint64_t now = v.step();
    if (jump_to_ > now) return jump_to_;  // one under way
    const std::uint64_t to = free_steps_ < 2 ? 0 : flight_.plan(v.particles(), now, limit);
    if (to == 0) return 0;
    // The jump is planned once, from the state at its start (the anchor): the free particles'
    // positions at any step of it come from there, however many parts it is done in.
    jump_to_ = next_ = to;
    flight_.anchor(v.particles(), now);
    return to;
  }

  void jumpTo(CheckView& v, std::uint64_t to) override {
    Particles& p = v.particles();
    flight_.fly(p, to);
    for (std::size_t i = p.fixed; i < p.size(); ++i) v.integrator().seedFreeFlight(p, i, g_);
    SleepStats& stats = v.sleepStats();
    stats.skipped_steps += to - v.step();
    // The rest checks jumped over found the free particles out of contact; the next check is
    // the first at or after the jump's end.
    for (std::size_t i = p.fixed; i < p.size(); ++i) p.rest_checks[i] = 0;
    if (next_check_ < to) next_check_ += every_ * ((to - next_check_ + every_ - 1) / every_);
    if (to == jump_to_) {
      ++stats.skips;
      jump_to_ = 0;
    }
  }

 private:
  static double spin2(const Particles& p, std::size_t i) {
    double w2 = p.omega[i] * p.omega[i];
    if (p.dimension == 3) w2 += p.omega_x[i] * p.omega_x[i] + p.omega_y[i] * p.omega_y[i];
    return w2 * p.radius[i] * p.radius[i];
  }
  // Adds the steps since the last call to the particle-step totals.
  void account(CheckView& v) {
    const std::uint64_t steps = v.step() - accounted_;
    SleepStats& stats = v.sleepStats();
    stats.asleep_particle_steps += v.set(ParticleSet::Sleeping).size() * steps;
    stats.particle_steps += (v.particles().size() - v.set(ParticleSet::Table).end) * steps;
    accounted_ = v.step();
  }

  // The approach and force tests of every sleeper; the pending references are taken.
  void wakeTest(CheckView& v) {
    const SimulationState& st = v.state();
    Particles& p = v.particles();
    const auto [begin, end] = v.set(ParticleSet::Sleeping);
    if (begin == end) return;
    woken_.clear();
    clearMarks(p.size());
    // A sleeper's listed pairs are its rows (its index is below every awake one's).
    const auto& pairs = st.neighbours.pairs();
    const auto row = [&](std::size_t i) {
      return std::lower_bound(pairs.begin(), pairs.end(), static_cast<std::uint32_t>(i),
                              [](const Pair& q, std::uint32_t v) { return q.i < v; });
    };
    const auto rowsBegin = row(begin), rowsEnd = row(end);  // the sleepers' rows
    // Approach: not yet touching, within the margin, and closing fast enough to touch within
    // one rest check (a drop or a front does; a neighbour jiggling in the pile does not).
    const bool sphere = p.dimension == 3;
    for (auto q = rowsBegin; q != rowsEnd; ++q) {
      if (mark_[q->i] || q->j < p.fixed) continue;
      const double d = distance(p, q->i, q->j);
      const double gap = d - p.radius[q->i] - p.radius[q->j];
      if (!(gap >= 0 && gap < cfg_.margin)) continue;
      // Closing speed of the awake particle j towards the sleeper i (at rest).
      double closing = p.vx[q->j] * (p.x[q->j] - p.x[q->i]) + p.vy[q->j] * (p.y[q->j] - p.y[q->i]);
      if (sphere) closing += p.vz[q->j] * (p.z[q->j] - p.z[q->i]);
      closing = -closing / d;
      if (closing > cfg_.speed && closing * cfg_.check_interval > gap) {
        mark_[q->i] = 1;
        woken_.push_back(q->i);
        ++v.sleepStats().wakes_approach;
      }
    }
    // The force test, over the sleepers with a listed pair only: a sleeper without one feels
    // its weight alone (and the static walls or plate), as it did at the step its last awake
    // neighbour left the list (the list holds every pair within the skin, so that neighbour
    // was out of contact already), and its test gives what it gave then. NaN references
    // (pending) compare false. With force_steps 2 the force tested is the mean of this step's
    // and the step before's (a contact force that alternates step by step, the chatter of a
    // resting 3D contact, cancels in it), and so is the reference.
    const bool two = cfg_.force_steps == 2;
    {
      const double w2 = cfg_.wake_force * cfg_.wake_force;
      std::uint32_t previous = std::numeric_limits<std::uint32_t>::max();
      for (auto q = rowsBegin; q != rowsEnd; ++q) {
        const std::uint32_t s = q->i;
        if (s == previous) continue;
        previous = s;
        if (two && std::isnan(p.fx_ref[s])) continue;  // pending: the loop below samples it
        double fx = p.fx[s], fy = p.fy[s], fz = sphere ? p.fz[s] : 0.0;
        if (two) {
          if (!std::isnan(p.fx_last[s])) {
            fx = 0.5 * (fx + p.fx_last[s]);
            fy = 0.5 * (fy + p.fy_last[s]);
            if (sphere) fz = 0.5 * (fz + p.fz_last[s]);
          }
          p.fx_last[s] = p.fx[s];
          p.fy_last[s] = p.fy[s];
          if (sphere) p.fz_last[s] = p.fz[s];
        }
        const double dx = fx - p.fx_ref[s], dy = fy - p.fy_ref[s];
        const double dz = sphere ? fz - p.fz_ref[s] : 0.0;
        if (!(dx * dx + dy * dy + dz * dz > w2 * p.mass[s] * p.mass[s]) || mark_[s]) continue;
        mark_[s] = 1;
        woken_.push_back(s);
        ++v.sleepStats().wakes_force;
      }
    }
    if (pending_) {
      bool still = false;  // force_steps 2: a reference needs two steps' forces
      for (std::size_t s = begin; s < end; ++s) {
        if (!std::isnan(p.fx_ref[s])) continue;
        if (!two) {
          p.fx_ref[s] = p.fx[s];
          p.fy_ref[s] = p.fy[s];
          if (sphere) p.fz_ref[s] = p.fz[s];
          continue;
        }
        if (!std::isnan(p.fx_last[s])) {
          p.fx_ref[s] = 0.5 * (p.fx[s] + p.fx_last[s]);
          p.fy_ref[s] = 0.5 * (p.fy[s] + p.fy_last[s]);
          if (sphere) p.fz_ref[s] = 0.5 * (p.fz[s] + p.fz_last[s]);
        } else {
          still = true;
        }
        p.fx_last[s] = p.fx[s];
        p.fy_last[s] = p.fy[s];
        if (sphere) p.fz_last[s] = p.fz[s];
      }
      pending_ = still;
    }
    if (!woken_.empty()) wake(v);
    for (const std::uint32_t i : woken_) mark_[i] = 0;  // old indices: the size is the same
  }

  // mark_ is all zero between uses (each use clears what it set), so a step costs nothing per
  // particle; a change of the particle count starts it again.
  void clearMarks(std::size_t n) {
    if (mark_.size() != n) mark_.assign(n, 0);
  }

  // Wakes woken_ (marked in mark_) and the sleepers touching them; the renumbering puts their
  // set-aside contacts back in the list.
  void wake(CheckView& v) {
    Particles& p = v.particles();
    const IndexRange sleepers = v.set(ParticleSet::Sleeping);
    const auto asleep = [&](std::uint32_t i) { return sleepers.contains(i); };
    const std::vector<Pair>& aside = v.state().neighbours.aside();
    // The neighbourhood: sleepers touching a woken one, wake_hops contacts deep (0: the whole
    // touching group). mark_ holds the depth: 1 woken by approach or force, h + 1 woken at
    // hop h by a touching sleeper of depth h.
    const std::size_t first = woken_.size();
    for (std::uint32_t depth = 1; cfg_.wake_hops == 0 || depth <= static_cast<std::uint32_t>(cfg_.wake_hops);
         ++depth) {
      const std::size_t before = woken_.size();
      for (const Pair& q : aside)
        for (const auto& [from, to] : {std::pair{q.i, q.j}, std::pair{q.j, q.i}}) {
          if (mark_[from] != depth || !asleep(to) || mark_[to]) continue;
          if (distance(p, from, to) < p.radius[from] + p.radius[to]) {
            mark_[to] = depth + 1;
            woken_.push_back(to);
          }
        }
      if (woken_.size() == before) break;
    }
    v.sleepStats().wakes_neighbour += woken_.size() - first;
    // A sleeper with a set-aside contact to a woken one gains an awake contact: it takes its
    // reference force again.
    std::vector<std::uint32_t> pending;
    for (const Pair& q : aside)
      for (const auto& [from, to] : {std::pair{q.i, q.j}, std::pair{q.j, q.i}})
        if (mark_[from] && !mark_[to] && asleep(to)) pending.push_back(to);
    // [table | frozen | still asleep | woken | awake]
    std::sort(woken_.begin(), woken_.end());
    const SimulationState::Moved moved = v.move(woken_, ParticleSet::Sleeping, ParticleSet::Awake);
    for (const std::uint32_t i : pending) markPending(p, moved.map[i]);
    // A woken particle starts at rest; its integrator history is primed (as for a new
    // particle) with its acceleration estimated from what its sleeping contacts held: at rest
    // in equilibrium its force was the reference one, so now the net force is the change
    // since (the static contacts do not change). Unknown (reference pending): no force.
    const bool sphere = p.dimension == 3;
    for (std::size_t i = moved.range.begin; i < moved.range.end; ++i) {
      p.rest_checks[i] = 0;
      const bool known = !std::isnan(p.fx_ref[i]);
      p.fx[i] = known ? p.fx[i] - p.fx_ref[i] : 0.0;
      p.fy[i] = known ? p.fy[i] - p.fy_ref[i] : 0.0;
      if (sphere) p.fz[i] = known ? p.fz[i] - p.fz_ref[i] : 0.0;
      p.torque[i] = 0.0;
      if (sphere) p.torque_x[i] = p.torque_y[i] = 0.0;
      v.integrator().prime(p, i, i + 1);
    }
    free_steps_ = 0;
  }

  void markPending(Particles& p, std::size_t i) {
    p.fx_ref[i] = p.fy_ref[i] = std::nan("");
    if (p.dimension == 3) p.fz_ref[i] = std::nan("");
    if (p.sleep_last) {
      p.fx_last[i] = p.fy_last[i] = std::nan("");
      if (p.dimension == 3) p.fz_last[i] = std::nan("");
    }
    pending_ = true;
  }

  // The rest check of every awake particle; those at rest for rest_time fall asleep.
  void sleepTest(CheckView& v) {
    Particles& p = v.particles();
    const std::size_t n = p.size(), oldFixed = p.fixed;
    if (oldFixed == n) return;
    const std::vector<std::uint8_t> touching = v.contactFlags();
    const double v2 = cfg_.speed * cfg_.speed;
    const bool bySlip = cfg_.rest_measure == RestMeasure::Slip;
    if (bySlip) slip2_ = contactSlip2(v.state(), v.config().scene);
    std::vector<std::uint32_t> chosen;
    for (std::size_t i = oldFixed; i < n; ++i) {
      const bool rest = touching[i] && speed2(p, i) < v2 && (bySlip ? slip2_[i] : spin2(p, i)) < v2;
      p.rest_checks[i] = rest ? p.rest_checks[i] + 1 : 0.0;
      if (p.rest_checks[i] >= needed_) chosen.push_back(static_cast<std::uint32_t>(i));
    }
    if (chosen.empty()) return;
    SleepStats& stats = v.sleepStats();
    for (const std::uint32_t i : chosen) {
      stats.energy_removed += p.dimension == 3 ? p.kineticEnergy<3>(i) : p.kineticEnergy(i);
      p.stop(i);
      p.rest_checks[i] = 0;
      markPending(p, i);
    }
    const IndexRange sleepers = v.set(ParticleSet::Sleeping);
    clearMarks(n);
    for (const std::uint32_t i : chosen) mark_[i] = 1;
    // An older sleeper with a listed pair to a new one loses an awake contact (the pair goes
    // aside): it takes its reference force again.
    std::vector<std::uint32_t> pending;
    for (const Pair& q : v.state().neighbours.pairs())
      for (const auto& [from, to] : {std::pair{q.i, q.j}, std::pair{q.j, q.i}})
        if (from < n && sleepers.contains(to) && mark_[from]) pending.push_back(to);
    // [table | frozen | asleep | newly asleep | awake]
    const std::vector<std::uint32_t> map = v.move(chosen, ParticleSet::Awake, ParticleSet::Sleeping).map;
    for (const std::uint32_t i : chosen) mark_[i] = 0;
    stats.sleeps += chosen.size();
    for (const std::uint32_t i : pending) markPending(p, map[i]);
  }

  void saveState(const StateView& v, ByteWriter& w) const override {
    const Particles& p = v.particles();
    w.put<std::uint64_t>(v.set(ParticleSet::Sleeping).size());
    w.put(next_check_);
    w.put(accounted_);
    w.put(free_steps_);
    w.put(jump_to_);
    flight_.save(w);
    w.put(v.records().sleep);
    w.putVector(p.rest_checks);
    w.putVector(p.fx_ref);
    w.putVector(p.fy_ref);
    w.putVector(p.fz_ref);
    if (cfg_.force_steps == 2) {  // only then: the checkpoints of the one-step test are as before
      w.putVector(p.fx_last);
      w.putVector(p.fy_last);
      w.putVector(p.fz_last);
    }
    w.putVector(v.state().neighbours.aside());
    w.putVector(v.state().neighbours.asideHistory());
  }
  void loadState(RestoreView& v, ByteReader& r) override {
    Particles& p = v.particles();
    const bool counted = v.restoreSet(ParticleSet::Sleeping, r.get<std::uint64_t>());
    next_check_ = r.get<std::uint64_t>();
    accounted_ = r.get<std::uint64_t>();
    free_steps_ = r.get<std::uint64_t>();
    jump_to_ = r.get<std::uint64_t>();
    flight_.load(r);
    v.records().sleep = r.get<SleepStats>();
    r.getVector(p.rest_checks);
    r.getVector(p.fx_ref);
    r.getVector(p.fy_ref);
    r.getVector(p.fz_ref);
    const bool two = cfg_.force_steps == 2;
    if (two) {
      r.getVector(p.fx_last);
      r.getVector(p.fy_last);
      r.getVector(p.fz_last);
    }
    NeighbourList& list = v.neighbours();
    r.getVector(list.aside());
    r.getVector(list.asideHistory());
    const std::size_t n = p.size();
    const std::size_t width = static_cast<std::size_t>(std::max(0, list.historyWidth()));
    const bool ok = counted && p.rest_checks.size() == n &&
                    p.fx_ref.size() == n && p.fy_ref.size() == n &&
                    p.fz_ref.size() == (p.dimension == 3 ? n : 0) &&
                    (!two || (p.fx_last.size() == n && p.fy_last.size() == n &&
                              p.fz_last.size() == (p.dimension == 3 ? n : 0))) &&
                    list.asideHistory().size() == list.aside().size() * width &&
                    std::all_of(list.aside().begin(), list.aside().end(),
                                [&](const Pair& q) { return q.i < q.j && q.j < p.fixed; }) &&
                    jump_to_ <= v.totalSteps() &&
                    flight_.fits(jump_to_, n - p.fixed);
    if (!ok) throw std::runtime_error("checkpoint: sleeping state differs from the particles");
  }

  SleepingConfig cfg_;
  double g_;
  std::uint64_t every_;
  double needed_;
  FreeFlight flight_;
  std::uint64_t next_check_, accounted_ = 0, free_steps_ = 0;
  bool pending_ = true;  // some sleeper's reference force is to be taken (NaN)
  // The jump under way (0: none): its end; flight_ holds its start and the free particles'
  // state there.
  std::uint64_t jump_to_ = 0;
  // Scratch: the sleepers waking this step, marks per particle.
  std::vector<std::uint32_t> woken_;
  std::vector<std::uint32_t> mark_;
  std::vector<double> slip2_;  // rest_measure "slip": contactSlip2 at the check (scratch)
};

}  // namespace

std::unique_ptr<Effect> makeSleeping(const JobConfig& c) { return std::make_unique<Sleeping>(c); }

void putSleepingFingerprint(ByteWriter& w, const JobConfig& c) { Sleeping::fingerprint(w, c); }

}  // namespace sandpile
