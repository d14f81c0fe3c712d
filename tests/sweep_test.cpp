// Sweeps: grid expansion and validation (sweep.h), replica seeds, the cost estimate, and the
// service on a real store and runner (sweep_service.h): results pooled over replicas equal the
// analysis of the replicas' segments together, partial results, dismissal, fair scheduling.
#include "sweep.h"
#include "sweep_service.h"
#include "jobspec.h"
#include "sandpile/cost_model.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/job_pipeline.h"
#include "sandpile/replicas.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <thread>

namespace sandpile {
namespace {

using json = nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A tiny scene: w = 8, 60 time units sampled after 10, spectrum segments of 20.
json tinyBase(double duration = 60) {
  return {{"scene", {{"table_width", 8}, {"pile", {{"settle_time", 20}}}}},
          {"run", {{"duration", duration}, {"transient", 10}, {"seed", 3}}},
          {"analysis", {{"spectrum", {{"segment_length", 20}}}, {"fit", {{"f_lo", 0.1}, {"f_hi", 2}}}}}};
}

std::string minimalRequestText() { return R"({"grid": [{"field": "scene.feed.interval", "values": [5]}]})"; }

json request(json base, json grid, int replicas) {
  return {{"base", std::move(base)}, {"grid", std::move(grid)}, {"replicas", replicas}};
}

const FieldError* findError(const SweepPlanResult& r, const std::string& path) {
  for (const FieldError& e : r.errors)
    if (e.path == path) return &e;
  return nullptr;
}

std::string allErrors(const SweepPlanResult& r) {
  std::string text;
  for (const FieldError& e : r.errors) text += e.path + ": " + e.value + "; " + e.allowed + "\n";
  return text;
}

TEST(SweepPlan, ExpandsTheGridLastAxisFastestWithDistinctReproducibleSeeds) {
  const json req = request(tinyBase(),
                           {{{"field", "scene.feed.interval"}, {"values", {1, 2, 5}}},
                            {{"field", "scene.table_width"}, {"values", {8, 10}}}},
                           3);
  const SweepPlanResult r = planSweep(req);
  ASSERT_TRUE(r.ok()) << allErrors(r);
  const SweepPlan& p = r.plan;
  ASSERT_EQ(p.points.size(), 6u);
  ASSERT_EQ(p.children.size(), 18u);
  EXPECT_EQ(p.points[1], (json{{"scene.feed.interval", 1}, {"scene.table_width", 10}}));
  EXPECT_EQ(p.points[2], (json{{"scene.feed.interval", 2}, {"scene.table_width", 8}}));
  std::set<std::uint64_t> seeds;
  for (const SweepChild& c : p.children) {
    const json& v = p.points[static_cast<std::size_t>(c.point)];
    EXPECT_EQ(c.config.scene.feed.interval, v["scene.feed.interval"].get<double>());
    EXPECT_EQ(c.config.scene.table_width, v["scene.table_width"].get<double>());
    EXPECT_EQ(c.config.run.duration, 60.0);  // from the base
    EXPECT_EQ(c.config.run.seed, c.seed);
    EXPECT_LT(c.seed, std::uint64_t{1} << 53);
    EXPECT_EQ(c.seed, replicaSeed(3, v, c.replica));
    EXPECT_EQ(parseJobSpec(c.spec_json).config.run.seed, c.seed);
    seeds.insert(c.seed);
  }
  EXPECT_EQ(seeds.size(), 18u);  // every child its own seed
  // The same request plans the same children, bit for bit; another base seed other seeds.
  const SweepPlanResult again = planSweep(req);
  for (std::size_t i = 0; i < p.children.size(); ++i)
    EXPECT_EQ(again.plan.children[i].spec_json, p.children[i].spec_json);
  json other = req;
  other["base"]["run"]["seed"] = 4;
  EXPECT_NE(planSweep(other).plan.children[0].seed, p.children[0].seed);
  // The stored request is canonical: the full base spec, the grid, replicas, executor.
  EXPECT_EQ(p.request["replicas"], 3);
  EXPECT_EQ(p.request["executor"], "local");
  EXPECT_TRUE(p.request["base"]["scene"].contains("contact"));
}

TEST(SweepPlan, ABadGridValueIsNamedByItsPositionWithTheFieldsRange) {
  const SweepPlanResult r = planSweep(request(
      tinyBase(), {{{"field", "scene.feed.interval"}, {"values", {2, -1, 5, "x"}}}}, 2));
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.plan.children.empty());
  const FieldError* e = findError(r, "grid[0].values[1]");
  ASSERT_NE(e, nullptr) << allErrors(r);
  EXPECT_EQ(e->value, "-1");
  EXPECT_EQ(e->allowed, "(0, 1e+07]");
  EXPECT_NE(findError(r, "grid[0].values[3]"), nullptr) << allErrors(r);
  EXPECT_EQ(r.errors.size(), 2u) << allErrors(r);
}

TEST(SweepPlan, RequestErrorsNameTheirFields) {
  struct Case {
    json request;
    std::string path;
  };
  const json axis = {{{"field", "scene.feed.interval"}, {"values", {2}}}};
  json badBase = tinyBase();
  badBase["run"]["dt"] = -1;
  const std::vector<Case> cases = {
      {request(tinyBase(), {{{"field", "scene.feed.intervall"}, {"values", {2}}}}, 1), "grid[0].field"},
      {request(tinyBase(), {{{"field", "scene.feed"}, {"values", {2}}}}, 1), "grid[0].field"},
      {request(tinyBase(), {{{"field", "run.seed"}, {"values", {1, 2}}}}, 1), "grid[0].field"},
      {request(tinyBase(), {{{"field", "scene.feed.interval"}, {"values", json::array()}}}, 1), "grid[0].values"},
      {request(tinyBase(), json::array(), 1), "grid"},
      {request(tinyBase(), {axis[0], axis[0]}, 1), "grid[1].field"},
      {request(tinyBase(), axis, 0), "replicas"},
      {request(tinyBase(), axis, 1001), "replicas"},
      {request(tinyBase(), {{{"field", "scene.feed.interval"}, {"values", std::vector<int>(1000, 2)}}}, 11), "replicas"},
      {request(badBase, axis, 1), "base.run.dt"},
      {json{{"base", tinyBase()}, {"grid", axis}, {"executor", "cloud"}}, "executor"},
      {json{{"base", tinyBase()}, {"grid", axis}, {"replica", 2}}, "replica"},
      {json{{"base", tinyBase()}}, "grid"},
  };
  for (const Case& c : cases) {
    const SweepPlanResult r = planSweep(c.request);
    EXPECT_FALSE(r.ok()) << c.request.dump();
    EXPECT_NE(findError(r, c.path), nullptr) << c.path << " not among:\n" << allErrors(r);
    EXPECT_TRUE(r.plan.children.empty());
  }
}

// A grid value valid alone but not with the rest of the spec (the dt guard: a stiffer spring
// makes the base dt unstable) names the grid point.
TEST(SweepPlan, ACombinationErrorNamesTheGridPoint) {
  json base = tinyBase();
  base["run"]["dt"] = 4e-3;
  const SweepPlanResult r =
      planSweep(request(base, {{{"field", "scene.contact.k_n"}, {"values", {1e4, 1e6}}}}, 1));
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.errors.size(), 1u) << allErrors(r);
  EXPECT_NE(r.errors[0].path.find("grid point {\"scene.contact.k_n\":1000000.0}"), std::string::npos)
      << allErrors(r);
  EXPECT_NE(r.errors[0].path.find("run.dt"), std::string::npos) << allErrors(r);
}

