// The JSON job spec: examples, defaults, exact canonical round trip, every kind of bad input,
// and the schema (api/job-spec.schema.json) checked against the code so that they cannot drift.
#include "jobspec.h"
#include "sandpile/calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>

namespace sandpile {
namespace {

using json = nlohmann::json;

std::string readFile(const std::string& relativePath) {
  const std::string path = std::string(SANDPILE_SOURCE_DIR) + "/" + relativePath;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string describe(const std::vector<FieldError>& errors) {
  std::string text;
  for (const FieldError& e : errors) {
    text += e.path + " = " + e.value + " (allowed " + e.allowed + ")\n";
  }
  return text;
}

const FieldError* findError(const SpecResult& result, const std::string& path) {
  for (const FieldError& e : result.errors) {
    if (e.path == path) return &e;
  }
  return nullptr;
}

// A spec refused with an error at `path` whose allowed text contains `allowed`.
struct Case {
  const char* spec;
  const char* path;
  const char* allowed;  // a part of the allowed text
};
void expectRefusals(const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    const SpecResult r = parseJobSpec(c.spec);
    const FieldError* e = findError(r, c.path);
    ASSERT_NE(e, nullptr) << describe(r.errors);
    EXPECT_NE(e->allowed.find(c.allowed), std::string::npos) << e->allowed;
  }
}

// Field-by-field equality with bit-exact doubles (so -0.0 != 0.0 and NaN == NaN would show).
bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectIdentical(const JobConfig& a, const JobConfig& b) {
  // The canonical text covers every field; compare it and a few doubles bit by bit.
  EXPECT_EQ(canonicalJson(a), canonicalJson(b));
  EXPECT_TRUE(sameBits(a.scene.table_width, b.scene.table_width));
  EXPECT_TRUE(sameBits(a.scene.contact.k_n, b.scene.contact.k_n));
  EXPECT_TRUE(sameBits(a.run.dt, b.run.dt));
  EXPECT_TRUE(sameBits(a.run.sample_interval, b.run.sample_interval));
  EXPECT_EQ(a.run.seed, b.run.seed);
  ASSERT_EQ(a.scene.walls.size(), b.scene.walls.size());
  for (std::size_t i = 0; i < a.scene.walls.size(); ++i) {
    EXPECT_TRUE(sameBits(a.scene.walls[i].px, b.scene.walls[i].px));
    EXPECT_TRUE(sameBits(a.scene.walls[i].nx, b.scene.walls[i].nx));
  }
}

// ---- Examples and defaults.

TEST(JobSpec, QuickExampleParses) {
  const SpecResult r = parseJobSpec(readFile("api/examples/quick-2d.json"));
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  EXPECT_EQ(r.config.scene.table_width, 20.0);
  EXPECT_EQ(r.config.scene.feed.interval, 5.0);
  EXPECT_EQ(r.config.scene.feed.height, 20.0);
  EXPECT_EQ(r.config.run.dt, 1e-3);
  EXPECT_EQ(r.config.run.duration, 2000.0);
  EXPECT_EQ(r.config.run.transient, 500.0);
  EXPECT_EQ(r.config.run.sample_interval, 0.1);
  EXPECT_EQ(r.config.run.seed, 1u);
  // Four segments of 500; the fit range lies inside [1 / 500, Nyquist 5].
  EXPECT_EQ(r.config.analysis.spectrum.segment_length, 500.0);
  EXPECT_EQ(r.config.analysis.fit.f_lo, 0.004);
  EXPECT_EQ(r.config.analysis.fit.f_hi, 0.1);
  // Everything else is the default.
  JobConfig expected;
  expected.run.duration = 2000.0;
  expected.run.transient = 500.0;
  expected.analysis.spectrum.segment_length = 500.0;
  expected.analysis.fit.f_lo = 0.004;
  expected.analysis.fit.f_hi = 0.1;
  EXPECT_EQ(canonicalJson(r.config), canonicalJson(expected));
}

// The mode-memory experiment's example (paper §4.3, Tables SM1 and SM2, docs/analysis.md
// "Mode memory"): the paper's scene with scene.feed.pauses.
TEST(JobSpec, ModeMemoryExampleParses) {
  const SpecResult r = parseJobSpec(readFile("api/examples/mode-memory-w80-T2.json"));
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  const FeedPauses& q = r.config.scene.feed.pauses;
  EXPECT_TRUE(q.enabled);
  EXPECT_EQ(q.cycles, 400u);
  EXPECT_EQ(q.k_star, 1e-6);
  EXPECT_EQ(r.config.analysis.avalanche.gamma, 0.8);
  EXPECT_EQ(r.config.scene.table_width, 80.0);
}

TEST(JobSpec, PaperExampleParses) {
  const SpecResult r = parseJobSpec(readFile("api/examples/paper-2d-w80-T2.json"));
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  JobConfig expected;
  expected.scene.table_width = 80.0;
  expected.scene.feed.interval = 2.0;
  expected.scene.feed.height = 20.0;
  expected.run.dt = 1e-3;
  expected.run.duration = 1e4;
  expected.run.transient = 1000.0;
  expected.run.sample_interval = 0.1;
  expected.run.seed = 1;
  expectIdentical(r.config, expected);
  EXPECT_EQ(r.config.scene.feed.position, FeedPosition::Centre);
  EXPECT_EQ(r.config.run.integrator, IntegratorKind::AdamsBashforth2);
  // The paper's analysis: one segment of 1e4, fit in 5e-4 .. 1e-2.
  EXPECT_TRUE(r.config.analysis.enabled);
  EXPECT_EQ(r.config.analysis.spectrum.segment_length, 1e4);
  EXPECT_EQ(r.config.analysis.fit.f_lo, 5e-4);
  EXPECT_EQ(r.config.analysis.fit.f_hi, 1e-2);
}

TEST(JobSpec, EmptySpecIsTheDefaults) {
  const SpecResult r = parseJobSpec("{}");
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  expectIdentical(r.config, JobConfig{});
  const SpecResult sections =
      parseJobSpec(R"({"scene": {"contact": {}}, "run": {}, "observables": {},
                       "analysis": {"spectrum": {}, "fit": {}, "avalanche": {}}})");
  ASSERT_TRUE(sections.ok()) << describe(sections.errors);
  expectIdentical(sections.config, JobConfig{});
  const SpecResult canonical = parseJobSpec(canonicalJson(JobConfig{}));
  ASSERT_TRUE(canonical.ok()) << describe(canonical.errors);
  expectIdentical(canonical.config, JobConfig{});
}

TEST(JobSpec, ParsedDocumentsAreReadTheSameWay) {
  const SpecResult r = jobSpecFromJson(json{{"run", {{"dt", 0.002}, {"seed", 7u}}}});
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  EXPECT_EQ(r.config.run.dt, 0.002);
  EXPECT_EQ(r.config.run.seed, 7u);
  const SpecResult bad = jobSpecFromJson(json{{"run", {{"dt", -1.0}, {"step", 1}}}});
  EXPECT_NE(findError(bad, "run.dt"), nullptr) << describe(bad.errors);
  EXPECT_NE(findError(bad, "run.step"), nullptr) << describe(bad.errors);
}

TEST(JobSpec, DefaultsAreValid) {
  EXPECT_TRUE(validate(JobConfig{}).empty()) << describe(validate(JobConfig{}));
}

TEST(JobSpec, EnumNames) {
  const SpecResult r = parseJobSpec(R"({"scene": {"effects": {"friction": "none"},
      "feed": {"position": "uniform"}}, "run": {"integrator": "velocity_verlet"}})");
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  EXPECT_EQ(r.config.scene.contact.tangential, TangentialLaw::None);  // the old field, mapped
  EXPECT_EQ(r.config.scene.feed.position, FeedPosition::Uniform);
  EXPECT_EQ(r.config.run.integrator, IntegratorKind::VelocityVerlet);
  EXPECT_STREQ(toString(IntegratorKind::SymplecticEuler), "symplectic_euler");
  EXPECT_STREQ(toString(FrictionLaw::ClippedSpring), "clipped_spring");
  EXPECT_STREQ(toString(FeedPosition::Excluded), "excluded");
}

