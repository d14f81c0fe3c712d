// The sweep request's schema (api/sweep.schema.json) checked against the code that reads the
// request (planSweep, server/spec/sweep.cpp), so that they cannot drift: the same top-level keys,
// the same executors, limits and defaults; and every example sweep (api/examples/sweep-*.json)
// plans without errors.
#include "sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sandpile {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

json readJson(const fs::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return json::parse(buffer.str());  // throws, and fails the test, on bad JSON
}

const json& schema() {
  static const json s = readJson(fs::path(SANDPILE_SOURCE_DIR) / "api" / "sweep.schema.json");
  return s;
}

std::string describe(const std::vector<FieldError>& errors) {
  std::string text;
  for (const FieldError& e : errors) text += e.path + " = " + e.value + " (allowed " + e.allowed + ")\n";
  return text;
}

// The smallest valid request: one axis of one value, everything else left to the defaults.
json minimalRequest() {
  return {{"grid", {{{"field", "scene.feed.interval"}, {"values", {5}}}}}};
}

TEST(SweepSchema, IsADraft2020ObjectWithNoOtherProperties) {
  EXPECT_EQ(schema().value("$schema", ""), "https://json-schema.org/draft/2020-12/schema");
  EXPECT_EQ(schema().value("type", ""), "object");
  EXPECT_EQ(schema().at("additionalProperties"), false);
  EXPECT_EQ(schema().at("properties").at("base").value("$ref", ""), "./job-spec.schema.json");
}

TEST(SweepSchema, TopLevelPropertiesAreTheKeysPlanSweepAccepts) {
  std::set<std::string> keys;
  for (const auto& [key, value] : schema().at("properties").items()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{"base", "grid", "replicas", "executor", "t_star_reference_interval",
                                         "pile_seeds", "run_seeds", "replica_offset"}));

  // planSweep takes each of them (a full request plans) and refuses any other key.
  json full = minimalRequest();
  full["base"] = json::object();
  full["replicas"] = 2;
  full["executor"] = "external";
  full["t_star_reference_interval"] = 40;
  full["pile_seeds"] = "per_replica";
  full["run_seeds"] = "per_replica";
  full["replica_offset"] = 4;
  const SweepPlanResult ok = planSweep(full);
  EXPECT_TRUE(ok.ok()) << describe(ok.errors);
  json extra = minimalRequest();
  extra["seeds"] = 3;
  const SweepPlanResult bad = planSweep(extra);
  ASSERT_EQ(bad.errors.size(), 1u) << describe(bad.errors);
  EXPECT_EQ(bad.errors[0].path, "seeds");
  // A typo of a key is named with the key it is near.
  json typo = minimalRequest();
  typo["replica"] = 3;
  const SweepPlanResult near = planSweep(typo);
  ASSERT_EQ(near.errors.size(), 1u) << describe(near.errors);
  EXPECT_EQ(near.errors[0].path, "replica");
  EXPECT_EQ(near.errors[0].allowed.rfind("unknown field; did you mean \"replicas\"? allowed keys: base, grid, replicas", 0), 0u)
      << near.errors[0].allowed;
  EXPECT_EQ(bad.errors[0].allowed.find("did you mean"), std::string::npos) << bad.errors[0].allowed;
}

TEST(SweepSchema, ExecutorEnumIsWhatPlanSweepAccepts) {
  const json& executor = schema().at("properties").at("executor");
  EXPECT_EQ(executor.at("enum").get<std::set<std::string>>(), (std::set<std::string>{"local", "external"}));
  for (const std::string& e : executor.at("enum").get<std::vector<std::string>>()) {
    json request = minimalRequest();
    request["executor"] = e;
    const SweepPlanResult r = planSweep(request);
    EXPECT_TRUE(r.ok()) << e << ": " << describe(r.errors);
    EXPECT_EQ(r.plan.executor, e);
  }
  json request = minimalRequest();
  request["executor"] = "slurm";
  EXPECT_FALSE(planSweep(request).ok());
}