TEST(SweepCost, EstimateIsTheSumOverChildrenOfTheCostModel) {
  const SweepPlanResult r = planSweep(
      request(tinyBase(), {{{"field", "scene.table_width"}, {"values", {6, 12}}}}, 2));
  ASSERT_TRUE(r.ok()) << allErrors(r);
  // Per child (sandpile/cost_model.h): 20e3 settle steps x (pile + table) + 70e3 run steps x
  // (pile + table + 14 / 2 fed), the pile being the lattice fill (cost_model_test checks it
  // against the builder) and the table w disks; two replicas of w = 6 and of w = 12.
  double expected = 0;
  for (const double w : {6.0, 12.0}) {
    const JobConfig& c = r.plan.children[w == 6.0 ? 0 : 2].config;
    ASSERT_EQ(c.scene.table_width, w);
    const double standing = static_cast<double>(initialPileSites(c)) + w;
    expected += 2 * (20e3 * standing + 70e3 * (standing + 7));
  }
  const JobCostEstimate one = estimateJobCost(r.plan.children[0].config);
  EXPECT_EQ(one.particles, static_cast<double>(initialPileSites(r.plan.children[0].config)) + 6 + 14);
  EXPECT_NEAR(one.steps, 90e3, 1e-6);
  const json e = estimateSweepCost(r.plan, 2e7, "test", 2);
  EXPECT_NEAR(e["particle_steps"].get<double>(), expected, expected * 1e-12);
  EXPECT_NEAR(e["cpu_seconds"].get<double>(), expected / 2e7, 1e-9);
  EXPECT_NEAR(e["cpu_hours"].get<double>(), expected / 2e7 / 3600, 1e-12);
  EXPECT_NEAR(e["wall_seconds"].get<double>(), expected / 2e7 / 2, 1e-9);
  EXPECT_EQ(e["children"], 4);
  EXPECT_EQ(e["sleeping_children"], 0);
  EXPECT_EQ(e["freezing_children"], 0);
  EXPECT_FALSE(e.contains("upper_bound"));
  // Sleeping children are costed awake, and the estimate says it is an upper bound for them.
  json sleepy = tinyBase();
  sleepy["scene"]["effects"]["sleeping"] = true;
  const SweepPlanResult s = planSweep(request(sleepy, {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}, 1));
  ASSERT_TRUE(s.ok()) << allErrors(s);
  const json se = estimateSweepCost(s.plan, 2e7, "test", 2);
  EXPECT_EQ(se["sleeping_children"], 2);
  ASSERT_TRUE(se.contains("upper_bound"));
  EXPECT_EQ(se["upper_bound"].get<std::string>().rfind("2 of 2 children sleep", 0), 0u) << se["upper_bound"];
  EXPECT_EQ(se["freezing_children"], 0);
}