// run.accuracy: a preset fills in run.integrator and run.dt where the spec leaves them out;
// explicit values override it, with a warning in the results; without run.accuracy a spec is
// "paper" when it runs the paper's integrator and dt, else "custom".
TEST(JobSpec, AccuracyPresets) {
  auto warnsOverride = [](const JobConfig& c) {
    for (const std::string& w : stabilityWarnings(c))
      if (w.find("override") != std::string::npos) return true;
    return false;
  };
  for (AccuracyPreset preset : {AccuracyPreset::Paper, AccuracyPreset::Fast, AccuracyPreset::Accurate}) {
    SCOPED_TRACE(toString(preset));
    const SpecResult r =
        parseJobSpec(std::string(R"({"run": {"accuracy": ")") + toString(preset) + "\"}}");
    ASSERT_TRUE(r.ok()) << describe(r.errors);  // every preset passes the dt guard
    EXPECT_EQ(r.config.run.accuracy, preset);
    EXPECT_EQ(r.config.run.integrator, presetChoice(preset).integrator);
    EXPECT_EQ(r.config.run.dt, presetChoice(preset).dt);
    EXPECT_FALSE(warnsOverride(r.config));
    expectIdentical(parseJobSpec(canonicalJson(r.config)).config, r.config);
  }
  // The paper preset is the defaults, so the golden runs are untouched.
  EXPECT_EQ(presetChoice(AccuracyPreset::Paper).integrator, RunConfig{}.integrator);
  EXPECT_EQ(presetChoice(AccuracyPreset::Paper).dt, RunConfig{}.dt);
  EXPECT_EQ(parseJobSpec("{}").config.run.accuracy, AccuracyPreset::Paper);
  EXPECT_EQ(parseJobSpec(readFile("api/examples/quick-2d.json")).config.run.accuracy,
            AccuracyPreset::Paper);

  // Explicit fields override the preset, each on its own; the results say so.
  const SpecResult over = parseJobSpec(R"({"run": {"accuracy": "accurate", "dt": 1e-4}})");
  ASSERT_TRUE(over.ok()) << describe(over.errors);
  EXPECT_EQ(over.config.run.accuracy, AccuracyPreset::Accurate);
  EXPECT_EQ(over.config.run.dt, 1e-4);
  EXPECT_EQ(over.config.run.integrator, presetChoice(AccuracyPreset::Accurate).integrator);
  EXPECT_TRUE(warnsOverride(over.config));
  expectIdentical(parseJobSpec(canonicalJson(over.config)).config, over.config);
  const SpecResult integrator =
      parseJobSpec(R"({"run": {"accuracy": "fast", "integrator": "ab2"}})");
  ASSERT_TRUE(integrator.ok()) << describe(integrator.errors);
  EXPECT_EQ(integrator.config.run.integrator, IntegratorKind::AdamsBashforth2);
  EXPECT_EQ(integrator.config.run.dt, presetChoice(AccuracyPreset::Fast).dt);
  EXPECT_TRUE(warnsOverride(integrator.config));

  // No preset named: dt and integrator as given; "custom" unless they are the paper's.
  const SpecResult custom = parseJobSpec(R"({"run": {"dt": 5e-4}})");
  ASSERT_TRUE(custom.ok());
  EXPECT_EQ(custom.config.run.accuracy, AccuracyPreset::Custom);
  EXPECT_FALSE(warnsOverride(custom.config));
  expectIdentical(parseJobSpec(canonicalJson(custom.config)).config, custom.config);
  const SpecResult named = parseJobSpec(R"({"run": {"accuracy": "custom"}})");
  ASSERT_TRUE(named.ok());
  EXPECT_EQ(named.config.run.accuracy, AccuracyPreset::Custom);
  EXPECT_EQ(named.config.run.dt, RunConfig{}.dt);
  EXPECT_EQ(parseJobSpec(R"({"run": {"dt": 0.001, "integrator": "ab2"}})").config.run.accuracy,
            AccuracyPreset::Paper);

  const SpecResult bad = parseJobSpec(R"({"run": {"accuracy": "best"}})");
  ASSERT_NE(findError(bad, "run.accuracy"), nullptr);
  EXPECT_NE(findError(bad, "run.accuracy")->allowed.find("\"accurate\""), std::string::npos);
}

// ---- Canonical form.

TEST(JobSpec, CanonicalRoundTripIsExact) {
  JobConfig c;
  c.scene.table_width = 40.1;
  c.scene.radius_min = 0.1 + 0.2;  // 0.30000000000000004
  c.scene.contact.k_n = 1e-300;
  c.scene.contact.eta_n = 0.1;
  c.scene.contact.k_t = 5e-324;  // smallest subnormal
  c.scene.contact.mu = std::nextafter(0.5, 1.0);
  c.scene.contact.tangential = TangentialLaw::None;
  c.scene.contact.normal = NormalLaw::Spring;
  c.scene.effects.rotation = false;
  c.scene.feed.position = FeedPosition::Excluded;
  c.scene.feed.exclusion = 1.0 / 3.0;
  c.scene.pile.slope = std::numeric_limits<double>::max();
  c.scene.walls = {Wall{-10.0, 0.0, 1.0, 0.0}, Wall{0.1, -0.0, std::sqrt(0.5), std::sqrt(0.5)}};
  c.scene.initial_pile = false;
  c.run.dt = 1e-5;
  c.run.duration = 123456.789;
  c.run.seed = std::numeric_limits<std::uint64_t>::max();
  c.run.integrator = IntegratorKind::SymplecticEuler;
  c.observables.n_lr = false;
  c.analysis.spectrum.segment_length = 1234.5;
  c.analysis.spectrum.detrend = Detrend::Linear;
  c.analysis.spectrum.window = Window::Hann;
  c.analysis.fit.f_lo = 1.0 / 1000.0;
  c.analysis.fit.f_hi = 0.1 + 0.2;
  c.analysis.fit.binning = FitBinning::LogBins;
  c.analysis.fit.bins_per_decade = 7;
  c.analysis.avalanche.k_a = 0.03;
  c.analysis.avalanche.k_eq = 0.0;
  c.analysis.avalanche.mode_window_T = 25.5;
  c.analysis.avalanche.gamma = 0.6;
  c.analysis.avalanche.merge_gap = 0.5;
  c.analysis.avalanche.hysteresis_factor = 0.5;
  c.analysis.avalanche.sides = LifetimeSides::EachSide;

  const std::string text = canonicalJson(c);
  const SpecResult r = parseJobSpec(text);
  // pile.slope is out of range on purpose: the round trip must hold for invalid configs too.
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "scene.pile.slope");
  expectIdentical(r.config, c);
  EXPECT_TRUE(sameBits(r.config.scene.radius_min, c.scene.radius_min));
  EXPECT_TRUE(sameBits(r.config.scene.contact.k_t, c.scene.contact.k_t));
  EXPECT_TRUE(sameBits(r.config.scene.contact.mu, c.scene.contact.mu));
  EXPECT_TRUE(sameBits(r.config.scene.walls[1].py, -0.0));
  EXPECT_EQ(r.config.run.seed, c.run.seed);
  EXPECT_EQ(canonicalJson(r.config), text);  // a fixed point
  EXPECT_TRUE(sameBits(r.config.analysis.fit.f_hi, c.analysis.fit.f_hi));
  EXPECT_EQ(r.config.analysis.fit.bins_per_decade, 7);
  EXPECT_EQ(r.config.analysis.avalanche.sides, LifetimeSides::EachSide);
}

