// A small fed 2D job as a valid API payload: a table of 8 disks, a short settle, 3 time units
// sampled every 0.05 (the checkpoint and pipeline suites' scene; well under a second).
#pragma once

#include <gtest/gtest.h>

#include "jobspec.h"

namespace sandpile::test {

inline JobConfig smallJob() {
  const SpecResult r = parseJobSpec(
      R"({"scene": {"table_width": 8, "feed": {"interval": 0.5}, "pile": {"settle_time": 2}},
          "run": {"duration": 3, "transient": 0, "sample_interval": 0.05, "seed": 5}})");
  EXPECT_TRUE(r.ok());
  return r.config;
}

}  // namespace sandpile::test
