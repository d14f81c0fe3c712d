// The job spec's schema (api/job-spec.schema.json), for the tests that hold the engine's tables
// to it (contact_law_test, observable_table_test).
#pragma once

#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace sandpile::test {

inline nlohmann::json jobSpecSchema() {
  std::ifstream in(std::string(SANDPILE_SOURCE_DIR) + "/api/job-spec.schema.json");
  std::stringstream text;
  text << in.rdbuf();
  return nlohmann::json::parse(text.str());
}

}  // namespace sandpile::test
