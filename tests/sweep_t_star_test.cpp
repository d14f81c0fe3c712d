// The paper's T* for a sweep (server/sweeps/sweep_t_star.h, Fig. aTaTs): T* = T_a / f(w) of each
// width's point at T = 80, and T / T* for every point of that width, against golden numbers;
// a width without its T = 80 point, or whose point has no T_a, gets no T* and says so; the
// request's t_star_reference_interval is read, bounded and kept out of the canonical request
// at its default; and a tiny real sweep serves the table, its CSV and both ratio plots.
#include "sweep_t_star.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "api_handlers.h"
#include "sweep.h"
#include "sweep_service.h"
#include "test_support.h"

namespace sandpile {
namespace {

using json = nlohmann::json;

json part(double value) { return std::isnan(value) ? json(nullptr) : json{{"value", value}}; }

json row(int point, const json& T, const json& w, double T_a, double f_w) {
  return {{"point", point},
          {"parameters", {{"scene.feed.interval", T}, {"scene.table_width", w}}},
          {"T_a", part(T_a)},
          {"f_w", part(f_w)},
          {"messages", json::array()}};
}

bool mentions(const json& messages, const std::string& words) {
  for (const json& m : messages)
    if (m.get<std::string>().find(words) != std::string::npos) return true;
  return false;
}

// The w = 20 numbers are docs/sweeps.md's table (T_a 134.0, f(w) 5.56 at T = 2; 4.39, 4.23 at
// T = 80): T* = 4.39 / 4.23 = 1.0378250591016548, and T / T* = T 4.23 / 4.39, whatever the
// point's own T_a and f(w). w = 40 has its T = 80 point without a T_a; w = 60 has none at T = 80.
TEST(TStar, EachWidthTakesTaAndFwFromItsPointAtTheReferenceInterval) {
  json results = {{"axes", {"scene.feed.interval", "scene.table_width"}},
                  {"rows",
                   {row(0, 2, 20, 134.0, 5.56), row(1, 2, 40, 50.0, 7.0), row(2, 2, 60, 30.0, 9.0),
                    row(3, 80, 20, 4.39, 4.23), row(4, 80, 40, NAN, 8.0), row(5, 5, 60, 10.0, 9.5)}}};
  const json out = withTStarReference(results, 5.0, 80.0);
  const json& rows = out.at("rows");
  EXPECT_NEAR(rows[0]["T_star_reference"].get<double>(), 1.0378250591016548, 1e-15);
  EXPECT_NEAR(rows[0]["T_over_T_star"].get<double>(), 1.9271070615034169, 1e-14);  // 2 x 4.23 / 4.39
  EXPECT_NEAR(rows[3]["T_over_T_star"].get<double>(), 77.084282460136674, 1e-12);  // 80 x 4.23 / 4.39
  EXPECT_TRUE(rows[0]["messages"].empty()) << rows[0].dump();
  for (int i : {1, 4}) {  // w = 40: its T = 80 point has no T_a
    EXPECT_TRUE(rows[i]["T_star_reference"].is_null()) << rows[i].dump();
    EXPECT_TRUE(rows[i]["T_over_T_star"].is_null());
    EXPECT_TRUE(mentions(rows[i]["messages"], "the reference point 4 (scene.feed.interval = 80 for scene.table_width = 40) has no T_a"))
        << rows[i]["messages"].dump();
  }
  for (int i : {2, 5}) {  // w = 60: no point at T = 80; never the T = 5 point's own values
    EXPECT_TRUE(rows[i]["T_over_T_star"].is_null()) << rows[i].dump();
    EXPECT_TRUE(mentions(rows[i]["messages"], "no grid point at scene.feed.interval = 80 for scene.table_width = 60"))
        << rows[i]["messages"].dump();
  }
  EXPECT_EQ(out.at("t_star_reference_interval"), 80.0);
  const json& table = out.at("t_star_references");
  ASSERT_EQ(table.size(), 3u);  // one per width, in the order of the rows
  EXPECT_EQ(table[0]["parameters"], json({{"scene.table_width", 20}}));
  EXPECT_EQ(table[0]["point"], 3);
  EXPECT_EQ(table[0]["T_a"], 4.39);
  EXPECT_EQ(table[0]["f_w"], 4.23);
  EXPECT_TRUE(table[0]["message"].is_null());
  EXPECT_EQ(table[1]["point"], 4);
  EXPECT_TRUE(table[1]["T_star"].is_null());
  EXPECT_TRUE(table[2]["point"].is_null());
  EXPECT_TRUE(table[2]["message"].is_string());

  // Another reference: T = 2 gives w = 20 T* = 134 / 5.56, so T = 80 is at 80 x 5.56 / 134.
  const json two = withTStarReference(results, 5.0, 2.0);
  EXPECT_NEAR(two["rows"][3]["T_over_T_star"].get<double>(), 3.3194029850746269, 1e-14);
  EXPECT_NEAR(two["rows"][5]["T_over_T_star"].get<double>(), 5.0 * 9.0 / 30.0, 1e-15);  // w = 60 at T = 2
}

// Without the feed interval on an axis every row has the base's T: T* exists only when that
// is the reference, and then every row of a width shares it.
TEST(TStar, WithoutAFeedAxisTheBaseIntervalDecides) {
  json results = {{"axes", {"scene.table_width"}},
                  {"rows", {{{"point", 0}, {"parameters", {{"scene.table_width", 20}}}, {"T_a", part(5.0)},
                             {"f_w", part(2.5)}, {"messages", json::array()}}}}};
  const json at80 = withTStarReference(results, 80.0, 80.0);
  EXPECT_EQ(at80["rows"][0]["T_star_reference"], 2.0);
  EXPECT_EQ(at80["rows"][0]["T_over_T_star"], 40.0);
  const json at5 = withTStarReference(results, 5.0, 80.0);
  EXPECT_TRUE(at5["rows"][0]["T_over_T_star"].is_null());
  EXPECT_TRUE(mentions(at5["rows"][0]["messages"], "scene.feed.interval is not an axis; the base's is 5"))
      << at5["rows"][0]["messages"].dump();
}

TEST(TStar, TheRequestNamesItsReferenceIntervalWithinBounds) {
  const json grid = {{{"field", "scene.feed.interval"}, {"values", {2, 80}}}};
  const SweepPlanResult plain = planSweep({{"grid", grid}});
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain.plan.t_star_reference_interval, 80.0);
  EXPECT_FALSE(plain.plan.request.contains("t_star_reference_interval"));
  const SweepPlanResult explicit80 = planSweep({{"grid", grid}, {"t_star_reference_interval", 80}});
  ASSERT_TRUE(explicit80.ok());
  EXPECT_EQ(explicit80.plan.request, plain.plan.request);  // the same canonical request
  const SweepPlanResult forty = planSweep({{"grid", grid}, {"t_star_reference_interval", 40}});
  ASSERT_TRUE(forty.ok());
  EXPECT_EQ(forty.plan.request.at("t_star_reference_interval"), 40.0);
  for (const json& bad : {json(0), json(-80), json(1e8), json("80"), json(nullptr)}) {
    SCOPED_TRACE(bad.dump());
    const SweepPlanResult r = planSweep({{"grid", grid}, {"t_star_reference_interval", bad}});
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].path, "t_star_reference_interval");
    EXPECT_EQ(r.errors[0].value, bad.dump());
    EXPECT_NE(r.errors[0].allowed.find("(0, 1e+07]"), std::string::npos) << r.errors[0].allowed;
  }
}

