#include "sandpile/fingerprint.h"

#include "sandpile/byte_stream.h"
#include "sandpile/contact_law_table.h"
#include "effects.h"

namespace sandpile {
namespace {

void putPileScene(ByteWriter& w, const JobConfig& c) {
  // The pile's seed in run.seed's place: a lattice pile of scene.pile.seed S is the lattice
  // pile of run.seed S, the same bytes and the same key, as before when the seed is absent.
  const SceneConfig& s = c.scene;
  if (s.dimension != 2) w.put<std::int32_t>(s.dimension);  // absent in 2D, as before
  w.put(s.table_width);
  w.put<std::uint8_t>(s.table);
  w.put(s.radius_min);
  w.put(s.radius_max);
  w.put(s.contact.k_n);
  w.put(s.contact.eta_n);
  w.put(s.contact.k_t);
  if (s.contact.eta_t != 0) w.put(s.contact.eta_t);  // absent when 0: older snapshots stay valid
  w.put(s.contact.mu);
  w.put<std::uint8_t>(s.effects.gravity);
  // The laws as the old fields wrote them (the law table's codes), so that every stored job
  // and pile keeps its fingerprint; a new law has a code of its own.
  w.put<std::uint8_t>(lawInfo(s.contact.normal).fingerprint_code);
  w.put<std::int32_t>(lawInfo(s.contact.tangential).fingerprint_code);
  w.put<std::uint8_t>(s.effects.rotation);
  w.put<std::uint8_t>(s.effects.removal);
  w.put(s.pile.slope);
  w.put(s.pile.lattice_spacing);
  w.put(s.pile.settle_time);
  w.put<std::uint64_t>(s.walls.size());
  for (const Wall& wall : s.walls) w.put(wall);
  w.put(s.removal_depth);
  if (s.removal_interval != 0.1) w.put(s.removal_interval);  // absent at the old cadence
  w.put<std::uint8_t>(s.initial_pile);
  w.put(c.run.dt);
  w.put<std::int32_t>(static_cast<std::int32_t>(c.run.integrator));
  w.put(c.run.skin);
  w.put(pileSeed(c));
  // The fed preparation (absent for "lattice": every lattice key is unchanged): its fields and
  // the feeding it uses (scene.feed's drop height, position and exclusion; the interval is its
  // own, or the run's with feed_at_run_interval; removal is on).
  const PileConfig& p = s.pile;
  if (p.preparation == PilePreparation::Fed) {
    w.put<std::uint32_t>(0x6465'6566);  // "fede"
    // The interval the drops come at: a pile fed at the run's own T is the pile of that
    // feed_interval (the same drops), so both share one key.
    w.put(preparationFeedInterval(s));
    w.put(p.drift_window);
    w.put(p.drift_windows);
    w.put(p.count_tolerance);
    w.put(p.slope_tolerance);
    w.put(p.feed_max_time);
    w.put(s.feed.height);
    w.put<std::int32_t>(static_cast<std::int32_t>(s.feed.position));
    w.put(s.feed.exclusion);
  }
}

std::uint64_t hashOf(ByteWriter& w) { return fnv1a(w.bytes().data(), w.bytes().size()); }

}  // namespace

std::uint64_t pileFingerprint(const JobConfig& c) {
  ByteWriter w;
  w.put<std::uint32_t>(3);  // bump when the pile builder or the snapshot format changes
                            // (3: the snapshot records the dimension)
  putPileScene(w, c);
  return hashOf(w);
}

std::uint64_t runFingerprint(const JobConfig& c) {
  ByteWriter w;
  putPileScene(w, c);
  // The run's own seed, when the pile has another (absent otherwise: the pile's is run.seed).
  if (c.scene.pile.seed) {
    w.put<std::uint32_t>(0x6465'6573);  // "seed"
    w.put(c.run.seed);
  }
  putEffectsFingerprint(w, c);  // each effect's own part (effects.h)
  return hashOf(w);
}

}  // namespace sandpile
