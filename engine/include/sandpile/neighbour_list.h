// Neighbour search: a cell list feeding a Verlet pair list with a skin. The pair list holds
// every pair (i < j, not both immovable) closer than r_i + r_j + skin at the last build, sorted
// by (i, j), with the contact history of each pair stored beside it. The list is rebuilt only
// when some particle has moved more than skin/2 since the last build (or particles were added
// or removed); histories of pairs still present are carried over. Because the list is sorted,
// the order in which contact forces are summed does not depend on when it was rebuilt.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "sandpile/byte_stream.h"
#include "sandpile/particles.h"

namespace sandpile {

struct Pair {
  std::uint32_t i, j;
  friend bool operator==(const Pair&, const Pair&) = default;
};

// Square (2D) or cubic (3D) cells; in 2D the grid has one layer (nz = 1, z = 0).
class CellList {
 public:
  // Bins all particles into cells of side >= cell_size covering their bounding box.
  template <int D>
  void build(const Particles& p, double cell_size);
  // Calls f(j) for every particle j in the 3x3 (x 3 in 3D) block of cells around (x, y, z).
  template <class F>
  void forEachNear(double x, double y, double z, F&& f) const {
    const int cx = cellX(x), cy = cellY(y), cz = cellZ(z);
    for (int zz = std::max(cz - 1, 0); zz <= std::min(cz + 1, nz_ - 1); ++zz)
      for (int yy = std::max(cy - 1, 0); yy <= std::min(cy + 1, ny_ - 1); ++yy)
        for (int xx = std::max(cx - 1, 0); xx <= std::min(cx + 1, nx_ - 1); ++xx) {
          const int c = (zz * ny_ + yy) * nx_ + xx;
          for (std::uint32_t k = start_[c]; k < start_[c + 1]; ++k) f(items_[k]);
        }
  }

 private:
  int cellX(double x) const { return std::clamp(static_cast<int>((x - x0_) * inv_), 0, nx_ - 1); }
  int cellY(double y) const { return std::clamp(static_cast<int>((y - y0_) * inv_), 0, ny_ - 1); }
  int cellZ(double z) const { return std::clamp(static_cast<int>((z - z0_) * inv_), 0, nz_ - 1); }
  double x0_ = 0, y0_ = 0, z0_ = 0, inv_ = 1;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  std::vector<std::uint32_t> start_, items_;
};

class NeighbourList {
 public:
  NeighbourList() = default;
  NeighbourList(double skin, int history_width) : skin_(skin), width_(history_width) {}

  // True when a rebuild is due: forced, or some mobile particle moved more than skin/2.
  bool needsRebuild(const Particles& p) const;
  void rebuild(const Particles& p);
  // After particles were removed: renumber pairs through old->new, then rebuild.
  void remap(const std::vector<std::uint32_t>& map);
  // After a permutation of the particles (freezing, sleeping): renumber pairs through
  // old->new, drop pairs of two now-fixed particles, restore the (i < j) order and sort; the
  // list stays valid (the build positions are renumbered too), as fixed particles do not move. A pair whose ends swapped keeps
  // its history in 2D (u_t integrates t.(v_i - v_j + spin) with t = (-n_y, n_x), n from i to
  // j: both t and the relative velocity change sign) and negates it in 3D (the shear vector
  // of i on j is minus that of j on i): historyFlipsOnSwap(dimension).
  // With keepAside(true) (effects.sleeping) a dropped pair is kept aside with its history,
  // renumbered with the others, and listed again, history and all, by the renumbering in
  // which one of its ends stops being fixed: a woken particle's contacts keep their springs.
  // old_fixed: the fixed prefix before the permutation. A set change moves a block next to its
  // neighbour set, so the map is the identity outside a window: only the pairs and set-aside
  // pairs with an end in it are touched (renumberWindow); a list without rows for these
  // particles takes the general path (renumberAll). Both give the same list, bit for bit.
  void renumber(const std::vector<std::uint32_t>& map, std::size_t old_fixed, std::size_t fixed,
                bool flip_on_swap);
  // The general path: every pair through the map, then sorted again.
  void renumberAll(const std::vector<std::uint32_t>& map, std::size_t fixed, bool flip_on_swap);
  void keepAside(bool on) { keep_aside_ = on; }
  // The pairs kept aside (both ends fixed, i < j, in no particular order) and their
  // histories; written and read by the sleeping effect's checkpoint section.
  std::vector<Pair>& aside() { return aside_; }
  const std::vector<Pair>& aside() const { return aside_; }
  std::vector<double>& asideHistory() { return aside_history_; }
  const std::vector<double>& asideHistory() const { return aside_history_; }
  static bool historyFlipsOnSwap(int dimension) { return dimension == 3; }
  void invalidate() { valid_ = false; }
  // A new skin, taking effect at the next rebuild (histories carried over as always).
  void setSkin(double skin) {
    skin_ = skin;
    valid_ = false;
  }

  const std::vector<Pair>& pairs() const { return pairs_; }
  // Pairs of particle i are pairs()[first()[i] .. first()[i + 1]) (size() + 1 entries).
  const std::vector<std::uint32_t>& first() const { return first_; }
  std::vector<double>& history() { return history_; }
  const std::vector<double>& history() const { return history_; }
  int historyWidth() const { return width_; }
  double skin() const { return skin_; }
  std::uint64_t builds() const { return builds_; }
  // Changes with every rebuild and renumbering: the pair indices a kernel selected from an
  // older generation are stale.
  std::uint64_t generation() const { return generation_; }

  // Brute-force O(N^2) list with the same criterion, for tests.
  static std::vector<Pair> bruteForce(const Particles& p, double skin);

  void serialize(ByteWriter& w) const;
  void deserialize(ByteReader& r);

 private:
  template <int D>
  void rebuildIn(const Particles& p);
  // renumber() when the map is the identity outside [lo, hi) and no particle outside it
  // changes between fixed and mobile.
  void renumberWindow(const std::vector<std::uint32_t>& map, std::size_t fixed, bool flip_on_swap,
                      std::size_t lo, std::size_t hi);
  void renumberReferences(const std::vector<std::uint32_t>& map, std::size_t lo, std::size_t hi);
  double skin_ = 0.2;
  int width_ = 0;
  bool valid_ = false;
  std::vector<Pair> pairs_;
  std::vector<std::uint32_t> first_;
  std::vector<double> history_;      // width_ values per pair
  bool keep_aside_ = false;
  std::vector<Pair> aside_;          // pairs of two fixed particles, kept (keepAside)
  std::vector<double> aside_history_;
  std::vector<double> x_ref_, y_ref_, z_ref_;  // positions at the last build (z: 3D only)
  std::uint64_t builds_ = 0;
  std::uint64_t generation_ = 0;  // derived, not checkpointed (a new kernel selects anew)
  CellList cells_;
  std::vector<Pair> scratch_pairs_;
  std::vector<double> scratch_history_;
};

}  // namespace sandpile
