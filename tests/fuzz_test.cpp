// A seeded mutation fuzzer for the four parsers of untrusted input (tests/fuzz_targets.h):
// the job spec, the sweep request, the checkpoint loader and the pile cache's loader. Seeds are
// the valid examples (api/examples/*.json, and the full default specs), real checkpoints of tiny
// 2D and 3D scenes and real cache files of a tiny lattice and a tiny fed pile; each input is a seed with 1 to 4 mutations: bit flips, interesting bytes,
// truncations, deletions, duplications, splices from another seed, deep nesting, and huge,
// tiny and non-finite numbers (in the text, or at a random leaf of the parsed seed). The run is
// deterministic in SANDPILE_FUZZ_SEED (default 1); SANDPILE_FUZZ_INPUTS inputs per target
// (default 400: a few seconds, the default suite's subset). scripts/fuzz.sh runs 1e5 per
// target in the sanitizer build. A crash is ASan's or UBSan's report; any exception other than
// a target's refusal fails the test with the input that threw (written to
// $SANDPILE_FUZZ_OUT, default the working directory).
#include "fuzz_targets.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"
#include "test_support.h"

namespace sandpile::fuzz {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Bytes = std::vector<std::uint8_t>;

std::uint64_t envNumber(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  return text && *text ? std::strtoull(text, nullptr, 10) : fallback;
}

// splitmix64: small, fast and the same everywhere.
class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
  template <class T>
  const T& pick(const std::vector<T>& v) { return v[below(v.size())]; }

 private:
  std::uint64_t state_;
};

const std::vector<std::string> kNumbers = {
    "1e308", "-1e308", "1e400", "-1e400", "1e-400", "9.2e18", "18446744073709551615",
    "18446744073709551616", "-9223372036854775809", "2147483648", "-2147483649", "0", "-0",
    "-1", "1e-320", "4.9e-324", "NaN", "Infinity", "-Infinity", "1.7976931348623157e308",
    "123456789012345678901234567890", "0.000000000000000000001", "2000", "3", "1e7", "1e-6"};
const std::vector<std::string> kTokens = {"{", "}", "[", "]", "\"", ":", ",", "null", "true",
                                          "\\u0000", "\\ud800", "\xff", "\xc3", "e", "-", "."};
const std::vector<std::uint64_t> kWords = {0,          1,          2,          3,
                                           0xffffffffULL, 0x100000000ULL, 1ULL << 62,
                                           ~0ULL,     ~0ULL >> 1, 0x7ff0000000000000ULL /* inf */,
                                           0x7ff8000000000000ULL /* NaN */, 1000000};

// A random leaf of a JSON document (an object member or array element that is not itself
// a container), or nullptr.
json* randomLeaf(json& doc, Random& rng) {
  json* at = &doc;
  for (int depth = 0; depth < 8; ++depth) {
    if (!(at->is_object() || at->is_array()) || at->empty()) return depth == 0 ? nullptr : at;
    auto it = at->begin();
    std::advance(it, static_cast<long>(rng.below(at->size())));
    at = &*it;
  }
  return at;
}

// One mutation of JSON text.
void mutateText(std::string& s, const std::vector<std::string>& seeds, Random& rng) {
  const std::size_t at = rng.below(s.size() + 1);
  switch (rng.below(10)) {
    case 0:  // flip a bit
      if (!s.empty()) s[rng.below(s.size())] ^= static_cast<char>(1u << rng.below(8));
      break;
    case 1:  // a structural or odd token
      s.insert(at, rng.pick(kTokens));
      break;
    case 2:  // truncate
      s.resize(at);
      break;
    case 3: {  // delete a range
      const std::size_t n = std::min(s.size() - std::min(at, s.size()), rng.below(16) + 1);
      s.erase(std::min(at, s.size()), n);
      break;
    }
    case 4: {  // duplicate a range
      if (s.empty()) break;
      const std::size_t from = rng.below(s.size()), n = rng.below(std::min<std::size_t>(64, s.size() - from)) + 1;
      s.insert(at, s.substr(from, n));
      break;
    }
    case 5: {  // splice a piece of another seed
      const std::string& other = rng.pick(seeds);
      if (other.empty()) break;
      const std::size_t from = rng.below(other.size()), n = rng.below(other.size() - from) + 1;
      s.insert(at, other.substr(from, n));
      break;
    }
    case 6: {  // deep nesting, closed or not
      const std::size_t depth = std::size_t{1} << rng.below(17);  // up to 65536
      const bool object = rng.below(2) == 0;
      std::string open, close;
      for (std::size_t k = 0; k < depth; ++k) open += object ? "{\"a\":" : "[";
      if (rng.below(2) == 0)
        for (std::size_t k = 0; k < depth; ++k) close += object ? "}" : "]";
      s.insert(at, open + "1" + close);
      break;
    }
    case 7: {  // replace the number at or after `at` by an extreme one
      const std::size_t start = s.find_first_of("-0123456789", at);
      if (start == std::string::npos) break;
      const std::size_t end = s.find_first_not_of("-+.eE0123456789", start);
      s.replace(start, (end == std::string::npos ? s.size() : end) - start, rng.pick(kNumbers));
      break;
    }
    default: {  // structure-aware: an extreme or odd value at a random leaf of the document
      // Only shallow documents (the fuzzer's own json would recurse through a deep one).
      struct TooDeep {};
      json doc;
      try {
        doc = json::parse(s, [](int depth, json::parse_event_t, json&) {
          if (depth > 64) throw TooDeep{};
          return true;
        });
      } catch (...) {
        break;
      }
      json* leaf = randomLeaf(doc, rng);
      if (!leaf) break;
      switch (rng.below(5)) {
        case 0: *leaf = json::parse(rng.pick(kNumbers), nullptr, false); break;  // NaN/inf: discarded
        case 1: *leaf = static_cast<double>(rng.next()) * (rng.below(2) ? 1e-300 : 1e300); break;
        case 2: *leaf = rng.next(); break;
        case 3: *leaf = json::array({*leaf, *leaf}); break;
        default: *leaf = json::object({{"x", *leaf}}); break;
      }
      s = doc.dump();
      break;
    }
  }
}

