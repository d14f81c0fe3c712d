// The particle sets, as Box2D's solver sets: one layout of the particle arrays in named ranges,
//
//   [ table | frozen | sleeping | awake ]
//
// The first three are immovable: Particles::fixed is their end, and that prefix is all the
// kernels, the integrator and the neighbour list know of the sets (nothing fixed is
// integrated, and no pair of two fixed particles is listed). The table is the scene's fixed
// particles (a new simulation counts every fixed particle of its initial state as the
// table's); frozen holds the initial pile's particles that freezing made part of the table for
// good (3D, scene.effects.freezing); sleeping those that sleeping stopped integrating until a
// partner moves (scene.effects.sleeping); awake the integrated rest.
//
// The counts live here and nowhere else; the sets change only through SimulationState's
// operations (simulation.h: move, removeAwake, addAwake), which keep the particle arrays, the
// neighbour list and the wall histories in step and return the renumbering, through which an
// effect carries its own indices.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace sandpile {

enum class ParticleSet : std::uint8_t { Table, Frozen, Sleeping, Awake };
inline constexpr std::size_t kParticleSetCount = 4;

// Indices [begin, end).
struct IndexRange {
  std::size_t begin = 0, end = 0;
  std::size_t size() const { return end - begin; }
  bool empty() const { return begin == end; }
  bool contains(std::size_t i) const { return i >= begin && i < end; }
};

class ParticleSets {
 public:
  // Every one of `fixed` immovable particles the table's, nothing frozen or asleep.
  static ParticleSets tableOf(std::size_t fixed) {
    ParticleSets s;
    s.counts_ = {fixed, 0, 0};
    return s;
  }
  // The particles of set s among `size` particles (the awake set runs to the end).
  IndexRange range(ParticleSet s, std::size_t size) const {
    std::size_t begin = 0;
    for (std::size_t k = 0; k < static_cast<std::size_t>(s); ++k) begin += counts_[k];
    return {begin, s == ParticleSet::Awake ? size : begin + counts_[static_cast<std::size_t>(s)]};
  }
  // The immovable particles: the table's, frozen and asleep (Particles::fixed).
  std::size_t immovable() const { return counts_[0] + counts_[1] + counts_[2]; }
  // The count of an immovable set.
  std::size_t count(ParticleSet s) const { return counts_.at(static_cast<std::size_t>(s)); }

  // A checkpoint's count of frozen or sleeping particles, taken from the table's share of the
  // `fixed` immovable ones; false (nothing changed) when the table's share cannot hold it.
  bool restore(ParticleSet s, std::size_t n) {
    if (s != ParticleSet::Frozen && s != ParticleSet::Sleeping) return false;
    const std::size_t k = static_cast<std::size_t>(s);
    const std::size_t table = counts_[0] + counts_[k];
    if (n > table) return false;
    counts_[0] = table - n;
    counts_[k] = n;
    return true;
  }
  // `n` particles move from set `from` to set `to` (SimulationState::move keeps the arrays in
  // step); the caller checked that `from` holds them.
  void transfer(ParticleSet from, ParticleSet to, std::size_t n) {
    if (from != ParticleSet::Awake) counts_[static_cast<std::size_t>(from)] -= n;
    if (to != ParticleSet::Awake) counts_[static_cast<std::size_t>(to)] += n;
  }

 private:
  std::array<std::size_t, 3> counts_{};  // table, frozen, sleeping; awake is the rest
};

}  // namespace sandpile