// "run_seeds": "per_replica" (common random numbers): replica r of every point runs with the
// same seed, commonReplicaSeed(base run.seed, r), distinct across r and from any per-child seed;
// the request stores it only when not the default. Points that differ only in what is summed
// (observables.k_lr_energy) are then one trajectory: the two children of a replica end in the
// same state, bit for bit, and differ in k_l alone, translational at most total.
TEST(SweepPlan, PerReplicaRunSeedsPairThePoints) {
  const json grid = {{{"field", "observables.k_lr_energy"}, {"values", {"total", "translational"}}}};
  json req = request(tinyBase(40), grid, 2);
  const SweepPlanResult perChild = planSweep(req);
  ASSERT_TRUE(perChild.ok()) << allErrors(perChild);
  EXPECT_FALSE(perChild.plan.request.contains("run_seeds"));
  req["run_seeds"] = "per_replica";
  const SweepPlanResult r = planSweep(req);
  ASSERT_TRUE(r.ok()) << allErrors(r);
  ASSERT_EQ(r.plan.children.size(), 4u);  // point-major: (total, 0), (total, 1), (translational, 0), ...
  EXPECT_EQ(r.plan.request["run_seeds"], "per_replica");
  std::set<std::uint64_t> seeds;
  for (const SweepChild& c : r.plan.children) {
    EXPECT_EQ(c.config.run.seed, commonReplicaSeed(3, c.replica));
    EXPECT_LT(c.config.run.seed, std::uint64_t{1} << 53);
    EXPECT_EQ(parseJobSpec(c.spec_json).config.run.seed, c.config.run.seed);
    seeds.insert(c.config.run.seed);
  }
  EXPECT_EQ(seeds.size(), 2u);
  for (const SweepChild& c : perChild.plan.children) EXPECT_EQ(seeds.count(c.config.run.seed), 0u);
  // One trajectory, two readings.
  for (int replica = 0; replica < 2; ++replica) {
    const JobConfig& total = r.plan.children[static_cast<std::size_t>(replica)].config;
    const JobConfig& translational = r.plan.children[static_cast<std::size_t>(2 + replica)].config;
    const JobRun a = runJob(total, {}), b = runJob(translational, {});
    ASSERT_EQ(a.outcome, JobRun::Outcome::Finished) << a.failure;
    ASSERT_EQ(b.outcome, JobRun::Outcome::Finished) << b.failure;
    // The state hash also mixes the series, k_l among them: the particles, compared bit for bit.
    const Particles &pa = a.simulation->particles(), &pb = b.simulation->particles();
    EXPECT_EQ(pa.x, pb.x);
    EXPECT_EQ(pa.y, pb.y);
    EXPECT_EQ(pa.vx, pb.vx);
    EXPECT_EQ(pa.omega, pb.omega);
    EXPECT_EQ(a.simulation->series().find("x_top")->values, b.simulation->series().find("x_top")->values);
    const auto& ka = a.simulation->series().find("k_l")->values;
    const auto& kb = b.simulation->series().find("k_l")->values;
    ASSERT_EQ(ka.size(), kb.size());
    bool differs = false;
    for (std::size_t k = 0; k < ka.size(); ++k) {
      EXPECT_LE(kb[k], ka[k] * (1 + 1e-12) + 1e-300) << "sample " << k;
      differs = differs || kb[k] != ka[k];
    }
    EXPECT_TRUE(differs);  // rotation is part of the total
  }
}

