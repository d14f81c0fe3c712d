// The initial pile's preparation (issue 16, "The pile's state at large T";
// sandpile/pile_preparation.h, docs/model.md "The initial pile"): the fed preparation
// converges on w = 20 and gives the same bits twice; "lattice" is the pile of before, bit for
// bit; the pile fingerprint covers every fed field and leaves the lattice key alone; a pile
// seed makes one pile for several run seeds; an unconverged pile fails the job naming the
// fields; a cancel stops it within a second; the pile cache keeps the record, refuses damaged
// or forged files and still reads the old format; results.json carries the record; the cost
// model counts the preparation.
#include <gtest/gtest.h>

#include <pthread.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "job_results.h"
#include "jobspec.h"
#include "sandpile/byte_stream.h"
#include "sandpile/cost_model.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/job_pipeline.h"
#include "sandpile/pile_preparation.h"
#include "sandpile/rng.h"
#include "test_support.h"

namespace sandpile {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

JobConfig parse(const std::string& text) {
  const SpecResult r = parseJobSpec(text);
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].path + ": " + r.errors[0].allowed);
  return r.config;
}

// w = 20 at H = 20 with the default preparation but for windows of 100 instead of 500, so that
// the test takes seconds (about 1 s of feeding per 500 time units on one core): seed 7
// converges at t = 600 (windows 400-500, 500-600 quiet after 300-400).
JobConfig fedW20() {
  return parse(R"({"scene": {"table_width": 20, "feed": {"height": 20},
                   "pile": {"preparation": "fed", "drift_window": 100, "feed_max_time": 4000}},
                   "run": {"seed": 7}})");
}

// A tiny fed pile for the cache and the pipeline: w = 8, a short settle, one quiet pair of
// 20-long windows with loose tolerances (converges within a few windows, well under a second).
JobConfig tinyFed() {
  return parse(R"({"scene": {"table_width": 8, "feed": {"height": 5, "interval": 0.5},
                   "pile": {"preparation": "fed", "settle_time": 5, "feed_interval": 1, "drift_window": 20,
                            "drift_windows": 1, "count_tolerance": 0.5, "slope_tolerance": 1,
                            "feed_max_time": 400}},
                   "run": {"duration": 3, "sample_interval": 0.05, "seed": 5}})");
}

std::vector<std::uint8_t> bytesOf(const SimulationState& s) {
  ByteWriter w;
  s.particles.serialize(w);
  s.neighbours.serialize(w);
  return std::move(w.bytes());
}

void expectSameRecord(const PilePreparationRecord& a, const PilePreparationRecord& b) {
  EXPECT_EQ(a.seed, b.seed);
  ASSERT_EQ(a.windows.size(), b.windows.size());
  for (std::size_t k = 0; k < a.windows.size(); ++k) {
    EXPECT_EQ(a.windows[k].end_time, b.windows[k].end_time);
    EXPECT_EQ(a.windows[k].mean_count, b.windows[k].mean_count);
    EXPECT_EQ(a.windows[k].mean_slope, b.windows[k].mean_slope);
  }
  EXPECT_EQ(a.converged_at, b.converged_at);
  EXPECT_EQ(a.fed, b.fed);
  EXPECT_EQ(a.removed, b.removed);
  EXPECT_EQ(a.lattice.count, b.lattice.count);
  EXPECT_EQ(a.prepared.slope, b.prepared.slope);
}

// ---- The preparation.