TEST(JobSpec, CanonicalIsCompactSortedAndComplete) {
  const std::string text = canonicalJson(JobConfig{});
  EXPECT_EQ(text.find(' '), std::string::npos);
  EXPECT_EQ(text.find('\n'), std::string::npos);
  // sorted: analysis < observables < run < scene
  EXPECT_EQ(text.substr(0, 12), R"({"analysis":)");
  const json j = json::parse(text);
  EXPECT_EQ(j["run"]["seed"].type(), json::value_t::number_unsigned);
  EXPECT_EQ(j["run"]["integrator"], "ab2");
  EXPECT_EQ(j["scene"]["contact"]["k_n"], 1e4);
  EXPECT_TRUE(j["scene"]["walls"].is_array());
  EXPECT_TRUE(j["analysis"]["fit"]["bins_per_decade"].is_number_integer());
  EXPECT_EQ(j["analysis"]["fit"]["binning"], "none");
}

// ---- Bad input.

TEST(JobSpec, MalformedJsonGivesBytePosition) {
  const SpecResult r = parseJobSpec(R"({"run": {"dt": 0.001,, }})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "");
  EXPECT_NE(r.errors[0].value.find("byte 22"), std::string::npos) << r.errors[0].value;
  EXPECT_FALSE(parseJobSpec("").ok());
  EXPECT_FALSE(parseJobSpec("{} trailing").ok());
}

TEST(JobSpec, NumberOverflowIsAnError) {
  const SpecResult r = parseJobSpec(R"({"run": {"duration": 1e400}})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "");
}

TEST(JobSpec, TopLevelMustBeAnObject) {
  const SpecResult r = parseJobSpec("[1, 2]");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "");
  EXPECT_EQ(r.errors[0].allowed, "object");
}

TEST(JobSpec, WrongTypeNamesPathValueAndType) {
  const SpecResult r = parseJobSpec(R"({"run": {"dt": "fast"}})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "run.dt");
  EXPECT_EQ(r.errors[0].value, R"("fast")");
  EXPECT_EQ(r.errors[0].allowed, "number");

  const SpecResult b = parseJobSpec(R"({"scene": {"table": 1, "contact": [], "walls": {}}})");
  ASSERT_EQ(b.errors.size(), 3u) << describe(b.errors);
  EXPECT_EQ(findError(b, "scene.table")->allowed, "boolean");
  EXPECT_EQ(findError(b, "scene.contact")->allowed, "object");
  EXPECT_EQ(findError(b, "scene.walls")->allowed, "array");

  const SpecResult w = parseJobSpec(R"({"scene": {"walls": [{}, {"nx": "left"}]}})");
  ASSERT_NE(findError(w, "scene.walls[1].nx"), nullptr) << describe(w.errors);
  EXPECT_EQ(findError(w, "scene.walls[1].nx")->allowed, "number");
}

TEST(JobSpec, UnknownFieldListsAllowedKeys) {
  const SpecResult r = parseJobSpec(R"({"scene": {"contact": {"kn": 1e4}}})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "scene.contact.kn");
  EXPECT_EQ(r.errors[0].value, "10000.0");
  const std::string& allowed = r.errors[0].allowed;
  EXPECT_NE(allowed.find("unknown field"), std::string::npos) << allowed;
  for (const char* key : {"k_n", "eta_n", "k_t", "mu"}) {
    EXPECT_NE(allowed.find(key), std::string::npos) << key << " missing from " << allowed;
  }
  // "kn" is one edit from "k_n": named first.
  EXPECT_EQ(allowed.rfind("unknown field; did you mean \"k_n\"? allowed keys: ", 0), 0u) << allowed;
}

TEST(JobSpec, UnknownTopLevelKeysAreRejected) {
  // "analyses" and "name" are not defined.
  const SpecResult r = parseJobSpec(R"({"analyses": {}, "name": "x", "run": {}})");
  EXPECT_NE(findError(r, "analyses"), nullptr) << describe(r.errors);
  EXPECT_NE(findError(r, "name"), nullptr) << describe(r.errors);
  EXPECT_EQ(r.errors.size(), 2u) << describe(r.errors);
  const SpecResult analysis =
      parseJobSpec(R"({"analysis": {"spectra": {}, "fit": {"fmin": 1e-3}}})");
  EXPECT_NE(findError(analysis, "analysis.spectra"), nullptr) << describe(analysis.errors);
  EXPECT_NE(findError(analysis, "analysis.fit.fmin"), nullptr) << describe(analysis.errors);
  EXPECT_EQ(analysis.errors.size(), 2u) << describe(analysis.errors);
  const SpecResult wall = parseJobSpec(R"({"scene": {"walls": [{"nz": 1}]}})");
  EXPECT_NE(findError(wall, "scene.walls[0].nz"), nullptr) << describe(wall.errors);
}

TEST(JobSpec, DuplicateKeysAreRejected) {
  const SpecResult r = parseJobSpec(R"({"run": {"dt": 0.001, "dt": 0.002}})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "run.dt");
  const SpecResult w = parseJobSpec(R"({"scene": {"walls": [{}, {"px": 1, "px": 2}]}})");
  ASSERT_EQ(w.errors.size(), 1u) << describe(w.errors);
  EXPECT_EQ(w.errors[0].path, "scene.walls[1].px");
}

TEST(JobSpec, OutOfRangeValue) {
  const SpecResult r = parseJobSpec(R"({"scene": {"contact": {"k_n": -1}}})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "scene.contact.k_n");
  EXPECT_EQ(r.errors[0].value, "-1");
  EXPECT_EQ(r.errors[0].allowed, "(0, 1e+08]");

  const SpecResult dt = parseJobSpec(R"({"run": {"dt": 0.5}})");
  ASSERT_NE(findError(dt, "run.dt"), nullptr) << describe(dt.errors);
  EXPECT_EQ(findError(dt, "run.dt")->allowed, "[1e-06, 0.1]");
}

TEST(JobSpec, AllErrorsAreReported) {
  const SpecResult r = parseJobSpec(R"({
      "scene": {"table_width": 2, "radius_min": 0.5, "radius_max": 0.45,
                "contact": {"k_n": 0, "mu": -0.1, "bogus": 1}, "pile": {"slope": 0}},
      "run": {"dt": 0, "skin": "wide", "seed": -3, "sample_interval": 1000}})");
  const std::set<std::string> expected = {
      "scene.table_width", "scene.radius_min", "scene.contact.k_n", "scene.contact.mu",
      "scene.contact.bogus", "scene.pile.slope", "run.dt", "run.skin", "run.seed",
      "run.sample_interval"};
  std::set<std::string> got;
  for (const FieldError& e : r.errors) got.insert(e.path);
  EXPECT_EQ(got, expected) << describe(r.errors);
  EXPECT_EQ(r.errors.size(), expected.size()) << describe(r.errors);
}

TEST(JobSpec, CrossFieldBounds) {
  const FieldError* e = nullptr;
  const SpecResult radius = parseJobSpec(R"({"scene": {"radius_min": 0.5, "radius_max": 0.4}})");
  ASSERT_NE(e = findError(radius, "scene.radius_min"), nullptr) << describe(radius.errors);
  EXPECT_NE(e->allowed.find("scene.radius_max"), std::string::npos);

  const SpecResult lattice = parseJobSpec(R"({"scene": {"pile": {"lattice_spacing": 0.99}}})");
  ASSERT_NE(e = findError(lattice, "scene.pile.lattice_spacing"), nullptr);
  EXPECT_EQ(e->allowed.substr(0, 6), "[1, 2]");

  const SpecResult sample = parseJobSpec(R"({"run": {"duration": 10, "sample_interval": 20}})");
  ASSERT_NE(e = findError(sample, "run.sample_interval"), nullptr);
  EXPECT_EQ(e->allowed.substr(0, 12), "[0.001, 10] ");
  EXPECT_TRUE(parseJobSpec(R"({"run": {"duration": 0, "sample_interval": 20}})").ok());
  EXPECT_FALSE(parseJobSpec(R"({"run": {"sample_interval": 0.0001}})").ok());

  // w_e only constrained when used: default 10 is fine at w = 20 unless position is excluded.
  EXPECT_TRUE(parseJobSpec(R"({"scene": {"feed": {"position": "uniform"}}})").ok());
  const SpecResult excluded = parseJobSpec(R"({"scene": {"feed": {"position": "excluded"}}})");
  ASSERT_NE(e = findError(excluded, "scene.feed.exclusion"), nullptr);
  EXPECT_EQ(e->allowed.substr(0, 7), "[0, 10)");
  EXPECT_TRUE(
      parseJobSpec(R"({"scene": {"table_width": 80, "feed": {"position": "excluded"}}})").ok());
}

TEST(JobSpec, BadEnumString) {
  const SpecResult r =
      parseJobSpec(R"({"run": {"integrator": "rk4"}, "scene": {"effects": {"friction": 0}}})");
  ASSERT_EQ(r.errors.size(), 2u) << describe(r.errors);
  const FieldError* e = findError(r, "run.integrator");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->value, R"("rk4")");
  EXPECT_NE(e->allowed.find(R"("velocity_verlet")"), std::string::npos) << e->allowed;
  EXPECT_NE(findError(r, "scene.effects.friction"), nullptr);
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"feed": {"position": "center"}}})").ok());
}