// "pile_seeds": "per_replica" (issue 16): replica r of every point gets the same pile seed,
// pileReplicaSeed(base run.seed, r), while run seeds stay distinct per child; a base that sets
// scene.pile.seed keeps it; the default leaves it absent; the estimate counts each pile once.
TEST(SweepPlan, PerReplicaPileSeedsGiveOnePilePerReplica) {
  const json grid = {{{"field", "scene.feed.interval"}, {"values", {2, 5, 80}}}};
  json req = request(tinyBase(), grid, 3);
  req["pile_seeds"] = "per_replica";
  const SweepPlanResult r = planSweep(req);
  ASSERT_TRUE(r.ok()) << allErrors(r);
  ASSERT_EQ(r.plan.children.size(), 9u);
  std::set<std::uint64_t> runSeeds, pileSeeds;
  for (const SweepChild& c : r.plan.children) {
    ASSERT_TRUE(c.config.scene.pile.seed.has_value());
    EXPECT_EQ(*c.config.scene.pile.seed, pileReplicaSeed(3, c.replica));
    EXPECT_LT(*c.config.scene.pile.seed, std::uint64_t{1} << 53);
    EXPECT_EQ(c.config.run.seed, replicaSeed(3, r.plan.points[static_cast<std::size_t>(c.point)], c.replica));
    EXPECT_EQ(parseJobSpec(c.spec_json).config.scene.pile.seed, c.config.scene.pile.seed);  // in the stored spec
    runSeeds.insert(c.config.run.seed);
    pileSeeds.insert(*c.config.scene.pile.seed);
  }
  EXPECT_EQ(runSeeds.size(), 9u);
  EXPECT_EQ(pileSeeds.size(), 3u);
  // The points of one replica share the pile fingerprint, so one cache file.
  EXPECT_EQ(pileFingerprint(r.plan.children[0].config), pileFingerprint(r.plan.children[3].config));
  EXPECT_NE(pileFingerprint(r.plan.children[0].config), pileFingerprint(r.plan.children[1].config));
  EXPECT_EQ(r.plan.request["pile_seeds"], "per_replica");
  // Another base seed, other pile seeds; the same request, the same ones.
  EXPECT_EQ(planSweep(req).plan.children[4].spec_json, r.plan.children[4].spec_json);
  json other = req;
  other["base"]["run"]["seed"] = 4;
  EXPECT_NE(planSweep(other).plan.children[0].config.scene.pile.seed, r.plan.children[0].config.scene.pile.seed);

  // The estimate: each child's run, and the pile part of each of the 3 piles once.
  const json perReplica = estimateSweepCost(r.plan, 2e7, "test", 2);
  double expected = 0;
  for (const SweepChild& c : r.plan.children) {
    const JobCostEstimate e = estimateJobCost(c.config);
    expected += e.particle_steps - (c.point == 0 ? 0.0 : e.pile_particle_steps);
  }
  EXPECT_NEAR(perReplica["particle_steps"].get<double>(), expected, expected * 1e-12);
  EXPECT_EQ(perReplica["piles"], 3);
  EXPECT_EQ(perReplica["cached_piles"], 0);
  // Piles the server's cache holds already are not built: replica 0's pile cached, its
  // preparation drops out of the sum, and its children's run alone bounds the longest.
  const std::uint64_t held = pileFingerprint(r.plan.children[0].config);
  const json oneCached = estimateSweepCost(r.plan, 2e7, "test", 2,
                                           [&](const JobConfig& c) { return pileFingerprint(c) == held; });
  EXPECT_EQ(oneCached["cached_piles"], 1);
  const double pile0 = estimateJobCost(r.plan.children[0].config).pile_particle_steps;
  ASSERT_GT(pile0, 0.0);
  EXPECT_NEAR(oneCached["particle_steps"].get<double>(), expected - pile0, expected * 1e-12);
  const json allCached = estimateSweepCost(r.plan, 2e7, "test", 2, [](const JobConfig&) { return true; });
  EXPECT_EQ(allCached["cached_piles"], 3);
  double runsOnly = 0;
  for (const SweepChild& c : r.plan.children) {
    const JobCostEstimate e = estimateJobCost(c.config);
    runsOnly += e.particle_steps - e.pile_particle_steps;
  }
  EXPECT_NEAR(allCached["particle_steps"].get<double>(), runsOnly, runsOnly * 1e-12);
  // With more workers than children the longest child sets the wall time: with its pile when
  // that is built, without when cached.
  double longest = 0, longestRun = 0;
  for (const SweepChild& c : r.plan.children) {
    const JobCostEstimate e = estimateJobCost(c.config);
    longest = std::max(longest, e.particle_steps);
    longestRun = std::max(longestRun, e.particle_steps - e.pile_particle_steps);
  }
  ASSERT_LT(longestRun, longest);
  EXPECT_NEAR(estimateSweepCost(r.plan, 2e7, "test", 1000)["wall_seconds"].get<double>(), longest / 2e7, longest * 1e-19);
  EXPECT_NEAR(estimateSweepCost(r.plan, 2e7, "test", 1000, [](const JobConfig&) { return true; })["wall_seconds"].get<double>(),
              longestRun / 2e7, longestRun * 1e-19);

  // A pile seed in the base is kept by every child.
  json fixed = req;
  fixed["base"]["scene"]["pile"]["seed"] = 77;
  for (const SweepChild& c : planSweep(fixed).plan.children) EXPECT_EQ(c.config.scene.pile.seed, std::optional<std::uint64_t>(77));
  // The default: no pile seed, each child's pile from its run.seed; the stored request
  // does not name the option.
  const SweepPlanResult plain = planSweep(request(tinyBase(), grid, 3));
  ASSERT_TRUE(plain.ok()) << allErrors(plain);
  for (const SweepChild& c : plain.plan.children) EXPECT_FALSE(c.config.scene.pile.seed.has_value());
  EXPECT_FALSE(plain.plan.request.contains("pile_seeds"));
  EXPECT_EQ(estimateSweepCost(plain.plan, 2e7, "test", 2)["piles"], 9);
  EXPECT_GT(estimateSweepCost(plain.plan, 2e7, "test", 2)["particle_steps"].get<double>(),
            perReplica["particle_steps"].get<double>());
}