TEST(PilePreparation, FedW20ConvergesAndGivesTheSameBitsTwice) {
  const JobConfig c = fedW20();
  const PreparedPile a = preparePile(c);
  ASSERT_TRUE(a.record);
  const PilePreparationRecord& r = *a.record;
  const PileConfig& p = c.scene.pile;
  // Converged: the last drift_windows window pairs are quiet, at the last window.
  ASSERT_GE(r.windows.size(), p.drift_windows + 1);
  EXPECT_EQ(r.converged_at, r.windows.back().end_time);
  EXPECT_LE(r.converged_at, p.feed_max_time);
  for (std::size_t k = r.windows.size() - p.drift_windows; k < r.windows.size(); ++k) {
    const PileWindow &before = r.windows[k - 1], &after = r.windows[k];
    EXPECT_LT(std::abs(after.mean_count - before.mean_count) / before.mean_count, p.count_tolerance) << k;
    EXPECT_LT(std::abs(after.mean_slope - before.mean_slope), p.slope_tolerance) << k;
  }
  for (std::size_t k = 0; k < r.windows.size(); ++k) EXPECT_DOUBLE_EQ(r.windows[k].end_time, 100.0 * (k + 1));
  // One drop every 2 up to the convergence; the fed pile holds more than the lattice heap.
  EXPECT_NEAR(static_cast<double>(r.fed), r.converged_at / 2, 1.0);
  EXPECT_GT(r.prepared.count, r.lattice.count + 10);
  EXPECT_LE(r.prepared.count, static_cast<double>(a.state.particles.mobileCount()));
  EXPECT_GE(r.prepared.count, static_cast<double>(a.state.particles.mobileCount()) - 2);
  EXPECT_GT(r.prepared.slope, 0.2);
  EXPECT_LT(r.prepared.slope, 1.0);
  EXPECT_EQ(r.seed, c.run.seed);
  // The pile is at rest: nothing falls, the settle ran.
  double kinetic = 0;
  for (std::size_t i = a.state.particles.fixed; i < a.state.particles.size(); ++i)
    kinetic += a.state.particles.kineticEnergy(i);
  EXPECT_LT(kinetic / static_cast<double>(a.state.particles.mobileCount()), 1e-6);

  const PreparedPile b = preparePile(c);
  EXPECT_EQ(bytesOf(a.state), bytesOf(b.state));
  ASSERT_TRUE(b.record);
  expectSameRecord(*a.record, *b.record);
}

// "lattice" is the pile of before issue 16, and a pile seed S gives the lattice pile of
// run.seed S: the same bits and the same key.
TEST(PilePreparation, LatticeIsThePileOfBeforeAndAPileSeedStandsForRunSeed) {
  const JobConfig c = parse(R"({"scene": {"table_width": 12, "pile": {"settle_time": 20}}, "run": {"seed": 3}})");
  const PreparedPile lattice = preparePile(c);
  EXPECT_FALSE(lattice.record);
  EXPECT_EQ(bytesOf(lattice.state), bytesOf(buildLatticePile(c)));
  EXPECT_EQ(bytesOf(lattice.state), bytesOf(buildInitialPile(c)));

  JobConfig seeded = c;
  seeded.run.seed = 99;
  seeded.scene.pile.seed = 3;
  EXPECT_EQ(bytesOf(buildInitialPile(seeded)), bytesOf(lattice.state));
  EXPECT_EQ(pileFingerprint(seeded), pileFingerprint(c));
  EXPECT_NE(runFingerprint(seeded), runFingerprint(c));  // the run's own drops come from 99
  JobConfig other = c;
  other.run.seed = 4;
  EXPECT_NE(bytesOf(buildInitialPile(other)), bytesOf(lattice.state));
}

// A pile seed shared by two specs of different run.seed: the same fed pile, one cache file.
TEST(PilePreparation, APileSeedSharedByTwoRunSeedsGivesOnePile) {
  JobConfig a = tinyFed(), b = tinyFed();
  a.run.seed = 1;
  b.run.seed = 2;
  a.scene.pile.seed = b.scene.pile.seed = 40;
  EXPECT_EQ(pileFingerprint(a), pileFingerprint(b));
  EXPECT_NE(runFingerprint(a), runFingerprint(b));
  const PreparedPile pa = preparePile(a), pb = preparePile(b);
  EXPECT_EQ(bytesOf(pa.state), bytesOf(pb.state));
  test::TempDir dir;
  const PileCache cache(dir.path.string());
  EXPECT_TRUE(cache.load(a).built);
  const PileLoad fromB = cache.load(b);
  EXPECT_FALSE(fromB.built);
  EXPECT_EQ(bytesOf(fromB.state), bytesOf(pa.state));
  // Without the pile seed each run seed has its own pile.
  a.scene.pile.seed.reset();
  b.scene.pile.seed.reset();
  EXPECT_NE(pileFingerprint(a), pileFingerprint(b));
  EXPECT_NE(bytesOf(preparePile(a).state), bytesOf(preparePile(b).state));
}

