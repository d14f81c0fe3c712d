// specFieldUnit (server/spec/field_units.h), the units of a sweep table's axis columns, is the
// unit that api/job-spec.schema.json gives each field at the end of its description.
#include "field_units.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

// Every leaf of the schema's property tree with the unit in brackets that ends its description.
void leaves(const json& node, const std::string& path, int* checked) {
  if (!node.is_object()) return;
  if (node.contains("properties")) {
    for (const auto& [key, child] : node["properties"].items())
      leaves(child, path.empty() ? key : path + "." + key, checked);
    return;
  }
  if (path.empty()) return;
  const std::string description = node.value("description", "");
  std::smatch m;
  static const std::regex kUnit(R"(\[([^\[\]]*)\]\s*$)");
  const std::string unit = std::regex_search(description, m, kUnit) ? m[1].str() : "-";
  EXPECT_EQ(sandpile::specFieldUnit(path), unit) << path;
  ++*checked;
}

TEST(FieldUnits, AreTheSchemasUnits) {
  std::ifstream in(std::string(SANDPILE_SOURCE_DIR) + "/api/job-spec.schema.json");
  const json schema = json::parse(in);
  int checked = 0;
  leaves(schema, "", &checked);
  EXPECT_GT(checked, 50);
  EXPECT_EQ(sandpile::specFieldUnit("scene.feed.interval"), "sqrt(d/g)");
  EXPECT_EQ(sandpile::specFieldUnit("scene.table_width"), "d");
  EXPECT_EQ(sandpile::specFieldUnit("no.such.field"), "-");
}

}  // namespace
