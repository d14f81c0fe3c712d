// The job spec's field tables (jobspec_fields.cpp), as the parsing in jobspec.cpp uses them:
// the errors a read collects, with the paths they name, and the generic reader and writer that
// walk the tables. Internal to the job-spec layer: only server/spec/jobspec*.cpp include it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sandpile/config.h"

namespace sandpile::spec_fields {

using json = nlohmann::json;

// Collects structural errors (type, unknown or duplicate key); validate() adds the range ones.
class Problems {
 public:
  void add(std::string path, std::string value, std::string allowed) {
    errors.push_back({std::move(path), std::move(value), std::move(allowed)});
  }
  std::vector<FieldError> errors;
};

inline std::string childPath(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

inline std::string indexPath(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

// The document read through the field tables into config (which holds the defaults of every
// absent field): unknown keys and wrong types are added to problems, each with its path.
void readFields(const json& document, JobConfig& config, Problems& problems);
// The full config, every field of every table, as JSON (objects keyed in sorted order).
json writeFields(const JobConfig& config);
// One value of an old law field (scene.effects.normal_damping, scene.effects.friction; no
// longer in the tables), read and checked as a table's field of its type is.
void readLegacyField(const json& value, bool& target, const std::string& path, Problems& problems);
void readLegacyField(const json& value, FrictionLaw& target, const std::string& path, Problems& problems);

}  // namespace sandpile::spec_fields