TEST(JobSpec, SeedIsAnUnsigned64BitInteger) {
  for (const char* bad : {"-1", "1.0", "1.5", "1e3", "18446744073709551616", "\"1\"", "true"}) {
    const SpecResult r = parseJobSpec(std::string(R"({"run": {"seed": )") + bad + "}}");
    ASSERT_EQ(r.errors.size(), 1u) << bad << "\n" << describe(r.errors);
    EXPECT_EQ(r.errors[0].path, "run.seed") << bad;
  }
  const SpecResult max = parseJobSpec(R"({"run": {"seed": 18446744073709551615}})");
  ASSERT_TRUE(max.ok()) << describe(max.errors);
  EXPECT_EQ(max.config.run.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(parseJobSpec(R"({"run": {"seed": 0}})").config.run.seed, 0u);
}

// scene.pile (issue 16, "The pile's state at large T"): the preparation, its seed and the
// fields "fed" reads, with defaults, round trip and every error naming field, value and range.
TEST(JobSpecPile, PreparationSeedAndFedFields) {
  const JobConfig defaults;
  EXPECT_EQ(defaults.scene.pile.preparation, PilePreparation::Lattice);
  EXPECT_FALSE(defaults.scene.pile.seed.has_value());
  EXPECT_EQ(toJson(defaults)["scene"]["pile"]["seed"], nullptr);  // written as null when absent
  const SpecResult fed = parseJobSpec(
      R"({"scene": {"pile": {"preparation": "fed", "seed": 12, "feed_interval": 1.5, "drift_window": 200,
          "drift_windows": 3, "count_tolerance": 0.02, "slope_tolerance": 0.03, "feed_max_time": 5000}}})");
  ASSERT_TRUE(fed.ok()) << describe(fed.errors);
  const PileConfig& p = fed.config.scene.pile;
  EXPECT_EQ(p.preparation, PilePreparation::Fed);
  EXPECT_EQ(p.seed, std::optional<std::uint64_t>(12));
  EXPECT_EQ(pileSeed(fed.config), 12u);
  EXPECT_EQ(p.feed_interval, 1.5);
  EXPECT_EQ(p.drift_window, 200.0);
  EXPECT_EQ(p.drift_windows, 3u);
  EXPECT_EQ(p.count_tolerance, 0.02);
  EXPECT_EQ(p.slope_tolerance, 0.03);
  EXPECT_EQ(p.feed_max_time, 5000.0);
  expectIdentical(parseJobSpec(canonicalJson(fed.config)).config, fed.config);
  EXPECT_EQ(parseJobSpec(canonicalJson(fed.config)).config.scene.pile.seed, p.seed);
  // null is absent; the pile then comes from run.seed.
  const SpecResult null = parseJobSpec(R"({"scene": {"pile": {"seed": null}}, "run": {"seed": 4}})");
  ASSERT_TRUE(null.ok()) << describe(null.errors);
  EXPECT_FALSE(null.config.scene.pile.seed.has_value());
  EXPECT_EQ(pileSeed(null.config), 4u);
  EXPECT_TRUE(parseJobSpec(R"({"scene": {"pile": {"seed": 18446744073709551615}}})").ok());

  const std::vector<Case> cases = {
      {R"({"scene": {"pile": {"preparation": "grown"}}})", "scene.pile.preparation", "\"lattice\", \"fed\""},
      {R"({"scene": {"pile": {"seed": -1}}})", "scene.pile.seed", "or null"},
      {R"({"scene": {"pile": {"seed": 1.5}}})", "scene.pile.seed", "unsigned 64-bit"},
      {R"({"scene": {"pile": {"feed_interval": 0}}})", "scene.pile.feed_interval", "lower bound run.dt"},
      {R"({"scene": {"pile": {"drift_window": 5}}})", "scene.pile.drift_window", "[10, 1e+06]"},
      {R"({"scene": {"pile": {"drift_windows": 0}}})", "scene.pile.drift_windows", "[1, 100]"},
      {R"({"scene": {"pile": {"count_tolerance": 0}}})", "scene.pile.count_tolerance", "(0, 1]"},
      {R"({"scene": {"pile": {"slope_tolerance": 11}}})", "scene.pile.slope_tolerance", "(0, 10]"},
      {R"({"scene": {"pile": {"feed_max_time": 2e6}}})", "scene.pile.feed_max_time", "(0, 1e+06]"},
      // What "fed" needs of the rest of the spec.
      {R"({"scene": {"initial_pile": false, "pile": {"preparation": "fed"}}})", "scene.pile.preparation",
       "with scene.initial_pile false"},
      {R"({"scene": {"table": false, "pile": {"preparation": "fed"}}})", "scene.pile.preparation",
       "with scene.table false"},
      {R"({"scene": {"pile": {"preparation": "fed", "feed_max_time": 1000}}})", "scene.pile.feed_max_time",
       "[1500, 1e+06] (lower bound (scene.pile.drift_windows + 1) x scene.pile.drift_window"},
      {R"({"scene": {"pile": {"preparation": "fed", "feed_interval": 20, "drift_window": 15}}})",
       "scene.pile.drift_window", "lower bound scene.pile.feed_interval"},
  };
  expectRefusals(cases);
  // The combination bounds hold only for "fed": the same values with "lattice" are valid.
  EXPECT_TRUE(parseJobSpec(R"({"scene": {"pile": {"feed_max_time": 1000}}})").ok());
  EXPECT_TRUE(parseJobSpec(R"({"scene": {"dimension": 3, "pile": {"feed_max_time": 1000}}})").ok());
}

