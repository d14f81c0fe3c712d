// The JSON job spec (api/job-spec.schema.json) <-> JobConfig. This is the only place where
// specs meet JSON; the engine knows nothing of it. Every field is optional and takes the
// default member initialiser of its config struct; unknown keys, duplicate keys, wrong types
// and out-of-range values are all reported, each with its path as the spec spells it
// ("scene.contact.k_n", "scene.walls[1].nx", "run.dt").
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sandpile/config.h"

namespace sandpile {

struct SpecResult {
  JobConfig config;                // the parsed spec; defaults where a field was missing or bad
  std::vector<FieldError> errors;  // structural errors first, then validate()'s
  bool ok() const { return errors.empty(); }
};

// Parses JSON text. Malformed JSON gives one error with path "" whose value names the byte
// position; a valid document is read field by field and then checked with validate().
SpecResult parseJobSpec(const std::string& text);
// The same for an already parsed document (e.g. a spec embedded in a larger request).
// Duplicate keys cannot be detected here: the parser has already dropped them. (Not an
// overload of parseJobSpec: a json converts from const char*, so parseJobSpec("{}") would
// be ambiguous.)
SpecResult jobSpecFromJson(const nlohmann::json& document);

// The full spec, every field present, as a JSON value (objects keyed in sorted order).
nlohmann::json toJson(const JobConfig& config);
// toJson(config) dumped compactly; numbers round-trip exactly, so for every config with
// finite values parseJobSpec(canonicalJson(c)).config == c, field for field.
std::string canonicalJson(const JobConfig& config);

// {"path": ..., "value": ..., "allowed": ...}
nlohmann::json toJson(const FieldError& error);

}  // namespace sandpile