// Issue 13, findings 1 and 2, and a grid whose point count wraps in 64 bits: each is an error
// of the request, never a crash or an empty sweep.
TEST(SweepParse, DeepNestingHugeNumbersAndWrappingGridsAreRefused) {
  json document;
  FieldError error;
  bool malformed = false;
  const std::string deep = "{\"executor\":" + std::string(400000, '[') + std::string(400000, ']') + "}";
  EXPECT_FALSE(parseSweepRequest(deep, document, error, malformed));
  EXPECT_FALSE(malformed);
  EXPECT_EQ(error.path, "");
  EXPECT_NE(error.value.find("nesting deeper than 32"), std::string::npos) << error.value;

  EXPECT_FALSE(parseSweepRequest(R"({"base":{"run":{"duration":1e400}},"grid":[]})", document, error, malformed));
  EXPECT_TRUE(malformed);
  EXPECT_NE(error.value.find("1e400"), std::string::npos) << error.value;

  EXPECT_FALSE(parseSweepRequest(R"({"grid": [)", document, error, malformed));
  EXPECT_TRUE(malformed);
  EXPECT_NE(error.value.find("malformed JSON at byte"), std::string::npos) << error.value;

  ASSERT_TRUE(parseSweepRequest(minimalRequestText(), document, error, malformed));
  EXPECT_TRUE(planSweep(document).ok());

  // 8 axes of 512 values: 2^72 points, 0 in 64-bit arithmetic.
  const std::vector<std::string> fields = {"scene.feed.interval", "scene.table_width", "run.dt",
                                           "run.duration", "run.transient", "scene.radius_min",
                                           "scene.radius_max", "run.sample_interval"};
  json grid = json::array();
  for (const std::string& f : fields) grid.push_back({{"field", f}, {"values", std::vector<double>(512, 0.0)}});
  const SweepPlanResult wrapped = planSweep({{"grid", grid}});
  ASSERT_FALSE(wrapped.ok());
  ASSERT_NE(findError(wrapped, "replicas"), nullptr) << allErrors(wrapped);
  EXPECT_NE(findError(wrapped, "replicas")->allowed.find("more than 10000 points"), std::string::npos);
  EXPECT_TRUE(wrapped.plan.children.empty());
}

// ---- The service on a store and runner ---------------------------------------------------

struct Service {
  test::TempDir dir;
  JobStore store;
  JobRunner runner;
  SweepService sweeps;
  explicit Service(int workers)
      : store((dir.path / "db.sqlite").string()),
        runner(store, RunnerOptions{workers, (dir.path / "piles").string(), 0.2, 100.0}),
        sweeps(store, runner, SweepOptions{}) {}

  SweepRecord submit(const json& req) {
    const SweepPlanResult r = planSweep(req);
    EXPECT_TRUE(r.ok()) << allErrors(r);
    bool created = false;
    return sweeps.submit(r.plan, sweeps.estimate(r.plan), "", &created);
  }
  bool waitFor(const std::function<bool()>& done, std::chrono::seconds timeout = 120s) {
    return sandpile::test::waitUntil(done, timeout, "the sweep", 50ms);
  }
  std::string status(const SweepRecord& s) { return sweeps.status(*store.sweep(s.id))["status"]; }
};

