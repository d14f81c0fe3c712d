#include "sandpile/neighbour_list.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sandpile {

namespace {
// Squared distance of particles i and j in dimension D.
template <int D>
double squaredDistance(const Particles& p, std::size_t i, std::size_t j) {
  const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
  if constexpr (D == 3) {
    const double dz = p.z[j] - p.z[i];
    return dx * dx + dy * dy + dz * dz;
  }
  return dx * dx + dy * dy;
}
}  // namespace

template <int D>
void CellList::build(const Particles& p, double cell_size) {
  const std::size_t n = p.size();
  double xmin = std::numeric_limits<double>::max(), ymin = xmin, zmin = 0;
  double xmax = std::numeric_limits<double>::lowest(), ymax = xmax, zmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, p.x[i]);
    xmax = std::max(xmax, p.x[i]);
    ymin = std::min(ymin, p.y[i]);
    ymax = std::max(ymax, p.y[i]);
  }
  if constexpr (D == 3) {
    zmin = std::numeric_limits<double>::max();
    zmax = std::numeric_limits<double>::lowest();
    for (std::size_t i = 0; i < n; ++i) {
      zmin = std::min(zmin, p.z[i]);
      zmax = std::max(zmax, p.z[i]);
    }
  }
  if (n == 0) xmin = xmax = ymin = ymax = zmin = zmax = 0;
  // Keep the grid O(N) even if a particle flies far away: grow the cells instead.
  double c = cell_size;
  const double maxCells = 4.0 * static_cast<double>(n) + 64.0;
  while (((xmax - xmin) / c + 1) * ((ymax - ymin) / c + 1) * (D == 3 ? (zmax - zmin) / c + 1 : 1) >
         maxCells)
    c *= 2;
  x0_ = xmin;
  y0_ = ymin;
  z0_ = zmin;
  inv_ = 1.0 / c;
  nx_ = static_cast<int>((xmax - xmin) * inv_) + 1;
  ny_ = static_cast<int>((ymax - ymin) * inv_) + 1;
  nz_ = D == 3 ? static_cast<int>((zmax - zmin) * inv_) + 1 : 1;
  start_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_ + 1, 0);
  items_.resize(n);
  std::vector<std::uint32_t> cellOf(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int layer = D == 3 ? cellZ(p.z[i]) : 0;
    cellOf[i] = static_cast<std::uint32_t>((layer * ny_ + cellY(p.y[i])) * nx_ + cellX(p.x[i]));
    ++start_[cellOf[i] + 1];
  }
  for (std::size_t c2 = 1; c2 < start_.size(); ++c2) start_[c2] += start_[c2 - 1];
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) items_[fill[cellOf[i]]++] = static_cast<std::uint32_t>(i);
}

bool NeighbourList::needsRebuild(const Particles& p) const {
  if (!valid_ || x_ref_.size() != p.size()) return true;
  return maxSquaredDisplacement(p, x_ref_, y_ref_, z_ref_) > 0.25 * skin_ * skin_;
}

void NeighbourList::rebuild(const Particles& p) {
  if (p.dimension == 3) return rebuildIn<3>(p);
  rebuildIn<2>(p);
}

