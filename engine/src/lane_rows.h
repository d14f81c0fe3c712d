// The lane layer of the contact kernels, beside sandpile/lanes.h (the arithmetic): packed
// per-particle rows, their transposes into lanes, column loads and stores, and the one width
// dispatch every kernel runs through (four AVX lanes where the CPU has them, then two SSE2
// lanes, then one double). Every width performs the same IEEE operations on each item (no
// FMA), so the results do not depend on the width or on the CPU (the lane-width tests).
#pragma once

#include <cstddef>
#include <cstring>
#include <type_traits>
#include <utility>

#include "sandpile/lanes.h"

namespace sandpile {

// One particle's packed values (3D): a contact reads three 32-byte rows per particle instead
// of ten arrays (docs/performance.md).
struct alignas(32) Row {
  double v[4];
};

template <class V>
struct Columns {
  V c0, c1, c2, c3;
};

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

// The columns of W rows: component c of row l in lane l of column c.
template <class V, std::size_t W>
[[gnu::always_inline]] inline Columns<V> columnsOf(const Row* const (&rows)[W]) {
  if constexpr (std::is_same_v<V, Lanes4>) {
    Lanes4 a, b, c, d;
    std::memcpy(&a, rows[0]->v, 32);
    std::memcpy(&b, rows[1]->v, 32);
    std::memcpy(&c, rows[2]->v, 32);
    std::memcpy(&d, rows[3]->v, 32);
    using M = Lanes4Mask;
    const Lanes4 t0 = __builtin_shuffle(a, b, M{0, 4, 2, 6});  // a0 b0 a2 b2
    const Lanes4 t1 = __builtin_shuffle(a, b, M{1, 5, 3, 7});  // a1 b1 a3 b3
    const Lanes4 t2 = __builtin_shuffle(c, d, M{0, 4, 2, 6});
    const Lanes4 t3 = __builtin_shuffle(c, d, M{1, 5, 3, 7});
    return {__builtin_shuffle(t0, t2, M{0, 1, 4, 5}), __builtin_shuffle(t1, t3, M{0, 1, 4, 5}),
            __builtin_shuffle(t0, t2, M{2, 3, 6, 7}), __builtin_shuffle(t1, t3, M{2, 3, 6, 7})};
  } else if constexpr (std::is_same_v<V, Lanes2>) {
    return {V{rows[0]->v[0], rows[1]->v[0]}, V{rows[0]->v[1], rows[1]->v[1]},
            V{rows[0]->v[2], rows[1]->v[2]}, V{rows[0]->v[3], rows[1]->v[3]}};
  } else {
    return {rows[0]->v[0], rows[0]->v[1], rows[0]->v[2], rows[0]->v[3]};
  }
}

// Row l of the columns (a, b, c, 0): the transpose of columnsOf.
template <class V, std::size_t W>
[[gnu::always_inline]] inline void rowsOf(V a, V b, V c, Row (&out)[W]) {
  if constexpr (std::is_same_v<V, Lanes4>) {
    using M = Lanes4Mask;
    const Lanes4 d{};
    const Lanes4 t0 = __builtin_shuffle(a, b, M{0, 4, 2, 6});
    const Lanes4 t1 = __builtin_shuffle(a, b, M{1, 5, 3, 7});
    const Lanes4 t2 = __builtin_shuffle(c, d, M{0, 4, 2, 6});
    const Lanes4 t3 = __builtin_shuffle(c, d, M{1, 5, 3, 7});
    const Lanes4 r0 = __builtin_shuffle(t0, t2, M{0, 1, 4, 5});
    const Lanes4 r1 = __builtin_shuffle(t1, t3, M{0, 1, 4, 5});
    const Lanes4 r2 = __builtin_shuffle(t0, t2, M{2, 3, 6, 7});
    const Lanes4 r3 = __builtin_shuffle(t1, t3, M{2, 3, 6, 7});
    std::memcpy(out[0].v, &r0, 32);
    std::memcpy(out[1].v, &r1, 32);
    std::memcpy(out[2].v, &r2, 32);
    std::memcpy(out[3].v, &r3, 32);
  } else {
    for (std::size_t l = 0; l < W; ++l) out[l] = {{laneOf(a, l), laneOf(b, l), laneOf(c, l), 0.0}};
  }
}

// acc += row, acc -= row, acc += s * row on the first three components (the fourth is 0 in
// every summed row, so the four-lane forms change no component that is read).
template <class V>
[[gnu::always_inline]] inline void addRow(Row& acc, const Row& row) {
  if constexpr (std::is_same_v<V, Lanes4>) {
    Lanes4 a, b;
    std::memcpy(&a, acc.v, 32);
    std::memcpy(&b, row.v, 32);
    a = a + b;
    std::memcpy(acc.v, &a, 32);
  } else {
    for (int c = 0; c < 3; ++c) acc.v[c] += row.v[c];
  }
}
template <class V>
[[gnu::always_inline]] inline void subRow(Row& acc, const Row& row) {
  if constexpr (std::is_same_v<V, Lanes4>) {
    Lanes4 a, b;
    std::memcpy(&a, acc.v, 32);
    std::memcpy(&b, row.v, 32);
    a = a - b;
    std::memcpy(acc.v, &a, 32);
  } else {
    for (int c = 0; c < 3; ++c) acc.v[c] -= row.v[c];
  }
}
template <class V>
[[gnu::always_inline]] inline void addScaledRow(Row& acc, double s, const Row& row) {
  if constexpr (std::is_same_v<V, Lanes4>) {
    Lanes4 a, b;
    std::memcpy(&a, acc.v, 32);
    std::memcpy(&b, row.v, 32);
    a = a + s * b;
    std::memcpy(acc.v, &a, 32);
  } else {
    for (int c = 0; c < 3; ++c) acc.v[c] += s * row.v[c];
  }
}

// W consecutive doubles of a column as lanes, and back.
template <class V>
[[gnu::always_inline]] inline V loadLanes(const double* from) {
  if constexpr (std::is_same_v<V, double>) {
    return *from;
  } else {
    V v;
    std::memcpy(&v, from, sizeof(V));
    return v;
  }
}
template <class V>
[[gnu::always_inline]] inline void storeLanes(double* to, V v) {
  std::memcpy(to, &v, sizeof(V));
}

// A struct made only of lane values (V, Vec3Of<V>, a law's Trial<V>, ...) as columns of a
// block: value q of the struct goes to column q, at offset o of a block of `rows` items. The
// column count is the struct's own (columnCount), so the layout follows the law's types.
template <class S, class V>
constexpr std::size_t columnCount() {
  static_assert(std::is_trivially_copyable_v<S> && sizeof(S) % sizeof(V) == 0,
                "a staged struct holds lane values only");
  return sizeof(S) / sizeof(V);
}
template <class V, std::size_t Rows, class S>
[[gnu::always_inline]] inline void storeColumns(double* to, std::size_t o, const S& s) {
  constexpr std::size_t n = columnCount<S, V>();
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(&s);
  for (std::size_t q = 0; q < n; ++q) {
    V v;
    std::memcpy(&v, bytes + q * sizeof(V), sizeof(V));
    storeLanes(to + q * Rows + o, v);
  }
}
template <class V, std::size_t Rows, class S>
[[gnu::always_inline]] inline S loadColumns(const double* from, std::size_t o) {
  constexpr std::size_t n = columnCount<S, V>();
  S s;
  unsigned char* bytes = reinterpret_cast<unsigned char*>(&s);
  for (std::size_t q = 0; q < n; ++q) {
    const V v = loadLanes<V>(from + q * Rows + o);
    std::memcpy(bytes + q * sizeof(V), &v, sizeof(V));
  }
  return s;
}

// The width dispatch. A kernel is a small struct with
//   template <class V, std::size_t... L> std::size_t run(std::size_t c, std::size_t end,
//                                                       std::index_sequence<L...>)
// (always inline) that handles items [c, end) in groups of W = sizeof...(L) lanes of type V
// and returns where it stopped (end rounded down to a group). runInLanes runs items
// [begin, end) four at a time where `avx` (the CPU has AVX), then two, then one. The
// four-lane pass is compiled for the "avx" target in a function of its own: no four-lane
// value crosses a call compiled without AVX.
template <class Kernel>
[[gnu::target("avx")]] static std::size_t runFourLanes(Kernel& kernel, std::size_t c, std::size_t end) {
  return kernel.template run<Lanes4>(c, end, std::make_index_sequence<4>{});
}
template <class Kernel>
[[gnu::always_inline]] inline void runInLanes(Kernel& kernel, bool avx, std::size_t begin,
                                              std::size_t end) {
  std::size_t c = begin;
  if (avx) c = runFourLanes(kernel, c, end);
  c = kernel.template run<Lanes2>(c, end, std::make_index_sequence<2>{});
  kernel.template run<double>(c, end, std::make_index_sequence<1>{});
}

#pragma GCC diagnostic pop

}  // namespace sandpile