void mutateBytes(Bytes& b, const std::vector<Bytes>& seeds, Random& rng) {
  const std::size_t at = rng.below(b.size() + 1);
  switch (rng.below(6)) {
    case 0:
      if (!b.empty()) b[rng.below(b.size())] ^= static_cast<std::uint8_t>(1u << rng.below(8));
      break;
    case 1:
      b.resize(at);
      break;
    case 2: {  // an interesting 64-bit word (a count, a size, inf, NaN) over 8 bytes
      if (b.size() < 8) break;
      const std::uint64_t w = rng.pick(kWords);
      std::memcpy(b.data() + rng.below(b.size() - 7), &w, 8);
      break;
    }
    case 3: {  // a small count: a 64-bit length word made smaller or larger by a bit
      if (b.size() < 8) break;
      const std::size_t p = rng.below(b.size() - 7) & ~std::size_t{7};
      std::uint64_t w;
      std::memcpy(&w, b.data() + p, 8);
      w += rng.below(2) ? 1 : static_cast<std::uint64_t>(-1);
      std::memcpy(b.data() + p, &w, 8);
      break;
    }
    case 4: {  // splice a piece of another seed
      const Bytes& other = rng.pick(seeds);
      if (other.empty()) break;
      const std::size_t from = rng.below(other.size()), n = rng.below(std::min<std::size_t>(256, other.size() - from)) + 1;
      b.insert(b.begin() + static_cast<long>(at), other.begin() + static_cast<long>(from),
               other.begin() + static_cast<long>(from + n));
      break;
    }
    default: {  // delete a range
      const std::size_t n = std::min(b.size() - std::min(at, b.size()), rng.below(64) + 1);
      b.erase(b.begin() + static_cast<long>(std::min(at, b.size())),
              b.begin() + static_cast<long>(std::min(at, b.size()) + n));
      break;
    }
  }
}

std::string readText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> exampleFiles(bool sweeps) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(SANDPILE_SOURCE_DIR) / "api" / "examples"))
    if (entry.path().extension() == ".json" && (entry.path().filename().string().rfind("sweep-", 0) == 0) == sweeps)
      files.push_back(entry.path());
  std::sort(files.begin(), files.end());  // the directory's order is the filesystem's
  std::vector<std::string> texts;
  for (const fs::path& f : files) texts.push_back(readText(f));
  return texts;
}

// Writes the input that broke a target, so that it can be replayed.
std::string keep(const std::string& target, std::uint64_t index, const std::string& bytes) {
  const char* dir = std::getenv("SANDPILE_FUZZ_OUT");
  const fs::path path = fs::path(dir && *dir ? dir : ".") / ("fuzz-" + target + "-" + std::to_string(index) + ".bin");
  std::ofstream(path, std::ios::binary) << bytes;
  return path.string();
}

struct Tally {
  std::uint64_t inputs = 0, accepted = 0;
};

