// The particle sets (sandpile/particle_sets.h) and the state's one move operation: after
// every move, removal and arrival the sets hold exactly the particles they should, in order,
// every per-particle value follows its particle (by id), the wall histories too, and the
// neighbour list is the one a rebuild from scratch gives, with the pairs of two fixed
// particles set aside (history and all) and listed again when one end leaves the fixed prefix.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <stdexcept>
#include <vector>

#include "sandpile/simulation.h"

using namespace sandpile;

namespace {

// A row of 12 touching disks on one wall's history: 2 table disks, 10 awake; every value
// derived from the id, so that each can be checked after a renumbering.
SimulationState rowOfDisks() {
  SimulationState s;
  for (int k = 0; k < 12; ++k) s.particles.addDisk(k * 0.95, 0.0, 0.5, k < 2);
  s.particles.fixed = 2;
  for (std::size_t i = 0; i < s.particles.size(); ++i) s.particles.vx[i] = 0.01 * static_cast<double>(s.particles.id[i]);
  s.sets = ParticleSets::tableOf(2);
  s.neighbours = NeighbourList(0.2, 1);
  s.neighbours.keepAside(true);
  s.neighbours.rebuild(s.particles);
  s.wall_history.assign(1, std::vector<double>(s.particles.size()));
  for (std::size_t i = 0; i < s.particles.size(); ++i) s.wall_history[0][i] = 100.0 + static_cast<double>(s.particles.id[i]);
  // Each pair's history: 1000 a + b of the ids of its ends (2D: independent of the order).
  for (std::size_t k = 0; k < s.neighbours.pairs().size(); ++k) {
    const Pair& q = s.neighbours.pairs()[k];
    const auto a = std::min(s.particles.id[q.i], s.particles.id[q.j]), b = std::max(s.particles.id[q.i], s.particles.id[q.j]);
    s.neighbours.history()[k] = 1000.0 * static_cast<double>(a) + static_cast<double>(b);
  }
  return s;
}

std::vector<std::uint64_t> idsOf(const SimulationState& s, ParticleSet set) {
  std::vector<std::uint64_t> out;
  const IndexRange r = s.set(set);
  for (std::size_t i = r.begin; i < r.end; ++i) out.push_back(s.particles.id[i]);
  return out;
}

// What every test checks after a change: the fixed prefix is the immovable sets, values and
// histories follow their ids, and the list (with the pairs aside) is a fresh build's.
void expectConsistent(const SimulationState& s) {
  const Particles& p = s.particles;
  EXPECT_EQ(p.fixed, s.sets.immovable());
  EXPECT_EQ(s.set(ParticleSet::Awake).begin, p.fixed);
  EXPECT_EQ(s.set(ParticleSet::Awake).end, p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_DOUBLE_EQ(p.vx[i], 0.01 * static_cast<double>(p.id[i])) << i;
    EXPECT_DOUBLE_EQ(p.x[i], 0.95 * static_cast<double>(p.id[i])) << i;
    EXPECT_DOUBLE_EQ(s.wall_history[0][i], 100.0 + static_cast<double>(p.id[i])) << i;
  }
  NeighbourList fresh(0.2, 1);
  fresh.rebuild(p);
  EXPECT_EQ(s.neighbours.pairs(), fresh.pairs());
  std::map<std::pair<std::uint64_t, std::uint64_t>, double> history;
  auto record = [&](const std::vector<Pair>& pairs, const std::vector<double>& h) {
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto a = p.id[pairs[k].i], b = p.id[pairs[k].j];
      history[{std::min(a, b), std::max(a, b)}] = h[k];
    }
  };
  record(s.neighbours.pairs(), s.neighbours.history());
  record(s.neighbours.aside(), s.neighbours.asideHistory());
  for (const auto& [ids, h] : history) EXPECT_DOUBLE_EQ(h, 1000.0 * static_cast<double>(ids.first) + static_cast<double>(ids.second));
  // The row's 11 touching pairs, in the list or aside, except the table's own (never listed).
  EXPECT_EQ(history.size(), 10u);
}

}  // namespace