template <int D>
void NeighbourList::rebuildIn(const Particles& p) {
  const std::size_t n = p.size();
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) rmax = std::max(rmax, p.radius[i]);
  cells_.build<D>(p, 2 * rmax + skin_);

  scratch_pairs_.clear();
  first_.assign(n + 1, 0);
  if (2 * p.fixed > n) {
    // Mostly fixed (a sleeping or frozen pile): every pair has a mobile end, so they are found
    // from the mobile ends only (a pair (i, j), i < j, from j: i is fixed or a mobile one
    // below it) and sorted: the same pairs in the same order, without a search around every
    // fixed particle.
    for (std::size_t j = p.fixed; j < n; ++j)
      cells_.forEachNear(p.x[j], p.y[j], D == 3 ? p.z[j] : 0.0, [&](std::uint32_t i) {
        if (i >= j) return;
        const double cut = p.radius[i] + p.radius[j] + skin_;
        if (squaredDistance<D>(p, i, j) < cut * cut) scratch_pairs_.push_back({i, static_cast<std::uint32_t>(j)});
      });
    std::sort(scratch_pairs_.begin(), scratch_pairs_.end(),
              [](const Pair& a, const Pair& b) { return a.i < b.i || (a.i == b.i && a.j < b.j); });
    for (const Pair& q : scratch_pairs_) ++first_[q.i + 1];
    for (std::size_t i = 0; i < n; ++i) first_[i + 1] += first_[i];
  } else {
    std::vector<std::uint32_t> near;
    for (std::size_t i = 0; i < n; ++i) {
      first_[i] = static_cast<std::uint32_t>(scratch_pairs_.size());
      near.clear();
      const bool iFixed = i < p.fixed;
      cells_.forEachNear(p.x[i], p.y[i], D == 3 ? p.z[i] : 0.0, [&](std::uint32_t j) {
        if (j <= i || (iFixed && j < p.fixed)) return;
        const double cut = p.radius[i] + p.radius[j] + skin_;
        if (squaredDistance<D>(p, i, j) < cut * cut) near.push_back(j);
      });
      std::sort(near.begin(), near.end());
      for (auto j : near) scratch_pairs_.push_back({static_cast<std::uint32_t>(i), j});
    }
    first_[n] = static_cast<std::uint32_t>(scratch_pairs_.size());
  }

  // Carry histories over by merging the two sorted lists.
  scratch_history_.assign(scratch_pairs_.size() * width_, 0.0);
  if (width_ > 0) {
    std::size_t a = 0;
    for (std::size_t b = 0; b < scratch_pairs_.size() && a < pairs_.size(); ++b) {
      const Pair q = scratch_pairs_[b];
      while (a < pairs_.size() &&
             (pairs_[a].i < q.i || (pairs_[a].i == q.i && pairs_[a].j < q.j)))
        ++a;
      if (a < pairs_.size() && pairs_[a] == q)
        for (int k = 0; k < width_; ++k) scratch_history_[b * width_ + k] = history_[a * width_ + k];
    }
  }
  pairs_.swap(scratch_pairs_);
  history_.swap(scratch_history_);
  x_ref_ = p.x;
  y_ref_ = p.y;
  if constexpr (D == 3) z_ref_ = p.z;
  valid_ = true;
  ++builds_;
  ++generation_;
}

void NeighbourList::remap(const std::vector<std::uint32_t>& map) {
  constexpr auto gone = std::numeric_limits<std::uint32_t>::max();
  std::size_t o = 0;
  for (std::size_t a = 0; a < pairs_.size(); ++a) {
    const auto i = map[pairs_[a].i], j = map[pairs_[a].j];
    if (i == gone || j == gone) continue;
    pairs_[o] = {i, j};  // the map is monotone, so the list stays sorted
    for (int k = 0; k < width_; ++k) history_[o * width_ + k] = history_[a * width_ + k];
    ++o;
  }
  pairs_.resize(o);
  history_.resize(o * width_);
  std::size_t k = 0;  // the set-aside pairs (two fixed ends: removal keeps them)
  for (std::size_t a = 0; a < aside_.size(); ++a) {
    const auto i = map[aside_[a].i], j = map[aside_[a].j];
    if (i == gone || j == gone) continue;
    aside_[k] = {i, j};
    for (int c = 0; c < width_; ++c) aside_history_[k * width_ + c] = aside_history_[a * width_ + c];
    ++k;
  }
  aside_.resize(k);
  aside_history_.resize(k * width_);
  valid_ = false;
}

void NeighbourList::renumber(const std::vector<std::uint32_t>& map, std::size_t old_fixed,
                             std::size_t fixed, bool flip_on_swap) {
  const std::size_t n = map.size();
  std::size_t lo = std::min(old_fixed, fixed), hi = std::max(old_fixed, fixed);
  for (std::size_t k = 0; k < lo; ++k)
    if (map[k] != k) {
      lo = k;
      break;
    }
  for (std::size_t k = n; k > hi; --k)
    if (map[k - 1] != k - 1) {
      hi = k;
      break;
    }
  const bool rows = first_.size() == n + 1 && first_[n] == pairs_.size() && x_ref_.size() == n &&
                    history_.size() == pairs_.size() * static_cast<std::size_t>(width_);
  if (!rows) return renumberAll(map, fixed, flip_on_swap);
  renumberWindow(map, fixed, flip_on_swap, lo, hi);
}