// Runs `inputs` mutated seeds through target; every exception is a failure.
template <class Target>
Tally fuzzText(const std::string& name, const std::vector<std::string>& seeds, std::uint64_t inputs,
               std::uint64_t seed, Target&& target) {
  Random rng(seed ^ std::hash<std::string>{}(name));
  Tally tally;
  for (std::uint64_t i = 0; i < inputs; ++i) {
    std::string input = rng.pick(seeds);
    for (std::size_t m = rng.below(4) + 1; m > 0; --m) mutateText(input, seeds, rng);
    try {
      tally.accepted += target(input);
    } catch (const std::exception& e) {
      ADD_FAILURE() << name << " input " << i << " threw " << e.what() << "; kept in " << keep(name, i, input);
      return tally;
    }
    ++tally.inputs;
  }
  return tally;
}

// Runs one byte input through `target` and counts it; false (a test failure, the input kept)
// when the target threw.
template <class Target>
bool countInput(const std::string& name, std::uint64_t index, const Bytes& input, Tally& t, Target&& target) {
  try {
    t.accepted += target();
  } catch (const std::exception& e) {
    ADD_FAILURE() << name << " input " << index << " threw " << e.what() << "; kept in "
                  << keep(name, index, std::string(input.begin(), input.end()));
    return false;
  }
  ++t.inputs;
  return true;
}

void report(const std::string& name, const Tally& t) {
  std::cout << "fuzz " << name << ": " << t.inputs << " inputs, " << t.accepted << " accepted, 0 crashes\n";
}

std::vector<std::string> jobSeeds() {
  std::vector<std::string> seeds = exampleFiles(false);
  seeds.push_back(canonicalJson(JobConfig{}));
  seeds.push_back(canonicalJson(paperDefaults(3)));
  JobConfig walls;
  walls.scene.walls = {Wall{0, -1, 0, 1}, Wall{-8, 0, 1, 0}};
  walls.scene.feed.position = FeedPosition::Excluded;
  walls.scene.feed.exclusion = 2;
  seeds.push_back(canonicalJson(walls));
  seeds.push_back("{}");
  return seeds;
}

TEST(Fuzz, JobSpecParserSeedsAreValidAndMutantsNeverCrash) {
  const std::vector<std::string> seeds = jobSeeds();
  for (const std::string& s : seeds) ASSERT_TRUE(jobSpecTarget(s)) << s;
  const Tally t = fuzzText("jobspec", seeds, envNumber("SANDPILE_FUZZ_INPUTS", 400),
                           envNumber("SANDPILE_FUZZ_SEED", 1), jobSpecTarget);
  report("jobspec", t);
  // Some mutants stay valid: the fuzzer reaches the code past the parser.
  if (t.inputs >= 400) {
    EXPECT_GT(t.accepted, 0u);
  }
}

TEST(Fuzz, SweepParserSeedsAreValidAndMutantsNeverCrash) {
  std::vector<std::string> seeds = exampleFiles(true);
  seeds.push_back(R"({"grid": [{"field": "scene.feed.interval", "values": [1, 5]}], "replicas": 2})");
  seeds.push_back(R"({"base": {"scene": {"dimension": 3, "table_width": 10}, "run": {"duration": 5}},
                      "grid": [{"field": "scene.table_width", "values": [8, 12]},
                               {"field": "run.dt", "values": [0.001, 0.0005]}], "executor": "external"})");
  seeds.push_back(R"({"base": {"run": {"duration": 5}}, "grid": [{"field": "scene.walls",
                      "values": [[], [{"px": 0, "py": -1, "nx": 0, "ny": 1}]]}]})");
  for (const std::string& s : seeds) ASSERT_TRUE(sweepTarget(s)) << s;
  // The sweep of the examples expands 70 children: fewer inputs than the job spec's.
  const Tally t = fuzzText("sweep", seeds, envNumber("SANDPILE_FUZZ_INPUTS", 400),
                           envNumber("SANDPILE_FUZZ_SEED", 1), sweepTarget);
  report("sweep", t);
  if (t.inputs >= 400) {
    EXPECT_GT(t.accepted, 0u);
  }
}

// Real checkpoints of a tiny 2D and a tiny 3D job, part way through their runs.
struct CheckpointSeed {
  JobConfig config;
  Bytes bytes;
  Series series;  // sampled up to the checkpoint (the checkpoint holds only its row count)
};

CheckpointSeed checkpointOf(const std::string& spec) {
  const SpecResult r = parseJobSpec(spec);
  EXPECT_TRUE(r.ok()) << spec;
  Simulation sim(r.config, buildInitialPile(r.config));
  sim.run(sim.totalSteps() / 2);
  return {r.config, sim.checkpoint(), sim.series()};
}