TEST(PilePreparation, FingerprintCoversEveryFedFieldAndLeavesTheLatticeKeyAlone) {
  const JobConfig lattice;
  const std::uint64_t latticeKey = pileFingerprint(lattice);
  // The fed fields, and the feeding the preparation uses, do not touch a lattice pile's key.
  JobConfig unused = lattice;
  unused.scene.pile.feed_interval = 3;
  unused.scene.pile.count_tolerance = 0.5;
  unused.scene.pile.feed_max_time = 1e5;
  unused.scene.feed.height = 7;
  EXPECT_EQ(pileFingerprint(unused), latticeKey);
  EXPECT_EQ(runFingerprint(JobConfig{}), runFingerprint(lattice));

  JobConfig fed = lattice;
  fed.scene.pile.preparation = PilePreparation::Fed;
  const std::uint64_t fedKey = pileFingerprint(fed);
  EXPECT_NE(fedKey, latticeKey);
  EXPECT_NE(runFingerprint(fed), runFingerprint(lattice));
  const std::vector<std::pair<const char*, void (*)(JobConfig&)>> changes = {
      {"feed_interval", [](JobConfig& c) { c.scene.pile.feed_interval = 3; }},
      {"drift_window", [](JobConfig& c) { c.scene.pile.drift_window = 400; }},
      {"drift_windows", [](JobConfig& c) { c.scene.pile.drift_windows = 3; }},
      {"count_tolerance", [](JobConfig& c) { c.scene.pile.count_tolerance = 0.02; }},
      {"slope_tolerance", [](JobConfig& c) { c.scene.pile.slope_tolerance = 0.02; }},
      {"feed_max_time", [](JobConfig& c) { c.scene.pile.feed_max_time = 30000; }},
      {"settle_time", [](JobConfig& c) { c.scene.pile.settle_time = 100; }},
      {"pile seed", [](JobConfig& c) { c.scene.pile.seed = 5; }},
      {"run.seed", [](JobConfig& c) { c.run.seed = 5; }},
      {"feed.height", [](JobConfig& c) { c.scene.feed.height = 7; }},
      {"feed.position", [](JobConfig& c) { c.scene.feed.position = FeedPosition::Uniform; }},
      {"feed.exclusion", [](JobConfig& c) { c.scene.feed.exclusion = 3; }},
  };
  for (const auto& [name, change] : changes) {
    JobConfig c = fed;
    change(c);
    EXPECT_NE(pileFingerprint(c), fedKey) << name;
  }
  // The run's own feed interval is not the preparation's: the feed intervals of a sweep share
  // one fed pile.
  JobConfig slower = fed;
  slower.scene.feed.interval = 80;
  EXPECT_EQ(pileFingerprint(slower), fedKey);
}

// Not converged by feed_max_time: the preparation throws, the job fails with a message that
// names the fields and the values, and nothing runs.
TEST(PilePreparation, AnUnconvergedPileFailsTheJobNamingTheFields) {
  JobConfig c = tinyFed();
  c.scene.pile.count_tolerance = 1e-9;
  c.scene.pile.slope_tolerance = 1e-9;
  c.scene.pile.feed_max_time = 60;
  ASSERT_TRUE(validate(c).empty());
  try {
    preparePile(c);
    ADD_FAILURE() << "no exception";
  } catch (const PilePreparationFailed& e) {
    const std::string what = e.what();
    for (const char* word : {"scene.pile.feed_max_time = 60", "scene.pile.count_tolerance = 1e-09",
                             "scene.pile.slope_tolerance = 1e-09", "scene.pile.drift_windows = 1", "3 windows"})
      EXPECT_NE(what.find(word), std::string::npos) << what << "\nlacks " << word;
  }
  test::TempDir dir;
  JobHooks hooks;
  hooks.pile_cache = dir.path.string();
  const JobRun run = runJob(c, hooks);
  EXPECT_EQ(run.outcome, JobRun::Outcome::Failed);
  EXPECT_FALSE(run.simulation);
  EXPECT_NE(run.failure.find("did not converge"), std::string::npos) << run.failure;
  EXPECT_TRUE(std::filesystem::is_empty(dir.path));  // nothing cached
}