TEST(JobSpec, WallNormalMustBeUnit) {
  const SpecResult r = parseJobSpec(R"({"scene": {"walls": [{"nx": 1, "ny": 1}]}})");
  ASSERT_EQ(r.errors.size(), 1u) << describe(r.errors);
  EXPECT_EQ(r.errors[0].path, "scene.walls[0]");
  EXPECT_NE(r.errors[0].allowed.find("unit normal"), std::string::npos);
  EXPECT_FALSE(parseJobSpec(R"({"scene": {"walls": [{"nx": 0, "ny": 0}]}})").ok());
  const SpecResult ok = parseJobSpec(
      R"({"scene": {"walls": [{"px": -10, "nx": 1, "ny": 0},
                              {"nx": 0.7071067811865476, "ny": 0.7071067811865476}]}})");
  ASSERT_TRUE(ok.ok()) << describe(ok.errors);
  ASSERT_EQ(ok.config.scene.walls.size(), 2u);
  EXPECT_EQ(ok.config.scene.walls[0].px, -10.0);
  EXPECT_EQ(ok.config.scene.walls[0].py, 0.0);  // default
}

TEST(JobSpec, ValuesAreShortestRoundTrip) {
  const SpecResult r =
      parseJobSpec(R"({"run": {"dt": 0.30000000000000004, "transient": -1e-300}})");
  ASSERT_NE(findError(r, "run.dt"), nullptr) << describe(r.errors);
  EXPECT_EQ(findError(r, "run.dt")->value, "0.30000000000000004");
  EXPECT_EQ(findError(r, "run.transient")->value, "-1e-300");
}

TEST(JobSpec, NonFiniteValuesAreRejectedByValidate) {
  JobConfig c;
  c.run.duration = std::numeric_limits<double>::infinity();
  c.scene.contact.mu = std::nan("");
  c.scene.walls = {Wall{std::numeric_limits<double>::infinity(), 0.0, 0.0, 1.0}};
  std::set<std::string> got;
  for (const FieldError& e : validate(c)) got.insert(e.path);
  EXPECT_EQ(got, (std::set<std::string>{"run.duration", "scene.contact.mu", "scene.walls[0].px"}));
}

// ---- The analysis section.

TEST(JobSpecAnalysis, DefaultsAreThePapers) {
  const json j = toJson(JobConfig{})["analysis"];
  EXPECT_EQ(j["enabled"], true);
  EXPECT_EQ(j["spectrum"]["segment_length"], 1e4);
  EXPECT_EQ(j["spectrum"]["detrend"], "mean");
  EXPECT_EQ(j["spectrum"]["window"], "none");
  EXPECT_EQ(j["fit"]["f_lo"], 5e-4);
  EXPECT_EQ(j["fit"]["f_hi"], 1e-2);
  EXPECT_EQ(j["fit"]["binning"], "none");
  EXPECT_EQ(j["fit"]["bins_per_decade"], 10);
  EXPECT_EQ(j["avalanche"]["k_a"], 0.05);
  EXPECT_EQ(j["avalanche"]["k_eq"], 1e-8);
  EXPECT_EQ(j["avalanche"]["mode_window_T"], 50.0);  // Δt = 50 T, in units of T
  EXPECT_EQ(j["avalanche"]["gamma"], 0.8);
  EXPECT_EQ(j["avalanche"]["merge_gap"], 1.0);
  EXPECT_EQ(j["avalanche"]["hysteresis_factor"], 1.0);
  EXPECT_EQ(j["avalanche"]["sides"], "either");
  EXPECT_EQ(j["avalanche"].size(), 7u);
  // The library is called with the window in time units: 50 T.
  AvalancheAnalysisConfig a;
  EXPECT_EQ(a.forFeedInterval(2.0).mode_window, 100.0);
  EXPECT_EQ(a.forFeedInterval(80.0).mode_window, 4000.0);
  EXPECT_EQ(a.forFeedInterval(2.0).k_a, AvalancheConfig{}.k_a);
}

TEST(JobSpecAnalysis, ValuesAndEnumsAreRead) {
  const SpecResult r = parseJobSpec(R"({"run": {"duration": 2000}, "analysis": {
      "enabled": false,
      "spectrum": {"segment_length": 500, "detrend": "linear", "window": "hann"},
      "fit": {"f_lo": 0.004, "f_hi": 0.1, "binning": "log_bins", "bins_per_decade": 5},
      "avalanche": {"k_a": 0.1, "k_eq": 0, "mode_window_T": 20, "gamma": 0.6, "merge_gap": 0,
                    "hysteresis_factor": 0.5, "sides": "each"}}})");
  ASSERT_TRUE(r.ok()) << describe(r.errors);
  const AnalysisConfig& a = r.config.analysis;
  EXPECT_FALSE(a.enabled);
  EXPECT_EQ(a.spectrum.segment_length, 500.0);
  EXPECT_EQ(a.spectrum.detrend, Detrend::Linear);
  EXPECT_EQ(a.spectrum.window, Window::Hann);
  EXPECT_EQ(a.fit.f_lo, 0.004);
  EXPECT_EQ(a.fit.f_hi, 0.1);
  EXPECT_EQ(a.fit.binning, FitBinning::LogBins);
  EXPECT_EQ(a.fit.bins_per_decade, 5);
  EXPECT_EQ(a.avalanche.k_a, 0.1);
  EXPECT_EQ(a.avalanche.k_eq, 0.0);
  EXPECT_EQ(a.avalanche.mode_window_T, 20.0);
  EXPECT_EQ(a.avalanche.gamma, 0.6);
  EXPECT_EQ(a.avalanche.merge_gap, 0.0);
  EXPECT_EQ(a.avalanche.hysteresis_factor, 0.5);
  EXPECT_EQ(a.avalanche.sides, LifetimeSides::EachSide);
  EXPECT_EQ(parseJobSpec(canonicalJson(r.config)).config.analysis.avalanche.sides,
            LifetimeSides::EachSide);
}