void NeighbourList::renumberWindow(const std::vector<std::uint32_t>& map, std::size_t fixed,
                                   bool flip_on_swap, std::size_t lo, std::size_t hi) {
  const std::size_t n = map.size(), w = static_cast<std::size_t>(width_);
  const auto in = [&](std::uint32_t k) { return k >= lo && k < hi; };
  // A pair through the map in (i < j) order, its history sign with it.
  struct Moved {
    Pair pair;
    const double* history;
    double sign;
  };
  const auto through = [&](const Pair& old, const double* h) {
    std::uint32_t i = map[old.i], j = map[old.j];
    const bool swapped = i > j;
    if (swapped) std::swap(i, j);
    return Moved{{i, j}, h, swapped && flip_on_swap ? -1.0 : 1.0};
  };
  const auto bothFixed = [&](const Pair& q) { return q.i < fixed && q.j < fixed; };
  // Set aside, in the general path's order: the old set-aside pairs that stay, then the listed
  // pairs that go, in list order. Pairs coming back are listed again (`back`, their histories
  // copied out first, as the set-aside ones are compacted in place).
  std::vector<Moved> back;
  std::vector<double> backHistory;
  std::size_t kept = 0;
  for (std::size_t a = 0; a < aside_.size(); ++a) {
    const Pair q = aside_[a];
    double* h = aside_history_.data() + a * w;
    double sign = 1.0;
    Pair now = q;
    if (in(q.i) || in(q.j)) {
      const Moved m = through(q, h);
      if (!bothFixed(m.pair)) {
        back.push_back({m.pair, nullptr, m.sign});
        backHistory.insert(backHistory.end(), h, h + w);
        continue;
      }
      now = m.pair;
      sign = m.sign;
    }
    aside_[kept] = now;
    double* to = aside_history_.data() + kept * w;
    for (std::size_t c = 0; c < w; ++c) to[c] = sign * h[c];
    ++kept;
  }
  aside_.resize(kept);
  aside_history_.resize(kept * w);
  for (std::size_t k = 0; k < back.size(); ++k) back[k].history = backHistory.data() + k * w;
  const auto putAside = [&](const Moved& m) {
    if (!keep_aside_) return;
    aside_.push_back(m.pair);
    for (std::size_t c = 0; c < w; ++c) aside_history_.push_back(m.sign * m.history[c]);
  };
  // Listed pairs with an end in the window, by their new rows: rows below lo (their i does not
  // move; their j may), rows in the window. Rows from hi on do not change at all.
  std::vector<Moved> below, inside;
  std::vector<std::uint8_t> touched(lo, 0);  // rows below lo whose order may change
  for (std::size_t a = 0; a < first_[hi]; ++a) {
    const Pair& q = pairs_[a];
    if (!in(q.i) && !in(q.j)) continue;
    if (q.i < lo) touched[q.i] = 1;
    const Moved m = through(q, history_.data() + a * w);
    if (bothFixed(m.pair)) putAside(m);
    else (m.pair.i < lo ? below : inside).push_back(m);
  }
  for (const Moved& m : back) {
    if (m.pair.i < lo) {
      below.push_back(m);
    } else {
      inside.push_back(m);
    }
  }
  const auto byPair = [](const Moved& a, const Moved& b) {
    return a.pair.i != b.pair.i ? a.pair.i < b.pair.i : a.pair.j < b.pair.j;
  };
  std::sort(below.begin(), below.end(), byPair);
  std::sort(inside.begin(), inside.end(), byPair);
  for (const Moved& m : below) touched[m.pair.i] = 1;  // rows gaining a pair set aside before
  // The new list: rows below lo (untouched rows copied, touched rows merged with `below`),
  // the window's rows, then the unchanged tail.
  std::vector<Pair>& pairs = scratch_pairs_;
  std::vector<double>& history = scratch_history_;
  pairs.clear();
  history.clear();
  pairs.reserve(pairs_.size() + back.size());
  history.reserve(history_.size() + back.size() * w);
  std::vector<std::uint32_t> first(n + 1, 0);
  const auto emit = [&](const Pair& q, const double* h, double sign) {
    pairs.push_back(q);
    for (std::size_t c = 0; c < w; ++c) history.push_back(sign * h[c]);
  };
  // Untouched rows are copied a run of rows at a time.
  const auto copyRows = [&](std::size_t from, std::size_t to) {  // old rows [from, to)
    pairs.insert(pairs.end(), pairs_.begin() + first_[from], pairs_.begin() + first_[to]);
    history.insert(history.end(), history_.begin() + static_cast<std::ptrdiff_t>(first_[from] * w),
                   history_.begin() + static_cast<std::ptrdiff_t>(first_[to] * w));
  };
  std::size_t b = 0, run = 0;  // run: the first untouched row not copied yet
  std::vector<Moved> row;
  for (std::size_t i = 0; i < lo; ++i) {
    if (!touched[i]) {
      first[i] = static_cast<std::uint32_t>(pairs.size() + first_[i] - first_[run]);
      continue;
    }
    copyRows(run, i);
    run = i + 1;
    first[i] = static_cast<std::uint32_t>(pairs.size());
    row.clear();
    for (std::uint32_t a = first_[i]; a < first_[i + 1]; ++a)
      if (!in(pairs_[a].j)) row.push_back({pairs_[a], history_.data() + a * w, 1.0});
    for (; b < below.size() && below[b].pair.i == i; ++b) row.push_back(below[b]);
    std::sort(row.begin(), row.end(), byPair);
    for (const Moved& m : row) emit(m.pair, m.history, m.sign);
  }
  copyRows(run, lo);
  std::size_t k = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    first[i] = static_cast<std::uint32_t>(pairs.size());
    for (; k < inside.size() && inside[k].pair.i == i; ++k) emit(inside[k].pair, inside[k].history, inside[k].sign);
  }
  const std::size_t tail = pairs.size();
  pairs.insert(pairs.end(), pairs_.begin() + first_[hi], pairs_.end());
  history.insert(history.end(), history_.begin() + static_cast<std::ptrdiff_t>(first_[hi] * w), history_.end());
  for (std::size_t i = hi; i <= n; ++i) first[i] = static_cast<std::uint32_t>(first_[i] - first_[hi] + tail);
  pairs_.swap(pairs);
  history_.swap(history);
  first_.swap(first);
  renumberReferences(map, lo, hi);
  ++generation_;
}

