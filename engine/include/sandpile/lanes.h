// Arithmetic on one double or on two or four doubles at once (SSE2, AVX lanes), with the same IEEE
// operations in both, so that a contact computed in a lane gives the same bits as the same
// contact computed alone. Contact laws are written once over T = double or Lanes2.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstddef>
#include <cstdint>

#include <emmintrin.h>

namespace sandpile {

using Lanes2 = double __attribute__((vector_size(16)));
using Lanes2Mask = std::int64_t __attribute__((vector_size(16)));

inline double minOf(double a, double b) { return a < b ? a : b; }
inline double maxOf(double a, double b) { return a > b ? a : b; }
inline double absOf(double a) { return std::fabs(a); }
inline double sqrtOf(double a) { return std::sqrt(a); }

inline Lanes2 minOf(Lanes2 a, Lanes2 b) { return a < b ? a : b; }
inline Lanes2 maxOf(Lanes2 a, Lanes2 b) { return a > b ? a : b; }
inline Lanes2 absOf(Lanes2 a) {
  return reinterpret_cast<Lanes2>(reinterpret_cast<Lanes2Mask>(a) & 0x7fffffffffffffffLL);
}
inline Lanes2 sqrtOf(Lanes2 a) { return _mm_sqrt_pd(a); }

// 1 where d2 < reach2, else 0, without branching.
inline double touchingFactor(double d2, double reach2) { return d2 < reach2 ? 1.0 : 0.0; }
inline Lanes2 touchingFactor(Lanes2 d2, Lanes2 reach2) {
  return d2 < reach2 ? Lanes2{1.0, 1.0} : Lanes2{0.0, 0.0};
}

// Four lanes (AVX): only for code compiled for the "avx" target, run where the CPU has it;
// always inlined into it, so no four-lane value crosses a call compiled without AVX and the
// ABI note GCC gives for such values is moot.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
using Lanes4 = double __attribute__((vector_size(32)));
using Lanes4Mask = std::int64_t __attribute__((vector_size(32)));
[[gnu::always_inline]] inline Lanes4 minOf(Lanes4 a, Lanes4 b) { return a < b ? a : b; }
[[gnu::always_inline]] inline Lanes4 maxOf(Lanes4 a, Lanes4 b) { return a > b ? a : b; }
[[gnu::always_inline]] inline Lanes4 absOf(Lanes4 a) {
  return reinterpret_cast<Lanes4>(reinterpret_cast<Lanes4Mask>(a) & 0x7fffffffffffffffLL);
}
// One 256-bit vsqrtpd (correctly rounded, as sqrtpd is), written as inline assembly: an AVX
// intrinsic could not be inlined into the target-neutral law templates, and four-lane values
// only exist in code compiled for the "avx" target, where the ymm operands are legal.
[[gnu::always_inline]] inline Lanes4 sqrtOf(Lanes4 a) {
  Lanes4 r;
  asm("vsqrtpd %1, %0" : "=x"(r) : "x"(a));
  return r;
}
[[gnu::always_inline]] inline Lanes4 touchingFactor(Lanes4 d2, Lanes4 reach2) {
  return d2 < reach2 ? Lanes4{1.0, 1.0, 1.0, 1.0} : Lanes4{0.0, 0.0, 0.0, 0.0};
}

// Lane access, so that code over lanes also compiles for one double.
inline double laneOf(double v, std::size_t) { return v; }
inline double laneOf(Lanes2 v, std::size_t l) { return v[l]; }
[[gnu::always_inline]] inline double laneOf(Lanes4 v, std::size_t l) { return v[l]; }
#pragma GCC diagnostic pop

}  // namespace sandpile
