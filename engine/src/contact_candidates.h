// The candidate-selection kernel: which pairs of the Verlet list the force kernels resolve.
//
// Contact candidates are the pairs of the Verlet list closer than r_i + r_j + margin when
// they were selected. They are reselected when the list was rebuilt or some particle has moved
// more than margin/2 since, so every touching pair is a candidate; in a settled w = 80 pile
// 1547 of 1669 candidates touch (of 2312 listed pairs), so the force kernels treat them all
// alike, without branching (a candidate out of contact contributes exact zeros, which change
// no sum, and gets a zero history).
// Candidates keep the list's order: the summation order is that of the sorted list. They are
// derived state: reselecting at any time gives the same forces, so checkpoints omit them.
#pragma once

#include <cstdint>
#include <vector>

#include "sandpile/neighbour_list.h"
#include "sandpile/particles.h"

namespace sandpile {

struct ContactCandidates {
  std::vector<std::uint32_t> pairs;    // list indices of the candidates, in list order
  std::vector<double> x_ref, y_ref, z_ref;  // positions when they were selected (z: 3D)
  std::uint64_t build = ~0ULL;         // the list generation they were selected from
};

// Measured on the w = 80 pile, settled and fed at T = 2: 0.01 is faster than 0.02 and 0.05
// (fewer candidates outweigh more frequent reselection); 0.005 is not measurably faster.
// In 3D (settled w = 30 pile: 7619 candidates at 0.01, 6825 of them touching) 0.004 is a
// few per cent faster than 0.01 and 0.002 slower.
template <int D>
inline constexpr double kCandidateMargin = D == 3 ? 0.004 : 0.01;  // [d]

template <int D>
bool candidatesStale(const ContactCandidates& cand, const Particles& p, const NeighbourList& list) {
  if (cand.build != list.generation() || cand.x_ref.size() != p.size()) return true;
  return maxSquaredDisplacement(p, cand.x_ref, cand.y_ref, cand.z_ref) >
         0.25 * kCandidateMargin<D> * kCandidateMargin<D>;
}

// Reselects the candidates; the history (HistoryWidth values per pair) of a pair left out is
// zeroed, since it does not touch.
template <int D, int HistoryWidth>
void selectCandidates(ContactCandidates& cand, const Particles& p, NeighbourList& list) {
  constexpr double margin = kCandidateMargin<D>;
  const Pair* __restrict pairs = list.pairs().data();
  const std::size_t np = list.pairs().size();
  [[maybe_unused]] double* __restrict hist = list.history().data();
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  [[maybe_unused]] const double* __restrict z = p.z.data();
  const double* __restrict r = p.radius.data();
  cand.pairs.resize(np);
  std::uint32_t* __restrict out = cand.pairs.data();
  std::size_t n = 0;
  for (std::size_t k = 0; k < np; ++k) {
    const std::uint32_t i = pairs[k].i, j = pairs[k].j;
    const double dx = x[j] - x[i], dy = y[j] - y[i];
    double d2 = dx * dx + dy * dy;
    if constexpr (D == 3) d2 += (z[j] - z[i]) * (z[j] - z[i]);
    const double reach = r[i] + r[j] + margin;
    const bool near = d2 < reach * reach;
    out[n] = static_cast<std::uint32_t>(k);  // written always, kept by advancing n
    n += near;
    // A pair left out does not touch: zero history (a multiply, so that no branch is generated).
    for (int c = 0; c < HistoryWidth; ++c) hist[k * HistoryWidth + c] *= static_cast<double>(near);
  }
  cand.pairs.resize(n);
  cand.x_ref = p.x;
  cand.y_ref = p.y;
  if constexpr (D == 3) cand.z_ref = p.z;
  cand.build = list.generation();
}

}  // namespace sandpile