void NeighbourList::renumberReferences(const std::vector<std::uint32_t>& map, std::size_t lo, std::size_t hi) {
  for (std::vector<double>* ref : {&x_ref_, &y_ref_, &z_ref_}) {
    if (ref->size() != map.size()) continue;
    std::vector<double> moved(ref->begin() + static_cast<std::ptrdiff_t>(lo), ref->begin() + static_cast<std::ptrdiff_t>(hi));
    for (std::size_t k = lo; k < hi; ++k) (*ref)[map[k]] = moved[k - lo];
  }
}

void NeighbourList::renumberAll(const std::vector<std::uint32_t>& map, std::size_t fixed,
                                bool flip_on_swap) {
  std::vector<Pair> pairs, aside;
  std::vector<double> history, asideHistory;
  pairs.reserve(pairs_.size() + aside_.size());
  history.reserve(history_.size() + aside_history_.size());
  // Each pair through the map, in the (i < j) order; two fixed ends: aside (when kept) or
  // gone; otherwise listed.
  auto place = [&](const Pair& old, const double* h) {
    std::uint32_t i = map[old.i], j = map[old.j];
    const bool swapped = i > j;
    if (swapped) std::swap(i, j);
    const double sign = swapped && flip_on_swap ? -1.0 : 1.0;
    const bool bothFixed = i < fixed && j < fixed;
    if (bothFixed && !keep_aside_) return;
    (bothFixed ? aside : pairs).push_back({i, j});
    std::vector<double>& to = bothFixed ? asideHistory : history;
    for (int c = 0; c < width_; ++c) to.push_back(sign * h[c]);
  };
  for (std::size_t a = 0; a < aside_.size(); ++a) place(aside_[a], aside_history_.data() + a * width_);
  for (std::size_t a = 0; a < pairs_.size(); ++a) place(pairs_[a], history_.data() + a * width_);
  // Back in (i, j) order: counted by i (the rows), each row sorted by j (rows are short).
  const std::size_t n = map.size();
  first_.assign(n + 1, 0);
  for (const Pair& q : pairs) ++first_[q.i + 1];
  for (std::size_t i = 0; i < n; ++i) first_[i + 1] += first_[i];
  std::vector<std::uint32_t> order(pairs.size()), next(first_.begin(), first_.end() - 1);
  for (std::size_t k = 0; k < pairs.size(); ++k) order[next[pairs[k].i]++] = static_cast<std::uint32_t>(k);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t a = first_[i] + 1; a < first_[i + 1]; ++a)
      for (std::uint32_t b = a; b > first_[i] && pairs[order[b - 1]].j > pairs[order[b]].j; --b)
        std::swap(order[b - 1], order[b]);
  pairs_.resize(pairs.size());
  history_.resize(history.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t b = order[k];
    pairs_[k] = pairs[b];
    for (int c = 0; c < width_; ++c) history_[k * width_ + c] = history[b * width_ + c];
  }
  aside_.swap(aside);
  aside_history_.swap(asideHistory);
  // The list stays valid: nothing moved, every pair within reach of the last build is listed
  // or (two fixed ends, which no longer move) aside or of no interest, and the positions of
  // that build follow their particles. The candidates are selected again (new indices).
  for (std::vector<double>* ref : {&x_ref_, &y_ref_, &z_ref_}) {
    if (ref->size() != n) continue;
    std::vector<double> moved(n);
    for (std::size_t k = 0; k < n; ++k) moved[map[k]] = (*ref)[k];
    ref->swap(moved);
  }
  if (x_ref_.size() != n) valid_ = false;
  ++generation_;
}