// pile_seeds and run_seeds: the schema's enum and default are what planSweep takes, and
// anything else is refused at the key, with the value and what is allowed.
void expectSeedChoice(const std::string& key, const std::function<std::string(const SweepPlan&)>& chosen) {
  SCOPED_TRACE(key);
  const json& property = schema().at("properties").at(key);
  EXPECT_EQ(property.at("enum").get<std::set<std::string>>(), (std::set<std::string>{"per_child", "per_replica"}));
  EXPECT_EQ(property.at("default"), "per_child");
  EXPECT_EQ(chosen(planSweep(minimalRequest()).plan), "per_child");
  for (const std::string& e : property.at("enum").get<std::vector<std::string>>()) {
    json request = minimalRequest();
    request[key] = e;
    const SweepPlanResult r = planSweep(request);
    EXPECT_TRUE(r.ok()) << e << ": " << describe(r.errors);
    EXPECT_EQ(chosen(r.plan), e);
  }
  for (const json& bad : {json("shared"), json(7)}) {
    json request = minimalRequest();
    request[key] = bad;
    const SweepPlanResult r = planSweep(request);
    ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
    EXPECT_EQ(r.errors[0].path, key);
    EXPECT_EQ(r.errors[0].value, bad.dump());
    EXPECT_NE(r.errors[0].allowed.find("per_replica"), std::string::npos) << r.errors[0].allowed;
  }
}

TEST(SweepSchema, PileSeedsEnumIsWhatPlanSweepAccepts) {
  expectSeedChoice("pile_seeds", [](const SweepPlan& p) { return p.pile_seeds; });
}

TEST(SweepSchema, RunSeedsEnumIsWhatPlanSweepAccepts) {
  expectSeedChoice("run_seeds", [](const SweepPlan& p) { return p.run_seeds; });
}

TEST(SweepSchema, LimitsAreTheCodesLimits) {
  const json& replicas = schema().at("properties").at("replicas");
  EXPECT_EQ(replicas.value("type", ""), "integer");
  EXPECT_EQ(replicas.at("minimum"), 1);
  EXPECT_EQ(replicas.at("maximum"), kMaxSweepReplicas);
  const json& grid = schema().at("properties").at("grid");
  EXPECT_EQ(grid.value("type", ""), "array");
  EXPECT_EQ(grid.at("minItems"), 1);
  EXPECT_EQ(grid.at("maxItems"), kMaxSweepAxes);
  const json& axis = grid.at("items");
  std::set<std::string> axisKeys;
  for (const auto& [key, value] : axis.at("properties").items()) axisKeys.insert(key);
  EXPECT_EQ(axisKeys, (std::set<std::string>{"field", "values"}));
  EXPECT_EQ(axis.at("additionalProperties"), false);
  EXPECT_EQ(axis.at("properties").at("field").value("type", ""), "string");
  const json& values = axis.at("properties").at("values");
  EXPECT_EQ(values.value("type", ""), "array");
  EXPECT_EQ(values.at("minItems"), 1);
  EXPECT_EQ(values.at("maxItems"), 1000);

  // planSweep enforces the same bounds.
  json request = minimalRequest();
  request["replicas"] = kMaxSweepReplicas;
  EXPECT_TRUE(planSweep(request).ok());
  request["replicas"] = kMaxSweepReplicas + 1;
  EXPECT_FALSE(planSweep(request).ok());
  request["replicas"] = 0;
  EXPECT_FALSE(planSweep(request).ok());
  const json& offset = schema().at("properties").at("replica_offset");
  EXPECT_EQ(offset.value("type", ""), "integer");
  EXPECT_EQ(offset.at("minimum"), 0);
  EXPECT_EQ(offset.at("maximum"), kMaxSweepReplicaOffset);
  EXPECT_EQ(offset.at("default"), 0);
  request = minimalRequest();
  request["replica_offset"] = kMaxSweepReplicaOffset;
  EXPECT_TRUE(planSweep(request).ok());
  for (const json& v : {json(kMaxSweepReplicaOffset + 1), json(-1), json(1.5), json("2")}) {
    request["replica_offset"] = v;
    const SweepPlanResult r = planSweep(request);
    ASSERT_EQ(r.errors.size(), 1u) << v;
    EXPECT_EQ(r.errors[0].path, "replica_offset");
    EXPECT_NE(r.errors[0].allowed.find("an integer from 0 to 1000000"), std::string::npos) << r.errors[0].allowed;
  }
  request = minimalRequest();
  request["grid"][0]["values"] = json::array();
  EXPECT_FALSE(planSweep(request).ok());
  request["grid"][0]["values"] = std::vector<int>(1001, 5);
  EXPECT_FALSE(planSweep(request).ok());
  const std::vector<std::string> fields = {"scene.feed.interval", "scene.table_width", "run.dt",
                                           "run.duration", "run.transient", "scene.radius_min",
                                           "scene.radius_max", "run.sample_interval", "scene.table"};
  ASSERT_GT(fields.size(), static_cast<std::size_t>(kMaxSweepAxes));
  json axes = json::array();
  for (int k = 0; k < kMaxSweepAxes + 1; ++k) axes.push_back({{"field", fields[k]}, {"values", {json()}}});
  request = {{"grid", axes}};
  const SweepPlanResult tooMany = planSweep(request);
  ASSERT_FALSE(tooMany.ok());
  EXPECT_EQ(tooMany.errors[0].path, "grid") << describe(tooMany.errors);
}

