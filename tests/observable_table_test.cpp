// The observable table (sandpile/observable_table.h) is the one list of what a job records:
// the schema's observables are its flags, the series a simulation sets up and samples is its
// columns, validate() refuses a flag where its row says it does not exist, and the cost model
// counts exactly its columns.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "jobspec.h"
#include "schema_support.h"
#include "sandpile/cost_model.h"
#include "sandpile/initial_pile.h"
#include "sandpile/observable_table.h"
#include "sandpile/simulation.h"

using namespace sandpile;
using json = nlohmann::json;

namespace {

json schema() { return test::jobSpecSchema(); }

JobConfig spec(const std::string& text) {
  const SpecResult r = parseJobSpec(text);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

// Small scenes of each kind of series: the 2D default, 2D with the profile and the feed
// pauses (the `feeding` column), 3D with theta.
std::vector<std::string> scenes() {
  return {
      R"({"scene": {"table_width": 8}, "run": {"duration": 3, "sample_interval": 0.5}})",
      R"({"scene": {"table_width": 8, "feed": {"interval": 0.5, "pauses": {"enabled": true, "cycles": 1,
          "feed_time_min": 10, "feed_time_max": 12}}},
         "observables": {"kinetic_energy_profile": true, "kinetic_energy_bin": 2},
         "analysis": {"avalanche": {"mode_window_T": 1}},
         "run": {"duration": 3, "sample_interval": 0.5}})",
      R"({"scene": {"dimension": 3, "table_width": 4}, "observables": {"theta": true},
         "run": {"duration": 1, "sample_interval": 0.5}})",
  };
}

}  // namespace

// The schema's boolean observables are exactly the table's flags.
TEST(ObservableTable, SchemaListsExactlyTheTablesFlags) {
  std::set<std::string> inSchema, inTable;
  const json s = schema();
  for (const auto& [name, node] : s["properties"]["observables"]["properties"].items())
    if (node.value("type", "") == "boolean") inSchema.insert(name);
  for (const ObservableInfo& row : observableTable())
    if (row.flag) inTable.insert(row.name);
  EXPECT_EQ(inSchema, inTable);
}

// Each flag is refused, naming the field, in the dimension its row lacks, and accepted in the
// one it has.
TEST(ObservableTable, ValidationFollowsTheRowsDimensions) {
  for (const ObservableInfo& row : observableTable()) {
    if (!row.flag) continue;
    SCOPED_TRACE(row.name);
    for (int dim : {2, 3}) {
      // k_l, k_r and N_l, N_r are on by default: off here, but for the row tested.
      json observables = {{"k_lr", false}, {"n_lr", false}};
      observables[row.name] = true;
      const json text = {{"scene", {{"dimension", dim}}}, {"observables", observables}};
      const SpecResult r = parseJobSpec(text.dump());
      bool refused = false;
      for (const FieldError& e : r.errors) refused = refused || e.path == std::string("observables.") + row.name;
      EXPECT_EQ(refused, !(dim == 3 ? row.in_3d : row.in_2d)) << "dimension " << dim;
    }
  }
}

// The simulation's series has the table's columns in its order, every column gets one value
// per sample, and the cost model's channels are that width (the `feeding` column included).
TEST(ObservableTable, SeriesSamplingAndCostAreTheTables) {
  for (const std::string& text : scenes()) {
    SCOPED_TRACE(text);
    const JobConfig c = spec(text);
    const std::vector<ObservableColumn> columns = seriesColumns(c);
    ASSERT_FALSE(columns.empty());
    Simulation sim(c, buildInitialPile(c));
    sim.run(sim.totalSteps());
    ASSERT_EQ(sim.series().columns().size(), columns.size());
    for (std::size_t k = 0; k < columns.size(); ++k) {
      EXPECT_EQ(sim.series().columns()[k].name, columns[k].name);
      EXPECT_EQ(sim.series().columns()[k].unit, columns[k].unit);
      EXPECT_EQ(sim.series().columns()[k].values.size(), sim.series().rows()) << columns[k].name;
    }
    EXPECT_GE(sim.series().rows(), 2u);
    EXPECT_EQ(estimateCost(c).channels, static_cast<double>(columns.size()));
  }
  // With the pauses, the last column is `feeding`.
  const JobConfig paused = spec(scenes()[1]);
  EXPECT_EQ(seriesColumns(paused).back().name, "feeding");
  // Nothing flagged: no series at all (and no cost), whatever the automatic rows say.
  JobConfig none = paused;
  none.observables = Observables{};
  for (const ObservableInfo& row : observableTable())
    if (row.flag) none.observables.*row.flag = false;
  EXPECT_TRUE(seriesColumns(none).empty());
  EXPECT_EQ(estimateCost(none).channels, 0.0);
}
