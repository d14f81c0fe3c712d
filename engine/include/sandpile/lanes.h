// Arithmetic on one double or on two doubles at once (SSE2 lanes), with the same IEEE
// operations in both, so that a contact computed in a lane gives the same bits as the same
// contact computed alone. Contact laws are written once over T = double or Lanes2.
#pragma once

#include <cmath>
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

}  // namespace sandpile