std::vector<Pair> NeighbourList::bruteForce(const Particles& p, double skin) {
  std::vector<Pair> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if (i < p.fixed && j < p.fixed) continue;
      const double cut = p.radius[i] + p.radius[j] + skin;
      const double d2 = p.dimension == 3 ? squaredDistance<3>(p, i, j) : squaredDistance<2>(p, i, j);
      if (d2 < cut * cut)
        out.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    }
  return out;
}

void NeighbourList::serialize(ByteWriter& w) const {
  w.put(skin_);
  w.put<std::int32_t>(width_);
  w.put<std::uint8_t>(valid_);
  w.putVector(pairs_);
  w.putVector(first_);
  w.putVector(history_);
  w.putVector(x_ref_);
  w.putVector(y_ref_);
  w.putVector(z_ref_);
  w.put(builds_);
}

void NeighbourList::deserialize(ByteReader& r) {
  skin_ = r.get<double>();
  width_ = r.get<std::int32_t>();
  valid_ = r.get<std::uint8_t>() != 0;
  r.getVector(pairs_);
  r.getVector(first_);
  r.getVector(history_);
  r.getVector(x_ref_);
  r.getVector(y_ref_);
  r.getVector(z_ref_);
  builds_ = r.get<std::uint64_t>();
  ++generation_;  // whatever a kernel selected before is stale
  // Damaged bytes must not leave lists that index out of their own arrays.
  if (width_ < 0 || history_.size() != pairs_.size() * static_cast<std::size_t>(width_) ||
      y_ref_.size() != x_ref_.size() || (!z_ref_.empty() && z_ref_.size() != x_ref_.size()))
    throw std::runtime_error("neighbour list: arrays of inconsistent lengths");
}

}  // namespace sandpile