TEST(JobSpecAnalysis, BadValuesNameTheirPaths) {
  const SpecResult r = parseJobSpec(R"({"analysis": {
      "enabled": 1,
      "spectrum": {"segment_length": -1, "detrend": "quadratic", "window": "hamming"},
      "fit": {"f_lo": 0, "binning": "log", "bins_per_decade": 0},
      "avalanche": {"k_a": 0, "k_eq": -1e-9, "mode_window_T": 0, "gamma": 1,
                    "merge_gap": -1, "hysteresis_factor": 1.5, "sides": "both"}}})");
  const std::set<std::string> expected = {
      "analysis.enabled", "analysis.spectrum.segment_length", "analysis.spectrum.detrend",
      "analysis.spectrum.window", "analysis.fit.f_lo", "analysis.fit.binning",
      "analysis.fit.bins_per_decade", "analysis.avalanche.k_a", "analysis.avalanche.k_eq",
      "analysis.avalanche.mode_window_T", "analysis.avalanche.gamma",
      "analysis.avalanche.merge_gap", "analysis.avalanche.hysteresis_factor",
      "analysis.avalanche.sides"};
  std::set<std::string> got;
  for (const FieldError& e : r.errors) got.insert(e.path);
  EXPECT_EQ(got, expected) << describe(r.errors);
  EXPECT_EQ(findError(r, "analysis.avalanche.gamma")->allowed, "[0.5, 1)");
  EXPECT_EQ(findError(r, "analysis.avalanche.hysteresis_factor")->allowed, "(0, 1]");
  EXPECT_NE(findError(r, "analysis.spectrum.detrend")->allowed.find(R"("linear")"),
            std::string::npos);
  EXPECT_EQ(findError(r, "analysis.fit.bins_per_decade")->allowed, "[1, 1000]");
}

TEST(JobSpecAnalysis, BinsPerDecadeIsAnInteger) {
  for (const char* bad : {"2.5", "10.0", "1e1", "\"10\"", "true", "4294967296", "-4294967296"}) {
    const SpecResult r =
        parseJobSpec(std::string(R"({"analysis": {"fit": {"bins_per_decade": )") + bad + "}}}");
    ASSERT_EQ(r.errors.size(), 1u) << bad << "\n" << describe(r.errors);
    EXPECT_EQ(r.errors[0].path, "analysis.fit.bins_per_decade") << bad;
    EXPECT_EQ(r.errors[0].allowed.substr(0, 8), "integer ") << bad;
  }
  EXPECT_FALSE(parseJobSpec(R"({"analysis": {"fit": {"bins_per_decade": -3}}})").ok());
  EXPECT_TRUE(parseJobSpec(R"({"analysis": {"fit": {"bins_per_decade": 1}}})").ok());
}

TEST(JobSpecAnalysis, CrossFieldBounds) {
  const FieldError* e = nullptr;
  // The fit range must be ordered, above the lowest frequency 1 / segment_length and at
  // most the Nyquist frequency 1 / (2 sample_interval) = 5 at the default 0.1.
  const SpecResult order = parseJobSpec(R"({"analysis": {"fit": {"f_lo": 0.005, "f_hi": 0.004}}})");
  ASSERT_NE(e = findError(order, "analysis.fit.f_hi"), nullptr) << describe(order.errors);
  EXPECT_NE(e->allowed.find("analysis.fit.f_lo"), std::string::npos) << e->allowed;
  const SpecResult nyquist = parseJobSpec(R"({"analysis": {"fit": {"f_hi": 6}}})");
  ASSERT_NE(e = findError(nyquist, "analysis.fit.f_hi"), nullptr) << describe(nyquist.errors);
  EXPECT_EQ(e->allowed.substr(0, 11), "(5e-04, 5] ") << e->allowed;
  EXPECT_NE(e->allowed.find("Nyquist"), std::string::npos);
  EXPECT_TRUE(parseJobSpec(R"({"analysis": {"fit": {"f_hi": 5}}})").ok());
  const SpecResult low = parseJobSpec(R"({"analysis": {"fit": {"f_lo": 5e-5}}})");
  ASSERT_NE(e = findError(low, "analysis.fit.f_lo"), nullptr) << describe(low.errors);
  EXPECT_EQ(e->allowed.substr(0, 15), "[1e-04, 5e+05] ") << e->allowed;
  EXPECT_NE(e->allowed.find("segment_length"), std::string::npos);
  EXPECT_TRUE(parseJobSpec(R"({"analysis": {"fit": {"f_lo": 1e-4}}})").ok());

  // A segment holds at least 2 samples.
  const SpecResult segment =
      parseJobSpec(R"({"analysis": {"spectrum": {"segment_length": 0.1}}})");
  ASSERT_NE(e = findError(segment, "analysis.spectrum.segment_length"), nullptr);
  EXPECT_EQ(e->allowed.substr(0, 13), "[0.2, 1e+07] ") << e->allowed;

  // Fewer than 3 fit points: (0.0101, 0.0104) holds 0.0102 and 0.0103 only at Δf = 1e-4.
  const SpecResult few = parseJobSpec(R"({"analysis": {"fit": {"f_lo": 0.0101, "f_hi": 0.0104}}})");
  ASSERT_NE(e = findError(few, "analysis.fit"), nullptr) << describe(few.errors);
  EXPECT_NE(e->value.find("holds 2 frequencies"), std::string::npos) << e->value;
  EXPECT_TRUE(parseJobSpec(R"({"analysis": {"fit": {"f_lo": 0.0101, "f_hi": 0.01045}}})").ok());
  // Binned: (0.005, 0.0062) holds 11 frequencies but spans less than one bin of 0.1 decade.
  const SpecResult oneBin = parseJobSpec(
      R"({"analysis": {"fit": {"f_lo": 0.005, "f_hi": 0.0062, "binning": "log_bins"}}})");
  ASSERT_NE(e = findError(oneBin, "analysis.fit"), nullptr) << describe(oneBin.errors);
  EXPECT_NE(e->value.find("holds 1 bins"), std::string::npos) << e->value;
  EXPECT_TRUE(parseJobSpec(R"({"analysis": {"fit": {"f_lo": 0.005, "f_hi": 0.0062}}})").ok());
}

// The bounds that involve the run apply only with the analysis enabled; and a run shorter than
// one segment is valid (the spectra are then skipped with a note, docs/analysis.md), so short
// test scenes and the default spec need no analysis settings.
TEST(JobSpecAnalysis, RunBoundsOnlyWhenEnabledShortRunsValid) {
  EXPECT_TRUE(parseJobSpec(R"({"run": {"duration": 20}})").ok());
  EXPECT_TRUE(parseJobSpec(R"({"run": {"duration": 0}})").ok());
  // Sampled every 100: the Nyquist frequency 0.005 is below the default f_hi = 0.01.
  const char* coarse = R"({"run": {"sample_interval": 100, "duration": 1000})";
  EXPECT_FALSE(parseJobSpec(std::string(coarse) + "}").ok());
  EXPECT_TRUE(parseJobSpec(std::string(coarse) + R"(, "analysis": {"enabled": false}})").ok());
  // Plain ranges hold either way.
  EXPECT_FALSE(parseJobSpec(R"({"analysis": {"enabled": false, "avalanche": {"gamma": 0.4}}})").ok());
}

// ---- Schema against code.

// A node's type; a nullable one (["integer", "null"], as scene.pile.seed) is its other type.
std::string typeOf(const json& node) {
  const json type = node.value("type", json(""));
  if (!type.is_array()) return type.get<std::string>();
  for (const json& t : type)
    if (t != "null") return t.get<std::string>();
  return "null";
}

// Leaves of the schema: path -> schema node; array items appear as "path[]". Deprecated
// leaves (old fields that are read and mapped, never written) are left out: they have no code
// field of their own (tests/contact_law_test.cpp checks them).
void schemaLeaves(const json& node, const std::string& path, std::map<std::string, json>& out) {
  if (node.value("deprecated", false)) return;
  if (node.contains("properties")) {
    for (const auto& [key, child] : node["properties"].items()) {
      schemaLeaves(child, path.empty() ? key : path + "." + key, out);
    }
  } else if (typeOf(node) == "array" && node.contains("items")) {
    out[path] = node;  // the array itself has a default too
    schemaLeaves(node["items"], path + "[]", out);
  } else {
    out[path] = node;
  }
}