// A real 2 x 2 sweep on w = 8 and 10 with T in {2, 5} and the reference T = 5: each row's
// T / T* is T f(w) / T_a of its width's T = 5 row; the CSV has both columns; the ratio plot
// answers in both forms through the handlers, and a bad t_star is a 400.
TEST(TStar, ATinySweepServesTheTableAndBothPlots) {
  using namespace std::chrono_literals;
  test::TempDir dir;
  JobStore store((dir.path / "db.sqlite").string());
  JobRunner runner(store, RunnerOptions{2, (dir.path / "piles").string(), 0.2, 100.0});
  SweepService sweeps(store, runner, SweepOptions{});
  ApiOptions options;
  ApiHandlers api(store, runner, sweeps, options);
  const json request = {
      {"base",
       {{"scene", {{"pile", {{"settle_time", 20}}}}},
        {"run", {{"duration", 60}, {"transient", 10}, {"seed", 3}}},
        {"analysis", {{"spectrum", {{"segment_length", 20}}}, {"fit", {{"f_lo", 0.1}, {"f_hi", 2}}}}}}},
      {"grid", {{{"field", "scene.table_width"}, {"values", {8, 10}}}, {{"field", "scene.feed.interval"}, {"values", {2, 5}}}}},
      {"t_star_reference_interval", 5}};
  const SweepPlanResult plan = planSweep(request);
  ASSERT_TRUE(plan.ok());
  bool created = false;
  const SweepRecord sweep = sweeps.submit(plan.plan, sweeps.estimate(plan.plan), "", &created);
  ASSERT_TRUE(sandpile::test::waitUntil([&] { return sweeps.status(*store.sweep(sweep.id))["status"] == "successful"; }, 180s,
                                        "the sweep to succeed", 50ms));
  const json results = sweeps.results(sweep);
  ASSERT_EQ(results["rows"].size(), 4u);
  EXPECT_EQ(results["t_star_reference_interval"], 5.0);
  for (int w = 0; w < 2; ++w) {
    const json& atTwo = results["rows"][2 * w];
    const json& reference = results["rows"][2 * w + 1];
    ASSERT_EQ(reference["parameters"]["scene.feed.interval"], 5);
    ASSERT_TRUE(reference["T_a"].is_object() && reference["f_w"].is_object()) << reference.dump();
    const double T_star = reference["T_a"]["value"].get<double>() / reference["f_w"]["value"].get<double>();
    EXPECT_EQ(atTwo["T_star_reference"].get<double>(), T_star);
    EXPECT_EQ(atTwo["T_over_T_star"].get<double>(), 2.0 / T_star);
    EXPECT_EQ(reference["T_over_T_star"].get<double>(), 5.0 / T_star);
    // The point's own ratio stays, under its own name: at T = 5 the two agree.
    EXPECT_NEAR(reference["Ts_over_Ta"].get<double>(), reference["T_over_T_star"].get<double>(), 1e-12);
  }
  const std::string csv = SweepService::resultsCsv(results);
  EXPECT_NE(csv.find(",alpha_theta_stderr,T_star_reference,T_over_T_star\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("scene.feed.interval = 5"), std::string::npos);

  ApiRequest plot;
  plot.path = "/sweeps/" + sweep.id + "/alpha-vs-ratio.svg";
  const ApiResponse paper = api.handle(plot);
  ASSERT_EQ(paper.status, 200) << paper.body;
  EXPECT_EQ(paper.content_type, "image/svg+xml");
  EXPECT_NE(paper.body.find("T / T* [1], T* = T_a / f(w) at T = 5 of each line"), std::string::npos);
  EXPECT_NE(paper.body.find("<circle"), std::string::npos);
  plot.query = {{"t_star", "point"}};
  const ApiResponse own = api.handle(plot);
  ASSERT_EQ(own.status, 200) << own.body;
  EXPECT_NE(own.body.find("not the paper"), std::string::npos);
  plot.query = {{"t_star", "ratio"}};
  const ApiResponse bad = api.handle(plot);
  EXPECT_EQ(bad.status, 400);
  EXPECT_NE(bad.body.find("t_star"), std::string::npos);
}

}  // namespace
}  // namespace sandpile