TEST(ParticleSets, RangesFollowTheCounts) {
  ParticleSets sets = ParticleSets::tableOf(5);
  EXPECT_EQ(sets.range(ParticleSet::Table, 9).size(), 5u);
  EXPECT_TRUE(sets.range(ParticleSet::Frozen, 9).empty());
  EXPECT_EQ(sets.range(ParticleSet::Awake, 9).begin, 5u);
  ASSERT_TRUE(sets.restore(ParticleSet::Frozen, 2));
  ASSERT_TRUE(sets.restore(ParticleSet::Sleeping, 1));
  EXPECT_EQ(sets.range(ParticleSet::Table, 9).end, 2u);
  EXPECT_EQ(sets.range(ParticleSet::Frozen, 9).begin, 2u);
  EXPECT_EQ(sets.range(ParticleSet::Sleeping, 9).begin, 4u);
  EXPECT_EQ(sets.immovable(), 5u);
  // A checkpoint's count the table cannot hold is refused, and changes nothing.
  EXPECT_FALSE(sets.restore(ParticleSet::Sleeping, 4));
  EXPECT_FALSE(sets.restore(ParticleSet::Table, 1));
  EXPECT_EQ(sets.count(ParticleSet::Sleeping), 1u);
  EXPECT_EQ(sets.count(ParticleSet::Table), 2u);
}

// Sleep, freeze, wake and remove, in the orders the effects rely on.
TEST(ParticleSets, MovesKeepEverythingInStep) {
  SimulationState s = rowOfDisks();
  expectConsistent(s);
  // Ids 4, 5, 6 fall asleep: they join the sleeping set at its end (it is before awake).
  auto moved = s.move({4, 5, 6}, ParticleSet::Awake, ParticleSet::Sleeping);
  EXPECT_EQ(idsOf(s, ParticleSet::Sleeping), (std::vector<std::uint64_t>{4, 5, 6}));
  EXPECT_EQ(moved.range.begin, 2u);
  EXPECT_EQ(moved.range.end, 5u);
  EXPECT_EQ(moved.map[4], 2u);
  EXPECT_EQ(moved.map[2], 5u);  // id 2, the first awake, after the sleepers
  EXPECT_FALSE(s.neighbours.aside().empty());  // (4,5) and (5,6) are aside
  expectConsistent(s);
  // Ids 9 and 10 freeze: frozen comes before sleeping, which keeps its order.
  const std::size_t i9 = std::find(s.particles.id.begin(), s.particles.id.end(), 9u) - s.particles.id.begin();
  moved = s.move({static_cast<std::uint32_t>(i9), static_cast<std::uint32_t>(i9 + 1)}, ParticleSet::Awake, ParticleSet::Frozen);
  EXPECT_EQ(idsOf(s, ParticleSet::Table), (std::vector<std::uint64_t>{0, 1}));
  EXPECT_EQ(idsOf(s, ParticleSet::Frozen), (std::vector<std::uint64_t>{9, 10}));
  EXPECT_EQ(idsOf(s, ParticleSet::Sleeping), (std::vector<std::uint64_t>{4, 5, 6}));
  EXPECT_EQ(idsOf(s, ParticleSet::Awake), (std::vector<std::uint64_t>{2, 3, 7, 8, 11}));
  EXPECT_EQ(moved.range.begin, 2u);
  expectConsistent(s);
  // Id 5 wakes: it joins awake at its beginning; its pairs with 4 and 6 come back listed.
  const IndexRange sleeping = s.set(ParticleSet::Sleeping);
  moved = s.move({static_cast<std::uint32_t>(sleeping.begin + 1)}, ParticleSet::Sleeping, ParticleSet::Awake);
  EXPECT_EQ(idsOf(s, ParticleSet::Sleeping), (std::vector<std::uint64_t>{4, 6}));
  EXPECT_EQ(idsOf(s, ParticleSet::Awake), (std::vector<std::uint64_t>{5, 2, 3, 7, 8, 11}));
  EXPECT_EQ(moved.range.begin, s.set(ParticleSet::Awake).begin);
  expectConsistent(s);
  // Ids 3 and 11 fall off: the sets keep their counts, the survivors their values.
  std::vector<std::uint8_t> keep(s.particles.size(), 1);
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = s.particles.id[i] != 3 && s.particles.id[i] != 11;
  s.removeAwake(keep);
  EXPECT_EQ(idsOf(s, ParticleSet::Awake), (std::vector<std::uint64_t>{5, 2, 7, 8}));
  EXPECT_EQ(s.sets.immovable(), 6u);  // 2 table, 2 frozen, 2 asleep
  // A drop arrives at the end, awake, its wall history zero.
  const std::size_t i = s.addAwake(20.0, 5.0, 0.0, 0.5);
  EXPECT_EQ(i, s.particles.size() - 1);
  EXPECT_EQ(s.wall_history[0].size(), s.particles.size());
  EXPECT_EQ(s.wall_history[0][i], 0.0);
  EXPECT_EQ(s.set(ParticleSet::Awake).end, s.particles.size());
}

