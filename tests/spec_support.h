// Job-spec helpers shared by the tests: a spec that must parse, and the error a refused one
// gives for a field.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "jobspec.h"

namespace sandpile::test {

// The config of a spec that must parse (a failed expectation names the first error).
inline JobConfig parsedSpec(const std::string& text) {
  const SpecResult r = parseJobSpec(text);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

// The error for the field at `path`, or null.
inline const FieldError* errorAt(const SpecResult& r, const std::string& path) {
  for (const FieldError& e : r.errors)
    if (e.path == path) return &e;
  return nullptr;
}

}  // namespace sandpile::test