// CPU seconds the thread has used (its CPU clock).
double threadCpuSeconds(pthread_t thread) {
  clockid_t clock;
  timespec t{};
  if (pthread_getcpuclockid(thread, &clock) != 0 || clock_gettime(clock, &t) != 0) return -1;
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// A stop requested while the pile is fed is seen within a second (the token every step).
TEST(PilePreparation, ACancelStopsTheFeedingWithinASecond) {
  JobConfig c = fedW20();
  c.scene.pile.count_tolerance = 1e-9;  // it would feed for feed_max_time
  c.scene.pile.feed_max_time = 1e5;
  // The stop must land in the feeding, past the lattice settle: the preparation is stopped once
  // its thread has used twice the CPU time of the lattice build alone, timed here (the
  // deterministic work before the feeding), however slow or loaded the machine.
  const pthread_t preparing = pthread_self();
  const double before = threadCpuSeconds(preparing);
  buildLatticePile(c);
  const double lattice = threadCpuSeconds(preparing) - before;
  ASSERT_GT(lattice, 0);
  CancelToken token;
  std::atomic<bool> returned{false};
  Clock::time_point requested;
  std::thread stopper([&] {
    const double start = threadCpuSeconds(preparing);
    EXPECT_TRUE(test::waitUntil([&] { return returned || threadCpuSeconds(preparing) - start > 2 * lattice; },
                                std::chrono::seconds(120), "the preparation to be past its lattice settle"));
    requested = Clock::now();
    token.request(StopKind::Dismiss);
  });
  bool cancelled = false;
  try {
    preparePile(c, &token);
  } catch (const Cancelled& stop) {
    cancelled = stop.kind() == StopKind::Dismiss;
  }
  const Clock::time_point stopped = Clock::now();
  returned = true;
  stopper.join();
  EXPECT_TRUE(cancelled);
  std::printf("lattice build %.3f CPU-s; stopped %.3f CPU-s into the preparation, %.4f s after the request\n",
              lattice, threadCpuSeconds(preparing) - before - lattice,
              std::chrono::duration<double>(stopped - requested).count());
  // The bound is the promise (docs/reliability.md: a cancel is seen within a second); a step
  // of this pile takes microseconds, so a loaded machine keeps it by far.
  EXPECT_LT(std::chrono::duration<double>(stopped - requested).count(), 1.0);
}

// ---- The pile cache.

TEST(PileCache, AFedPileComesBackWithItsRecord) {
  const JobConfig c = tinyFed();
  test::TempDir dir;
  const PileCache cache(dir.path.string());
  EXPECT_FALSE(cache.read(c));
  const PileLoad built = cache.load(c);
  EXPECT_TRUE(built.built);
  ASSERT_TRUE(built.record);
  const PileLoad again = cache.load(c);
  EXPECT_FALSE(again.built);
  EXPECT_TRUE(again.rejected.empty());
  EXPECT_EQ(bytesOf(again.state), bytesOf(built.state));
  ASSERT_TRUE(again.record);
  expectSameRecord(*again.record, *built.record);
  // What the cache returns is what a build gives.
  EXPECT_EQ(bytesOf(again.state), bytesOf(preparePile(c).state));
}

std::vector<std::uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void writeBytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}


