// api/openapi.yaml, the HTTP contract, passes Redocly's recommended lint rules (warnings are
// allowed, errors are not). Needs npx (Node.js) and the npm registry on first use; the
// package is then in npm's cache.
#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "test_support.h"

namespace {

// Pinned: a run does not change with the registry's newest 1.x. (@redocly/cli@1.34.21 is
// listed but its @redocly/respect-core@1.34.21 is not, so "@1" does not install.)
constexpr const char* kRedocly = "@redocly/cli@1.34.20";

using sandpile::test::onPath;
using sandpile::test::runCommand;

TEST(OpenApiLint, RedoclyRecommendedRulesPass) {
  if (!onPath("npx"))
    FAIL() << "npx is not on PATH: the OpenAPI lint needs Node.js; scripts/install-deps.sh "
              "installs nodejs and npm (Debian packages)";
  const std::string spec = std::string(SANDPILE_SOURCE_DIR) + "/api/openapi.yaml";
  std::string output;
  const int status = runCommand(std::string("cd '") + SANDPILE_SOURCE_DIR +
                                    "' && timeout 300 npx --yes " + kRedocly + " lint '" +
                                    spec + "'",
                                &output);
  EXPECT_EQ(status, 0) << output;
  EXPECT_NE(output.find("Your API description is valid"), std::string::npos) << output;
}

}  // namespace