// Leaves of a spec document, same naming; arrays are taken from their first element.
void specLeaves(const json& value, const std::string& path, std::map<std::string, json>& out) {
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) {
      specLeaves(child, path.empty() ? key : path + "." + key, out);
    }
  } else if (value.is_array()) {
    out[path] = value;
    if (!value.empty()) specLeaves(value[0], path + "[]", out);
  } else {
    out[path] = value;
  }
}

// "... [m g / d]": a non-empty unit in brackets ends the description.
bool endsWithUnit(const std::string& description) {
  const std::size_t open = description.rfind('[');
  return open != std::string::npos && description.back() == ']' &&
         description.size() - open > 2 &&
         description.find(']', open) == description.size() - 1;
}

json loadSchema() { return json::parse(readFile("api/job-spec.schema.json")); }

TEST(JobSpecSchema, EveryObjectForbidsAdditionalProperties) {
  std::vector<std::pair<std::string, json>> stack = {{"$", loadSchema()}};
  int objects = 0;
  while (!stack.empty()) {
    auto [path, node] = stack.back();
    stack.pop_back();
    if (typeOf(node) == "object") {
      ++objects;
      EXPECT_EQ(node.value("additionalProperties", true), false) << path;
      for (const auto& [key, child] : node["properties"].items()) {
        stack.push_back({path + "." + key, child});
      }
    }
    if (node.contains("items")) stack.push_back({path + "[]", node["items"]});
  }
  // The spec, scene, contact, effects, feed and its pauses, pile, freezing, sleeping, a wall, run,
  // observables, analysis and its spectrum, fit, avalanche; update when a section is added.
  EXPECT_EQ(objects, 16);
}

TEST(JobSpecSchema, FieldsDefaultsAndUnitsMatchCode) {
  std::map<std::string, json> schema;
  schemaLeaves(loadSchema(), "", schema);

  // The defaults: JobConfig{}, plus one default wall so that the wall fields show.
  std::map<std::string, json> code;
  specLeaves(toJson(JobConfig{}), "", code);
  JobConfig withWall;
  withWall.scene.walls = {Wall{}};
  std::map<std::string, json> wallLeaves;
  specLeaves(toJson(withWall), "", wallLeaves);
  for (const auto& [path, value] : wallLeaves) {
    if (path.starts_with("scene.walls[]")) code[path] = value;
  }

  std::set<std::string> schemaPaths, codePaths;
  for (const auto& [path, node] : schema) schemaPaths.insert(path);
  for (const auto& [path, value] : code) codePaths.insert(path);
  EXPECT_EQ(schemaPaths, codePaths);

  for (const auto& [path, node] : schema) {
    SCOPED_TRACE(path);
    ASSERT_TRUE(node.contains("default"));
    if (code.count(path)) {
      EXPECT_EQ(node["default"], code[path]);
      // Same JSON type too (json's == treats 20 and 20.0 as equal).
      EXPECT_EQ(node["default"].is_number_float(), code[path].is_number_float())
          << "write " << code[path].dump() << " in the schema";
    }
    ASSERT_TRUE(node.contains("description"));
    EXPECT_TRUE(endsWithUnit(node["description"].get<std::string>())) << node["description"];
    // A default given in the schema is accepted by the parser.
    if (node.contains("enum")) {
      const json& names = node["enum"];
      EXPECT_NE(std::find(names.begin(), names.end(), node["default"]), names.end());
    }
  }
}

// Sets one leaf of the default spec to value and parses it.
SpecResult parseWith(const std::string& path, const json& value) {
  json spec = toJson(JobConfig{});
  json* node = &spec;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    node = &(*node)[path.substr(start, dot - start)];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  *node = value;
  return parseJobSpec(spec.dump());
}

TEST(JobSpecSchema, EnumsListExactlyTheAcceptedNames) {
  std::map<std::string, json> schema;
  schemaLeaves(loadSchema(), "", schema);
  const std::map<std::string, std::set<std::string>> names = {
      {"scene.contact.normal",
       {toString(NormalLaw::SpringDashpot), toString(NormalLaw::Spring)}},
      {"scene.feed.position",
       {toString(FeedPosition::Centre), toString(FeedPosition::Uniform),
        toString(FeedPosition::Excluded)}},
      {"run.integrator",
       {toString(IntegratorKind::AdamsBashforth2), toString(IntegratorKind::VelocityVerlet),
        toString(IntegratorKind::SymplecticEuler), toString(IntegratorKind::AdamsBashforth3)}},
      {"run.accuracy",
       {toString(AccuracyPreset::Paper), toString(AccuracyPreset::Fast),
        toString(AccuracyPreset::Accurate), toString(AccuracyPreset::Custom)}},
      {"analysis.spectrum.detrend", {toString(Detrend::Mean), toString(Detrend::Linear)}},
      {"analysis.spectrum.window", {toString(Window::None), toString(Window::Hann)}},
      {"analysis.fit.binning", {toString(FitBinning::None), toString(FitBinning::LogBins)}},
      {"analysis.avalanche.sides",
       {toString(LifetimeSides::EitherSide), toString(LifetimeSides::EachSide)}},
      {"observables.k_lr_counts", {toString(KlrCounts::Table), toString(KlrCounts::Pile), toString(KlrCounts::All)}},
      {"observables.k_lr_energy", {toString(KlrEnergy::Total), toString(KlrEnergy::Translational)}},
      {"scene.sleeping.rest_measure", {toString(RestMeasure::Speed), toString(RestMeasure::Slip)}},
      {"scene.pile.preparation", {toString(PilePreparation::Lattice), toString(PilePreparation::Fed)}}};
  int enums = 0;
  for (const auto& [path, node] : schema) {
    if (!node.contains("enum") || path == "scene.contact.tangential") continue;
    ++enums;
    SCOPED_TRACE(path);
    ASSERT_TRUE(names.count(path));
    EXPECT_EQ(node["enum"].get<std::set<std::string>>(), names.at(path));
    for (const std::string& name : names.at(path)) {
      // excluded needs a narrower w_e than the default at w = 20; only the name is tested here.
      const SpecResult r = parseWith(path, name);
      EXPECT_EQ(findError(r, path), nullptr) << describe(r.errors);
    }
    EXPECT_NE(findError(parseWith(path, "no_such_name"), path), nullptr);
  }
  EXPECT_EQ(enums, 12);  // scene.contact.tangential is checked against the law table instead
}

