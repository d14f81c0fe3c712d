// The particle sets' operations on the state (sandpile/particle_sets.h, SimulationState in
// simulation.h): the one place where particles change set, leave or arrive, so that the
// particle arrays, the neighbour list and the wall histories stay in step.
#include <stdexcept>
#include <string>

#include "sandpile/simulation.h"

namespace sandpile {

SimulationState::Moved SimulationState::move(const std::vector<std::uint32_t>& members, ParticleSet from,
                                             ParticleSet to) {
  const std::size_t n = particles.size();
  const IndexRange source = set(from);
  std::vector<std::uint8_t> moving(n, 0);
  std::uint32_t previous = 0;
  for (std::size_t k = 0; k < members.size(); ++k) {
    const std::uint32_t i = members[k];
    if (!source.contains(i) || (k > 0 && i <= previous))
      throw std::logic_error("particle sets: move of particle " + std::to_string(i) +
                             ", not an ascending member of its set");
    moving[i] = 1;
    previous = i;
  }
  // The new order, set by set; the moved block joins `to` on the side that faces `from`.
  const bool before = static_cast<int>(to) < static_cast<int>(from);
  std::vector<std::uint32_t> order;
  order.reserve(n);
  for (std::size_t s = 0; s < kParticleSetCount; ++s) {
    const ParticleSet name = static_cast<ParticleSet>(s);
    if (name == to && !before) order.insert(order.end(), members.begin(), members.end());
    const IndexRange r = set(name);
    for (std::size_t i = r.begin; i < r.end; ++i)
      if (!moving[i]) order.push_back(static_cast<std::uint32_t>(i));
    if (name == to && before) order.insert(order.end(), members.begin(), members.end());
  }
  sets.transfer(from, to, members.size());
  const std::size_t fixed = sets.immovable(), oldFixed = particles.fixed;
  Moved moved;
  moved.map = particles.permute(order, fixed);
  neighbours.renumber(moved.map, oldFixed, fixed, NeighbourList::historyFlipsOnSwap(particles.dimension));
  // The wall histories over the window where the order is not the identity.
  std::size_t lo = 0, hi = n;
  while (lo < n && order[lo] == lo) ++lo;
  while (hi > lo && order[hi - 1] == hi - 1) --hi;
  const std::size_t w = wallWidth();
  std::vector<double> permuted((hi - lo) * w);
  for (auto& h : wall_history) {
    for (std::size_t k = lo; k < hi; ++k)
      for (std::size_t c = 0; c < w; ++c) permuted[(k - lo) * w + c] = h[order[k] * w + c];
    std::copy(permuted.begin(), permuted.end(), h.begin() + static_cast<std::ptrdiff_t>(lo * w));
  }
  const IndexRange target = set(to);
  moved.range = before ? IndexRange{target.end - members.size(), target.end}
                       : IndexRange{target.begin, target.begin + members.size()};
  return moved;
}

std::vector<std::uint32_t> SimulationState::removeAwake(const std::vector<std::uint8_t>& keep) {
  for (std::size_t i = 0; i < particles.fixed; ++i)
    if (!keep[i]) throw std::logic_error("particle sets: removal of immovable particle " + std::to_string(i));
  const std::vector<std::uint32_t> map = particles.compact(keep);
  neighbours.remap(map);
  const std::size_t w = wallWidth();
  for (auto& h : wall_history) {
    std::size_t o = 0;
    for (std::size_t i = 0; i < keep.size(); ++i)
      if (keep[i])
        for (std::size_t c = 0; c < w; ++c) h[o++] = h[i * w + c];
    h.resize(o);
  }
  return map;
}

std::size_t SimulationState::addAwake(double x, double y, double z, double r) {
  const std::size_t i = particles.dimension == 3 ? particles.addSphere(x, y, z, r, false)
                                                 : particles.addDisk(x, y, r, false);
  for (auto& h : wall_history) h.resize(h.size() + wallWidth(), 0.0);
  neighbours.invalidate();
  return i;
}

}  // namespace sandpile