TEST(SweepService, PooledResultsEqualTheAnalysisOfAllReplicaSegmentsTogether) {
  Service svc(2);
  const SweepRecord s = svc.submit(
      request(tinyBase(), {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}, 2));
  ASSERT_TRUE(svc.waitFor([&] { return svc.status(s) == "successful"; })) << svc.sweeps.status(s).dump();
  // The sweep finished when its last child did.
  std::string last;
  for (const JobRecord& job : svc.store.sweepJobs(s.id)) last = std::max(last, job.finished);
  EXPECT_FALSE(last.empty());
  EXPECT_EQ(svc.sweeps.status(*svc.store.sweep(s.id))["finished"], last);
  const json results = svc.sweeps.results(s);
  ASSERT_EQ(results["rows"].size(), 2u);
  EXPECT_TRUE(results["complete"]);
  for (const json& row : results["rows"]) {
    EXPECT_EQ(row["replicas"], 2);
    EXPECT_EQ(row["replicas_successful"], 2);
    // By hand: every replica's x_top spectrum, their segments pooled, fitted.
    std::vector<Spectrum> spectra;
    JobConfig config;
    for (const json& id : row["jobs"]) {
      config = parseJobSpec(svc.store.job(id.get<std::string>())->spec_json).config;
      const Series series = loadSeries(svc.store, id.get<std::string>());
      spectra.push_back(*analyseSeries(series, config).x_top_spectrum);
    }
    const PowerLawFit fit = fitPowerLaw(poolSpectra(spectra), config.analysis.fit);
    ASSERT_TRUE(row["alpha"].is_object()) << row.dump();
    EXPECT_EQ(row["alpha"]["value"].get<double>(), fit.value);
    EXPECT_EQ(row["alpha"]["stderr"].get<double>(), fit.std_error);
    EXPECT_EQ(row["alpha"]["segments"], 6);  // 3 segments of 20 in 60, two replicas
    EXPECT_EQ(row["parameters"]["scene.feed.interval"], config.scene.feed.interval);
  }
  const std::string csv = SweepService::resultsCsv(results);
  EXPECT_NE(csv.find("scene.feed.interval,replicas,replicas_successful,complete,alpha,"), std::string::npos) << csv;
  EXPECT_NE(SweepService::alphaSvg(results, "").find("<svg"), std::string::npos);
  EXPECT_NE(SweepService::alphaVsRatioSvg(results).find("<svg"), std::string::npos);
}

// A 3D sweep: rows carry alpha_phi and alpha_theta pooled the same way (alpha is null), and
// the alpha plot draws alpha_phi.
TEST(SweepService, ThreeDimensionalRowsPoolAlphaPhiAndAlphaTheta) {
  Service svc(2);
  json base = {{"scene", {{"dimension", 3}, {"table_width", 8}, {"feed", {{"height", 8}}},
                          {"pile", {{"settle_time", 20}}}}},
               {"run", {{"duration", 40}, {"transient", 10}, {"seed", 5}}},
               {"analysis", {{"spectrum", {{"segment_length", 20}}}, {"fit", {{"f_lo", 0.1}, {"f_hi", 2}}}}}};
  const SweepRecord s = svc.submit(request(base, {{{"field", "scene.feed.interval"}, {"values", {2}}}}, 2));
  ASSERT_TRUE(svc.waitFor([&] { return svc.status(s) == "successful"; })) << svc.sweeps.status(s).dump();
  const json row = svc.sweeps.results(s)["rows"][0];
  EXPECT_TRUE(row["alpha"].is_null()) << row.dump();
  ASSERT_TRUE(row["alpha_phi"].is_object()) << row.dump();
  ASSERT_TRUE(row["alpha_theta"].is_object()) << row.dump();
  std::vector<Spectrum> phi;
  JobConfig config;
  for (const json& id : row["jobs"]) {
    config = parseJobSpec(svc.store.job(id.get<std::string>())->spec_json).config;
    phi.push_back(*analyseSeries(loadSeries(svc.store, id.get<std::string>()), config).phi_spectrum);
  }
  EXPECT_EQ(row["alpha_phi"]["value"].get<double>(), fitPowerLaw(poolSpectra(phi), config.analysis.fit).value);
  EXPECT_EQ(row["alpha_phi"]["segments"], 4);
  for (const json& m : row["messages"])  // only the 2D-only parts (T_a, f(w)) are skipped
    EXPECT_EQ(m.get<std::string>().find("alpha"), std::string::npos) << m;
  EXPECT_NE(SweepService::alphaSvg(svc.sweeps.results(s), "").find("<circle"), std::string::npos);
}