// Damaged and forged files are refused with a reason, and the pile is rebuilt and rewritten.
TEST(PileCache, ADamagedOrForgedFileIsRefusedCleanlyAndRebuilt) {
  const JobConfig c = tinyFed();
  test::TempDir dir;
  const PileCache cache(dir.path.string());
  const PileLoad good = cache.load(c);
  const std::string path = cache.pathFor(c);
  const std::vector<std::uint8_t> original = readBytes(path);
  const std::uint64_t key = pileFingerprint(c);
  const std::vector<std::uint8_t> payload(original.begin() + 28, original.end());

  // A payload whose particles are `state`'s, then the original record section.
  auto forge = [&](SimulationState state) {
    ByteWriter w;
    state.particles.serialize(w);
    state.neighbours.serialize(w);
    std::vector<std::uint8_t> bytes = std::move(w.bytes());
    ByteReader r(payload);
    SimulationState skip;
    skip.particles.deserialize(r);
    skip.neighbours.deserialize(r);
    const std::size_t at = bytesOf(skip).size();
    bytes.insert(bytes.end(), payload.begin() + static_cast<std::ptrdiff_t>(at), payload.end());
    return test::sealedPileFile(key, bytes);
  };
  SimulationState nan = good.state;
  nan.particles.x.back() = std::nan("");
  SimulationState moved = good.state;
  moved.particles.x[0] += 0.25;  // a table disk out of place
  SimulationState big = good.state;
  big.particles.radius.back() = 3;

  std::vector<std::uint8_t> flipped = original, truncated = original, otherKey = original;
  flipped[original.size() / 2] ^= 0x40;
  truncated.resize(original.size() - 9);
  otherKey[4] ^= 1;
  // The record forged: a window too many, a count beyond the particles there can be.
  std::vector<std::uint8_t> noRecord = payload;
  noRecord.resize(bytesOf(good.state).size());
  noRecord.push_back(0);

  const std::vector<std::pair<std::vector<std::uint8_t>, const char*>> cases = {
      {flipped, "checksum"},
      {truncated, "says"},
      {otherKey, "key"},
      {{1, 2, 3}, "cannot be read"},
      {std::vector<std::uint8_t>(64, 0), "magic"},
      {forge(nan), "not finite"},
      {forge(moved), "table"},
      {forge(big), "radius"},
      {test::sealedPileFile(key, noRecord), "record"},
  };
  for (const auto& [bytes, reason] : cases) {
    SCOPED_TRACE(reason);
    writeBytes(path, bytes);
    std::string why;
    EXPECT_FALSE(cache.read(c, &why));
    EXPECT_NE(why.find(reason), std::string::npos) << why;
    const PileLoad rebuilt = cache.load(c);
    EXPECT_TRUE(rebuilt.built);
    EXPECT_EQ(rebuilt.rejected, why);
    EXPECT_EQ(bytesOf(rebuilt.state), bytesOf(good.state));
    EXPECT_EQ(readBytes(path), original);  // rewritten good
  }

  // A neighbour pair beyond the particles, the checksum made right: refused before any kernel
  // indexes with it. (The list is the one serialized; the pair is appended to its bytes.)
  {
    ByteReader r(payload);
    SimulationState s;
    s.particles.deserialize(r);
    ByteWriter w;
    s.particles.serialize(w);
    std::vector<std::uint8_t> bytes = std::move(w.bytes());
    // skin, width, valid, then the pairs vector: one pair (0, 10^6).
    ByteWriter list;
    list.put(0.2);
    list.put<std::int32_t>(1);
    list.put<std::uint8_t>(1);
    list.putVector(std::vector<Pair>{{0, 1000000}});
    list.putVector(std::vector<std::uint32_t>{});
    list.putVector(std::vector<double>{0.0});
    for (int k = 0; k < 3; ++k) list.putVector(std::vector<double>{});
    list.put<std::uint64_t>(1);
    bytes.insert(bytes.end(), list.bytes().begin(), list.bytes().end());
    const std::size_t recordAt = bytesOf(good.state).size();
    bytes.insert(bytes.end(), payload.begin() + static_cast<std::ptrdiff_t>(recordAt), payload.end());
    writeBytes(path, test::sealedPileFile(key, bytes));
    std::string why;
    EXPECT_FALSE(cache.read(c, &why));
    EXPECT_NE(why.find("neighbour pair"), std::string::npos) << why;
  }
  // A file larger than a pile of this config can be is not even read.
  writeBytes(path, std::vector<std::uint8_t>(3u << 20, 0));
  std::string why;
  EXPECT_FALSE(cache.read(c, &why));
  EXPECT_NE(why.find("larger"), std::string::npos) << why;
}