// A leaf of `base` (the default spec unless given) set to value and parsed; a wall field
// ("scene.walls[].px") is set in the one wall of the spec, the floor y = -1.
SpecResult parseAt(const std::string& path, const json& value, json base = toJson(JobConfig{})) {
  std::string leaf = path;
  if (const std::size_t at = path.find("[]."); at != std::string::npos) {
    base["scene"]["walls"] = json::array({{{"px", 0.0}, {"py", -1.0}, {"nx", 0.0}, {"ny", 1.0}}});
    base["scene"]["walls"][0][path.substr(at + 3)] = value;
    return parseJobSpec(base.dump());
  }
  json* node = &base;
  for (std::size_t start = 0;;) {
    const std::size_t dot = leaf.find('.', start);
    node = &(*node)[leaf.substr(start, dot - start)];
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  *node = value;
  return parseJobSpec(base.dump());
}

// The path an error of a schema leaf is reported at ("scene.walls[0].px" for a wall field).
std::string errorPath(const std::string& path) {
  const std::size_t at = path.find("[]");
  return at == std::string::npos ? path : path.substr(0, at) + "[0]" + path.substr(at + 2);
}

// The schema's numeric bounds are validate()'s: just outside a bound is an error at that
// field, an inclusive bound itself is not. (Bounds that depend on other fields are only in
// the descriptions; CrossFieldBounds tests them.) Every number and integer has both bounds
// (issue 13: no field without an upper bound).
TEST(JobSpecSchema, NumericBoundsMatchValidate) {
  std::map<std::string, json> schema;
  schemaLeaves(loadSchema(), "", schema);
  const double inf = std::numeric_limits<double>::infinity();
  // Hard caps above a bound that depends on other fields for the default spec (the sample
  // interval's run.duration, f_hi's Nyquist frequency): their own bound is accepted where the
  // other field allows it, a spec with a run of the longest duration and no analysis.
  json roomy = toJson(JobConfig{});
  roomy["run"]["duration"] = 1e7;
  roomy["analysis"]["enabled"] = false;
  const std::set<std::string> crossBounded = {"run.sample_interval", "analysis.fit.f_hi"};
  // A tangential dashpot needs a law that has one (the default 2D law, clipped_spring, has none).
  json dashpot = toJson(JobConfig{});
  dashpot["scene"]["contact"]["tangential"] = "clipped_spring_dashpot";
  int bounds = 0;
  for (const auto& [path, node] : schema) {
    const std::string type = typeOf(node);
    if (type != "number" && type != "integer") continue;
    SCOPED_TRACE(path);
    const bool hasLower = node.contains("minimum") || node.contains("exclusiveMinimum");
    const bool hasUpper = node.contains("maximum") || node.contains("exclusiveMaximum");
    EXPECT_TRUE(hasLower && hasUpper) << "every numeric field has a lower and an upper bound";
    for (const char* key : {"minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"}) {
      if (!node.contains(key)) continue;
      ++bounds;
      const std::string k = key;
      const bool isMin = k.find("inimum") != std::string::npos;
      const bool exclusive = k.starts_with("exclusive");
      json outside, bound = node[key];
      if (type == "integer") {
        // One past the bound; past 2^64 - 1 the JSON number is no longer an integer.
        if (bound.is_number_unsigned() && !isMin &&
            bound.get<std::uint64_t>() == std::numeric_limits<std::uint64_t>::max())
          outside = 18446744073709551616.0;
        else
          outside = bound.get<std::int64_t>() + (exclusive ? 0 : (isMin ? -1 : 1));
      } else {
        const double b = bound.get<double>();
        outside = exclusive ? b : std::nextafter(b, isMin ? -inf : inf);
      }
      EXPECT_NE(findError(parseAt(path, outside), errorPath(path)), nullptr) << key << " " << outside;
      // run.dt's schema maximum is a hard cap; below it the dt guard (validate's stability
      // limit, tested in engine_physics_test) refuses more for the default scene.
      if (!exclusive && !(path == "run.dt" && !isMin)) {
        const SpecResult r = crossBounded.count(path) && !isMin            ? parseAt(path, bound, roomy)
                             : path == "scene.contact.eta_t" && !isMin ? parseAt(path, bound, dashpot)
                                                                       : parseAt(path, bound);
        EXPECT_EQ(findError(r, errorPath(path)), nullptr) << key << " " << bound << "\n" << describe(r.errors);
      }
    }
  }
  EXPECT_GE(bounds, 80);
}

// A few bounds by their values as a physicist reads them, with the error naming the field,
// the value and the range (issue 13, findings 2 and 4).
TEST(JobSpecBounds, RefusalsNameFieldValueAndBound) {
  const std::vector<Case> cases = {
      {R"({"scene": {"feed": {"height": 1e308}}})", "scene.feed.height", "[0, 1000]"},
      {R"({"scene": {"feed": {"height": 9.2e18}}})", "scene.feed.height", "[0, 1000]"},
      {R"({"run": {"duration": 1e300}})", "run.duration", "[0, 1e+07]"},
      {R"({"run": {"dt": 1e-9}})", "run.dt", "[1e-06, 0.1]"},
      {R"({"scene": {"contact": {"mu": 11}}})", "scene.contact.mu", "[0, 10]"},
      {R"({"analysis": {"fit": {"bins_per_decade": 1001}}})", "analysis.fit.bins_per_decade", "[1, 1000]"},
      {R"({"run": {"seed": -1}})", "run.seed", "unsigned 64-bit"},
      {R"({"run": {"seed": 18446744073709551616}})", "run.seed", "unsigned 64-bit"},
      {R"({"run": {"seed": 1.5}})", "run.seed", "unsigned 64-bit"},
  };
  expectRefusals(cases);
  // The largest seed is accepted.
  EXPECT_TRUE(parseJobSpec(R"({"run": {"seed": 18446744073709551615}})").ok());
  // 17 walls are refused at scene.walls, once (not once per wall).
  json spec = {{"scene", {{"walls", json::array()}}}};
  for (int i = 0; i < 17; ++i) spec["scene"]["walls"].push_back({{"px", 0}, {"py", -1}, {"nx", 0}, {"ny", 1}});
  const SpecResult walls = parseJobSpec(spec.dump());
  ASSERT_NE(findError(walls, "scene.walls"), nullptr) << describe(walls.errors);
  EXPECT_NE(findError(walls, "scene.walls")->allowed.find("at most 16"), std::string::npos);
}

// An answer lists at most 100 errors and says how many more there were.
TEST(JobSpecBounds, ErrorListIsBounded) {
  std::string walls = R"({"scene": {"walls": [)";
  for (int i = 0; i < 5000; ++i) walls += std::string(i ? "," : "") + R"({"a": 1})";
  const SpecResult r = parseJobSpec(walls + "]}}");
  ASSERT_EQ(r.errors.size(), 101u);
  EXPECT_EQ(r.errors[0].path, "scene.walls[0].a");
  EXPECT_EQ(r.errors.back().path, "");
  EXPECT_NE(r.errors.back().value.find("more errors not listed"), std::string::npos) << r.errors.back().value;
}

// Non-finite numbers cannot come from JSON text (1e400 is refused by the parser as not finite)
// but can come from code: validate() refuses them at every numeric field.
TEST(JobSpecBounds, ValidateRefusesNonFiniteEverywhere) {
  std::map<std::string, json> schema;
  schemaLeaves(loadSchema(), "", schema);
  const SpecResult huge = parseJobSpec(R"({"run": {"duration": 1e400}})");
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.errors[0].path, "");
  int checked = 0;
  for (const auto& [path, node] : schema) {
    if (typeOf(node) != "number" || path.find("[]") != std::string::npos) continue;
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()}) {
      SCOPED_TRACE(path + " = " + std::to_string(bad));
      json spec = toJson(JobConfig{});
      json* at = &spec;
      for (std::size_t start = 0;;) {
        const std::size_t dot = path.find('.', start);
        at = &(*at)[path.substr(start, dot - start)];
        if (dot == std::string::npos) break;
        start = dot + 1;
      }
      *at = bad;  // a json double holding NaN or inf (dump() would write null)
      const SpecResult r = jobSpecFromJson(spec);
      EXPECT_NE(findError(r, path), nullptr) << describe(r.errors);
      ++checked;
    }
  }
  EXPECT_GE(checked, 90);
}

}  // namespace
}  // namespace sandpile