TEST(SweepService, PartialResultsWhileRunningThenDismissalStopsTheRest) {
  Service svc(1);
  // Six children, each long enough (4000 time units) to be caught running.
  const SweepRecord s = svc.submit(
      request(tinyBase(4000), {{{"field", "scene.feed.interval"}, {"values", {2, 5, 10}}}}, 2));
  ASSERT_TRUE(svc.waitFor([&] { return svc.sweeps.status(s)["counts"]["running"] == 1; }));
  const json running = svc.sweeps.status(*svc.store.sweep(s.id));
  EXPECT_TRUE(running["finished"].is_null());  // not while children run
  EXPECT_GT(running["eta_seconds"].get<double>(), 0);
  EXPECT_EQ(running["eta_basis"], "rate");  // no child successful yet
  const json partial = svc.sweeps.results(s);
  EXPECT_FALSE(partial["complete"]);
  EXPECT_EQ(partial["rows"].size(), 3u);
  for (const json& row : partial["rows"]) EXPECT_FALSE(row["complete"]);
  EXPECT_NE(SweepService::alphaSvg(partial, "").find("partial"), std::string::npos);

  EXPECT_EQ(svc.sweeps.dismiss(s), 6);
  ASSERT_TRUE(svc.waitFor([&] { return svc.status(s) == "dismissed"; }, 10s));
  const json after = svc.sweeps.status(*svc.store.sweep(s.id));
  EXPECT_EQ(after["counts"]["dismissed"], 6);
  EXPECT_FALSE(after["dismissed"].is_null());
  // The worker running a child sees the dismissal within one chunk of steps.
  EXPECT_TRUE(svc.waitFor([&] { return svc.runner.busyWorkers() == 0; }, 10s));
}

// Before any child has run, a sweep's time to finish is its children's cost over the rate, and
// a child's cost holds its pile's preparation (settling, sandpile/cost_model.h) only where it
// will build the pile: once per pile the cache lacks, not at all once the cache holds it, as
// the sweep's estimate counts it. Two replicas of two points with "pile_seeds": "per_replica":
// two piles, each shared by two children. The runner is stopped, so every child stays queued.
TEST(SweepService, TimeToFinishCountsAPilesPreparationOnceAndNoneWhenCached) {
  Service svc(1);
  svc.runner.requestStop();
  json req = request(tinyBase(), {{{"field", "scene.feed.interval"}, {"values", {2, 5}}}}, 2);
  req["pile_seeds"] = "per_replica";
  const SweepRecord s = svc.submit(req);
  const json before = svc.sweeps.status(*svc.store.sweep(s.id));
  ASSERT_EQ(before["counts"]["accepted"], 4);
  ASSERT_EQ(before["eta_basis"], "rate");
  const double rate = before["estimate"]["rate"].get<double>();
  double all = 0, pile = 0, firstOfPile = 0;
  std::set<std::string> piles;
  const PileCache cache((svc.dir.path / "piles").string());
  for (const JobRecord& job : svc.store.sweepJobs(s.id)) {
    const JobConfig c = parseJobSpec(job.spec_json).config;
    const JobCostEstimate e = estimateJobCost(c);
    ASSERT_GT(e.pile_particle_steps, 0);
    all += e.particle_steps - e.pile_particle_steps;
    pile += e.pile_particle_steps;
    if (piles.insert(cache.pathFor(c)).second) firstOfPile += e.pile_particle_steps;
  }
  ASSERT_EQ(piles.size(), 2u);
  ASSERT_LT(firstOfPile, pile);
  // One worker: the children one after another.
  EXPECT_NEAR(before["eta_seconds"].get<double>(), (all + firstOfPile) / rate, 1e-9 * (all + firstOfPile) / rate);
  EXPECT_NEAR(before["estimate"]["particle_steps"].get<double>(), all + firstOfPile, 1e-9 * (all + firstOfPile));
  for (const std::string& file : piles) {
    std::filesystem::create_directories(std::filesystem::path(file).parent_path());
    std::ofstream(file) << "a pile";
  }
  const json cached = svc.sweeps.status(*svc.store.sweep(s.id));
  EXPECT_NEAR(cached["eta_seconds"].get<double>(), all / rate, 1e-9 * all / rate);
}

