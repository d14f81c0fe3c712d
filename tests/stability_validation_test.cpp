// The full-length stability cases of issue 7 (ctest label "validation": run with
// ctest --test-dir build -L validation): the rolling disk over 1e4 time units per integrator
// (~3 s each). The default suite's 500 time units are in stability_test.cpp.
#include <gtest/gtest.h>

#include "stability_checks.h"

using namespace sandpile;

TEST(StabilityValidation, RollingDiskOver1e4TimeUnits) {
  for (IntegratorKind kind : {IntegratorKind::AdamsBashforth2, IntegratorKind::VelocityVerlet,
                              IntegratorKind::SymplecticEuler, IntegratorKind::AdamsBashforth3})
    test::expectRollingDiskBounded(kind, 1e4);
}