// Random damage under a valid checksum (the envelope cannot see it): every mutant is refused
// with a reason, or loads as a state that the simulation steps without leaving its arrays.
TEST(PileCache, MutantsUnderAValidChecksumAreRefusedOrSafe) {
  const JobConfig c = tinyFed();
  test::TempDir dir;
  const PileCache cache(dir.path.string());
  cache.load(c);
  const std::string path = cache.pathFor(c);
  const std::vector<std::uint8_t> original = readBytes(path);
  const std::vector<std::uint8_t> payload(original.begin() + 28, original.end());
  Rng rng(2024);
  int refused = 0, loaded = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> mutant = payload;
    const int flips = 1 + static_cast<int>(rng.uniform() * 4);
    for (int k = 0; k < flips; ++k)
      mutant[static_cast<std::size_t>(rng.uniform() * static_cast<double>(mutant.size()))] ^=
          static_cast<std::uint8_t>(1u << static_cast<int>(rng.uniform() * 8));
    writeBytes(path, test::sealedPileFile(pileFingerprint(c), mutant));
    std::string why;
    const std::optional<PileLoad> pile = cache.read(c, &why);
    if (!pile) {
      EXPECT_FALSE(why.empty());
      ++refused;
      continue;
    }
    ++loaded;  // e.g. a flipped low bit of a position: a pile all the same
    Simulation sim(c, pile->state);
    sim.run(20);
  }
  EXPECT_EQ(refused + loaded, 300);
  EXPECT_GT(refused, 0);
}

// Cache files written before issue 16 (magic "PILE", the key, particles, neighbours; no
// length, checksum or record) still load for "lattice", and never stand for a fed pile.
TEST(PileCache, AnOldFormatFileStillLoadsForLattice) {
  const JobConfig c = parse(R"({"scene": {"table_width": 10, "pile": {"settle_time": 10}}, "run": {"seed": 2}})");
  const SimulationState pile = buildInitialPile(c);
  test::TempDir dir;
  const PileCache cache(dir.path.string());
  auto writeOld = [&](const JobConfig& config) {
    ByteWriter w;
    w.put<std::uint32_t>(0x454c4950);
    w.put(pileFingerprint(config));
    pile.particles.serialize(w);
    pile.neighbours.serialize(w);
    writeBytes(cache.pathFor(config), w.bytes());
  };
  writeOld(c);
  const PileLoad old = cache.load(c);
  EXPECT_FALSE(old.built);
  EXPECT_FALSE(old.record);
  EXPECT_EQ(bytesOf(old.state), bytesOf(pile));

  JobConfig fed = c;
  fed.scene.pile.preparation = PilePreparation::Fed;
  fed.scene.pile.drift_window = 10;
  fed.scene.pile.feed_max_time = 30;
  writeOld(fed);
  std::string why;
  EXPECT_FALSE(cache.read(fed, &why));
  EXPECT_NE(why.find("format-1"), std::string::npos) << why;
}

// ---- The job: results.json, the cost model.