TEST(SweepSchema, DefaultsArePlanSweepsDefaults) {
  const json& properties = schema().at("properties");
  const SweepPlanResult r = planSweep(minimalRequest());
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  EXPECT_EQ(properties.at("replicas").at("default"), 1);
  EXPECT_EQ(properties.at("replicas").at("default"), r.plan.replicas);
  EXPECT_EQ(properties.at("executor").at("default"), "local");
  EXPECT_EQ(properties.at("executor").at("default"), r.plan.executor);
  EXPECT_EQ(r.plan.request.at("replicas"), properties.at("replicas").at("default"));
  EXPECT_EQ(r.plan.request.at("executor"), properties.at("executor").at("default"));
  EXPECT_EQ(properties.at("t_star_reference_interval").at("default"), r.plan.t_star_reference_interval);
  // Its bounds are planSweep's: just outside each is refused, the inclusive one is not.
  const json& reference = properties.at("t_star_reference_interval");
  json request = minimalRequest();
  request["t_star_reference_interval"] = reference.at("exclusiveMinimum");
  EXPECT_FALSE(planSweep(request).ok());
  request["t_star_reference_interval"] = reference.at("maximum");
  EXPECT_TRUE(planSweep(request).ok());
  request["t_star_reference_interval"] = std::nextafter(reference.at("maximum").get<double>(), 2e7);
  EXPECT_FALSE(planSweep(request).ok());
  EXPECT_EQ(r.plan.children.size(), 1u);
}

TEST(SweepSchema, EveryExampleSweepPlansWithoutErrors) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(SANDPILE_SOURCE_DIR) / "api" / "examples")) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("sweep-", 0) == 0 && entry.path().extension() == ".json")
      files.push_back(entry.path());
  }
  ASSERT_FALSE(files.empty()) << "no api/examples/sweep-*.json";
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const SweepPlanResult r = planSweep(readJson(file));
    EXPECT_TRUE(r.ok()) << file.filename() << ":\n" << describe(r.errors);
    EXPECT_FALSE(r.plan.children.empty()) << file.filename();
  }
  // So do the schema's own examples.
  for (const json& example : schema().value("examples", json::array())) {
    const SweepPlanResult r = planSweep(example);
    EXPECT_TRUE(r.ok()) << example.dump() << ":\n" << describe(r.errors);
  }
}

}  // namespace
}  // namespace sandpile