TEST(Fuzz, CheckpointLoaderSeedsLoadAndMutantsNeverCrash) {
  const std::vector<CheckpointSeed> seeds = {
      checkpointOf(R"({"scene": {"table_width": 6, "pile": {"settle_time": 0.5}, "feed": {"interval": 0.2},
                       "walls": [{"px": -3.5, "py": 0, "nx": 1, "ny": 0}]},
                       "run": {"duration": 1, "sample_interval": 0.05}})"),
      checkpointOf(R"({"scene": {"dimension": 3, "table_width": 5, "pile": {"settle_time": 0.5},
                       "feed": {"interval": 0.2}, "effects": {"freezing": true}},
                       "run": {"duration": 1, "sample_interval": 0.05}})"),
      // Sleeping, with sleepers, set-aside contacts and rest counts in its section.
      checkpointOf(R"({"scene": {"table_width": 6, "pile": {"settle_time": 0.5}, "feed": {"interval": 0.3},
                       "effects": {"sleeping": true}, "sleeping": {"speed": 0.5, "rest_time": 0.1}},
                       "run": {"duration": 1, "sample_interval": 0.05}})")};
  std::vector<Bytes> all;
  for (const CheckpointSeed& s : seeds) {
    ASSERT_TRUE(checkpointTarget(s.config, s.bytes, s.series));
    all.push_back(s.bytes);
  }
  Random rng(envNumber("SANDPILE_FUZZ_SEED", 1) ^ 0xc4ec4b017ULL);
  const std::uint64_t inputs = envNumber("SANDPILE_FUZZ_INPUTS", 400);
  Tally t;
  for (std::uint64_t i = 0; i < inputs; ++i) {
    const CheckpointSeed& s = seeds[rng.below(seeds.size())];
    Bytes input = s.bytes;
    for (std::size_t m = rng.below(4) + 1; m > 0; --m) mutateBytes(input, all, rng);
    if (!countInput("checkpoint", i, input, t, [&] { return checkpointTarget(s.config, input, s.series); })) break;
  }
  report("checkpoint", t);
}

// Real cache files of a tiny lattice pile and a tiny fed pile (with its preparation record).
// Half the inputs mutate the whole file (the envelope: magic, key, length, checksum), half
// mutate the payload and seal it again with a correct length and checksum, so that the
// mutants reach the particles', neighbour list's and record's parsers behind the envelope.
TEST(Fuzz, PileCacheLoaderSeedsLoadAndMutantsNeverCrash) {
  const auto config = [](const std::string& text) {
    const SpecResult r = parseJobSpec(text);
    EXPECT_TRUE(r.ok()) << text;
    return r.config;
  };
  const std::vector<JobConfig> configs = {
      config(R"({"scene": {"table_width": 6, "pile": {"settle_time": 0.5}}, "run": {"duration": 1}})"),
      config(R"({"scene": {"table_width": 8, "feed": {"height": 5, "interval": 0.5},
                 "pile": {"preparation": "fed", "settle_time": 5, "feed_interval": 1, "drift_window": 20,
                          "drift_windows": 1, "count_tolerance": 0.5, "slope_tolerance": 1, "feed_max_time": 400}},
                 "run": {"duration": 3, "seed": 5}})")};
  const test::TempDir temp;  // cleared first, removed at the end
  const fs::path dir = temp.path;
  std::vector<Bytes> files, payloads;
  for (const JobConfig& c : configs) {
    const PileCache cache(dir.string());
    (void)cache.load(c);  // builds and writes it
    std::ifstream in(cache.pathFor(c), std::ios::binary);
    files.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    ASSERT_GT(files.back().size(), 28u);
    payloads.emplace_back(files.back().begin() + 28, files.back().end());
    ASSERT_TRUE(pileCacheTarget(c, dir.string(), files.back()));
  }
  Random rng(envNumber("SANDPILE_FUZZ_SEED", 1) ^ 0x9113cac4eULL);
  const std::uint64_t inputs = envNumber("SANDPILE_FUZZ_INPUTS", 400);
  Tally t;
  for (std::uint64_t i = 0; i < inputs; ++i) {
    const std::size_t k = rng.below(configs.size());
    Bytes input;
    if (rng.below(2)) {
      input = files[k];
      for (std::size_t m = rng.below(4) + 1; m > 0; --m) mutateBytes(input, files, rng);
    } else {
      Bytes payload = payloads[k];
      for (std::size_t m = rng.below(4) + 1; m > 0; --m) mutateBytes(payload, payloads, rng);
      input = test::sealedPileFile(pileFingerprint(configs[k]), payload);
    }
    if (!countInput("pile-cache", i, input, t, [&] { return pileCacheTarget(configs[k], dir.string(), input); })) break;
  }
  report("pile cache", t);
}

}  // namespace
}  // namespace sandpile::fuzz