TEST(ParticleSets, RefusesWhatWouldBreakTheLayout) {
  SimulationState s = rowOfDisks();
  // Not members of the set named, or not ascending.
  EXPECT_THROW(s.move({0}, ParticleSet::Awake, ParticleSet::Sleeping), std::logic_error);
  EXPECT_THROW(s.move({5, 4}, ParticleSet::Awake, ParticleSet::Sleeping), std::logic_error);
  EXPECT_THROW(s.move({4}, ParticleSet::Sleeping, ParticleSet::Awake), std::logic_error);
  // The table's particles are not removed.
  std::vector<std::uint8_t> keep(s.particles.size(), 1);
  keep[1] = 0;
  EXPECT_THROW(s.removeAwake(keep), std::logic_error);
  expectConsistent(s);
}

// The windowed renumbering (NeighbourList::renumber: only the pairs with an end where the
// map is not the identity are touched) gives the general path's list bit for bit: pairs, rows,
// histories (with their signs when the ends swap order) and the pairs set aside, in order.
// 400 random set changes on a patch of 90 touching disks: wakes of a random subset of the
// sleepers, sleeps of a random subset of the awake, as SimulationState::move orders them.
TEST(ParticleSets, WindowedRenumberingIsTheGeneralOne) {
  Particles p;
  for (int row = 0; row < 6; ++row)
    for (int k = 0; k < 15; ++k) p.addDisk(k * 0.98 + 0.49 * (row % 2), row * 0.85, 0.5, false);
  const std::size_t n = p.size(), table = 3;
  std::uint64_t rng = 12345;
  const auto next = [&] {
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return rng >> 33;
  };
  for (const auto& [width, flip] : {std::pair{1, false}, std::pair{3, true}}) {
    NeighbourList fast(0.2, width), general(0.2, width);
    for (NeighbourList* list : {&fast, &general}) {
      list->keepAside(true);
      p.fixed = table;
      list->rebuild(p);
      for (std::size_t k = 0; k < list->history().size(); ++k) list->history()[k] = static_cast<double>(k % 97) + 0.5;
    }
    std::size_t fixed = table;
    for (int change = 0; change < 400; ++change) {
      const bool wake = fixed > table && (fixed == n || next() % 2);
      const std::size_t begin = wake ? table : fixed, end = wake ? fixed : n;
      std::vector<std::uint32_t> members;
      const std::size_t share = 1 + next() % 4;  // about 1/2 .. 1/16 of the set, or one
      for (std::size_t i = begin; i < end; ++i)
        if (next() % (2 * share * share) == 0) members.push_back(static_cast<std::uint32_t>(i));
      if (members.empty()) members.push_back(static_cast<std::uint32_t>(begin + next() % (end - begin)));
      std::vector<std::uint8_t> moving(n, 0);
      for (const std::uint32_t i : members) moving[i] = 1;
      // As move() orders them: the moved block joins the other set on the side facing it.
      std::vector<std::uint32_t> order;
      for (std::uint32_t i = 0; i < fixed; ++i)
        if (!moving[i]) order.push_back(i);
      if (!wake) order.insert(order.end(), members.begin(), members.end());
      if (wake) order.insert(order.end(), members.begin(), members.end());
      for (std::uint32_t i = static_cast<std::uint32_t>(fixed); i < n; ++i)
        if (!moving[i]) order.push_back(i);
      std::vector<std::uint32_t> map(n);
      for (std::uint32_t k = 0; k < n; ++k) map[order[k]] = k;
      const std::size_t newFixed = wake ? fixed - members.size() : fixed + members.size();
      fast.renumber(map, fixed, newFixed, flip);
      general.renumberAll(map, newFixed, flip);
      fixed = newFixed;
      ASSERT_EQ(fast.pairs().size(), general.pairs().size()) << change;
      for (std::size_t k = 0; k < fast.pairs().size(); ++k) {
        ASSERT_EQ(fast.pairs()[k].i, general.pairs()[k].i) << change << " pair " << k;
        ASSERT_EQ(fast.pairs()[k].j, general.pairs()[k].j) << change << " pair " << k;
      }
      ASSERT_EQ(fast.first(), general.first()) << change;
      ASSERT_EQ(fast.history(), general.history()) << change;
      ASSERT_EQ(fast.aside().size(), general.aside().size()) << change;
      for (std::size_t k = 0; k < fast.aside().size(); ++k) {
        ASSERT_EQ(fast.aside()[k].i, general.aside()[k].i) << change << " aside " << k;
        ASSERT_EQ(fast.aside()[k].j, general.aside()[k].j) << change << " aside " << k;
      }
      ASSERT_EQ(fast.asideHistory(), general.asideHistory()) << change;
    }
  }
}