// A sweep's time to finish (sweep_service.h): from its finished siblings' seconds per
// particle-step when it has any (here 80 s / 200 = 0.4), else from the rate. Two workers:
// the running children free theirs after 25 s (its own ETA) and 100 x 0.75 x 0.4 = 30 s;
// the three queued ones (40 s each) go to the worker free first: 25 + 40, 30 + 40, 65 + 40.
TEST(SweepService, TimeToFinishComesFromTheSiblingsDoneThenTheRate) {
  using S = JobStatus;
  std::vector<ChildTime> children = {{S::Successful, 100, 1, -1, 50}, {S::Successful, 100, 1, -1, 30},
                                     {S::Running, 100, 0.5, 25, -1},  {S::Running, 100, 0.25, -1, -1},
                                     {S::Accepted, 100, 0, -1, -1},   {S::Accepted, 100, 0, -1, -1},
                                     {S::Accepted, 100, 0, -1, -1},   {S::Failed, 100, 1, -1, -1}};
  SweepEta eta = sweepEta(children, 2, 1e9);
  EXPECT_DOUBLE_EQ(eta.seconds, 105);
  EXPECT_EQ(eta.basis, "children finished");
  // No sibling with its seconds (unknown: -1): 1 / rate, 0.1 s per particle-step.
  for (ChildTime& c : children)
    if (c.status == S::Successful) c.seconds = -1;
  eta = sweepEta(children, 2, 10);
  // The workers free at 25 and 100 x 0.75 x 0.1 = 7.5; the queued ones (10 s each) end at
  // 17.5, 27.5 (the second worker) and 35 (the first).
  EXPECT_DOUBLE_EQ(eta.seconds, 35);
  EXPECT_EQ(eta.basis, "rate");
  // Only queued children, no worker counted (0 is taken as 1): one after another.
  const std::vector<ChildTime> queued(3, ChildTime{S::Accepted, 100, 0, -1, -1});
  EXPECT_DOUBLE_EQ(sweepEta(queued, 0, 10).seconds, 30);
  EXPECT_DOUBLE_EQ(sweepEta(queued, 2, 10).seconds, 20);  // 10 + 10 on one worker, 10 on the other
  // Every child final: nothing left, no basis.
  eta = sweepEta({{S::Successful, 100, 1, -1, 50}, {S::Dismissed, 100, 1, -1, -1}}, 2, 10);
  EXPECT_EQ(eta.seconds, 0);
  EXPECT_EQ(eta.basis, "");
}

// One worker, a sweep of six children queued first, then a single job: the single job starts
// as soon as the child running when it arrived is done, not after the whole sweep.
TEST(SweepService, ASingleJobIsNotStarvedByALargeSweep) {
  Service svc(1);
  const SweepRecord s = svc.submit(
      request(tinyBase(200), {{{"field", "scene.feed.interval"}, {"values", {2, 3, 4}}}}, 2));
  const std::string single = svc.store.createJob(canonicalJson(parseJobSpec(tinyBase(20).dump()).config), "").id;
  svc.runner.enqueue(single);
  ASSERT_TRUE(svc.waitFor([&] { return svc.store.job(single)->status == JobStatus::Successful; }));
  int sweepChildrenStartedBefore = 0;
  const std::string started = svc.store.job(single)->started;
  for (const JobRecord& j : svc.store.sweepJobs(s.id))
    if (!j.started.empty() && j.started < started) ++sweepChildrenStartedBefore;
  EXPECT_LE(sweepChildrenStartedBefore, 2);  // the one running, and at most the next in turn
  svc.sweeps.dismiss(*svc.store.sweep(s.id));
}

// The study's parts that share piles (docs/reproduction/parts): replica r of each part of a
// group starts from one pile, so the first part run prepares it and the others load it from
// the pile cache. piles-w160 prepares the a2d-w160 parts' piles with a run nobody reads; the
// T = 2 and T = 80 parts of each feed case share theirs. A part edited out of step (another
// seed, a scene field) would make its children prepare their piles again, silently.
TEST(Sweep, StudyPartsThatShareTheirPilesHaveTheSamePileFingerprints) {
  const auto fingerprints = [](const std::string& part) {
    std::ifstream in(std::string(SANDPILE_SOURCE_DIR) + "/docs/reproduction/parts/" + part + ".json");
    EXPECT_TRUE(in) << part;
    const SweepPlanResult r = planSweep(json::parse(in).at("sweep"));
    EXPECT_TRUE(r.ok()) << part << ": " << (r.errors.empty() ? "" : r.errors[0].path + " " + r.errors[0].allowed);
    std::vector<std::uint64_t> out;
    for (const SweepChild& c : r.plan.children) out.push_back(pileFingerprint(c.config));
    return out;
  };
  const std::vector<std::vector<std::string>> groups = {
      {"piles-w160", "a2d-w160-T1", "a2d-w160-T2", "a2d-w160-T5", "a2d-w160-T10", "a2d-w160-T20", "a2d-w160-T40", "a2d-w160-T80"},
      {"feed-T2-centre", "feed-T80-centre"},
      {"feed-T2-uniform", "feed-T80-uniform"},
      {"feed-T2-excluded", "feed-T80-excluded"}};
  std::set<std::uint64_t> seen;
  for (const std::vector<std::string>& group : groups) {
    const std::vector<std::uint64_t> first = fingerprints(group[0]);
    ASSERT_EQ(first.size(), 10u) << group[0];
    EXPECT_EQ(std::set<std::uint64_t>(first.begin(), first.end()).size(), first.size()) << group[0] << ": a pile per replica";
    for (std::uint64_t f : first) EXPECT_TRUE(seen.insert(f).second) << group[0] << ": a pile of another group";
    for (std::size_t k = 1; k < group.size(); ++k) EXPECT_EQ(fingerprints(group[k]), first) << group[k] << " vs " << group[0];
  }
}

}  // namespace
}  // namespace sandpile