TEST(PilePreparationJob, ResultsCarryTheRecordAlsoFromTheCacheAndWhenResumed) {
  const JobConfig c = tinyFed();
  test::TempDir dir;
  JobHooks hooks;
  hooks.pile_cache = dir.path.string();
  const JobRun first = runJob(c, hooks);
  ASSERT_EQ(first.outcome, JobRun::Outcome::Finished) << first.failure;
  const json a = jobResults(first);
  EXPECT_EQ(a["pile"]["built"], true);
  const json& prep = a["pile_preparation"];
  EXPECT_EQ(prep["preparation"], "fed");
  EXPECT_EQ(prep["seed"], c.run.seed);
  EXPECT_EQ(prep["seed_from"], "run.seed");
  ASSERT_TRUE(prep["windows"].is_array());
  ASSERT_FALSE(prep["windows"].empty());
  EXPECT_EQ(prep["converged_at"], prep["windows"].back()["end_time"]);
  // (The tiny scene's settle of 5 leaves some grains in flight: they are not in the count.)
  EXPECT_LE(prep["prepared"]["count"].get<double>(), static_cast<double>(first.timings.pile_particles));
  EXPECT_GT(prep["prepared"]["count"].get<double>(), prep["lattice"]["count"].get<double>());
  EXPECT_GT(prep["fed"].get<std::uint64_t>(), 0u);

  const JobRun second = runJob(c, hooks);
  const json b = jobResults(second);
  EXPECT_EQ(b["pile"]["built"], false);
  EXPECT_EQ(b["pile_preparation"], prep);
  EXPECT_EQ(b["state_hash"], a["state_hash"]);

  // Resumed from a checkpoint: the record is read from the cache; gone from it, null and why.
  Simulation half(c, PileCache(dir.path.string()).get(c));
  half.run(100);
  const JobRun resumed = resumeJob(c, std::move(half), hooks);
  EXPECT_EQ(jobResults(resumed)["pile_preparation"], prep);
  Simulation again(c, PileCache(dir.path.string()).get(c));
  again.run(100);
  JobHooks noCache;
  const json lost = jobResults(resumeJob(c, std::move(again), noCache))["pile_preparation"];
  EXPECT_TRUE(lost["record"].is_null());
  EXPECT_NE(lost["note"].get<std::string>().find("resumed"), std::string::npos);

  // A lattice job says so, with its seed.
  JobConfig lattice = c;
  lattice.scene.pile.preparation = PilePreparation::Lattice;
  lattice.scene.pile.seed = 11;
  const json l = jobResults(runJob(lattice, JobHooks{}))["pile_preparation"];
  EXPECT_EQ(l, (json{{"preparation", "lattice"}, {"seed", 11}, {"seed_from", "scene.pile.seed"}}));
}

TEST(PilePreparationJob, TheCostModelCountsThePreparationAtItsLongest) {
  // T = 80, as the large-T runs the preparation is for: the preparation is the larger part.
  const JobConfig lattice =
      parse(R"({"scene": {"table_width": 80, "feed": {"interval": 80}}, "run": {"duration": 10000}})");
  JobConfig fed = lattice;
  fed.scene.pile.preparation = PilePreparation::Fed;
  const CostEstimate l = estimateCost(lattice), f = estimateCost(fed);
  EXPECT_EQ(l.preparation_steps, 0);
  EXPECT_EQ(l.preparation_fed, 0);
  EXPECT_DOUBLE_EQ(l.pile_particle_steps, l.settle_steps * (l.pile_particles + l.table_particles));
  // (feed_max_time + settle_time) / dt more steps at the pile's size.
  EXPECT_DOUBLE_EQ(f.preparation_steps, (20000 + 150) / 1e-3);
  EXPECT_DOUBLE_EQ(f.steps, l.steps + f.preparation_steps);
  EXPECT_DOUBLE_EQ(f.particle_steps - l.particle_steps, f.preparation_steps * (f.pile_particles + f.table_particles));
  EXPECT_EQ(f.preparation_fed, 10000);
  EXPECT_GE(f.peak_particles, l.peak_particles);
  // A preparation too long for the cap is refused at its field.
  ResourceCaps caps;
  caps.max_particle_steps = l.particle_steps * 1.01;
  EXPECT_TRUE(checkCaps(lattice, caps).empty());
  const std::vector<FieldError> errors = checkCaps(fed, caps);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "scene.pile.feed_max_time");
  EXPECT_NE(errors[0].value.find("fed pile preparation"), std::string::npos) << errors[0].value;
}

}  // namespace
}  // namespace sandpile
