// The job spec <-> JobConfig: the parsing around the field tables (jobspec_fields.cpp). The raw
// text is checked for what the parsed document cannot show (duplicate keys, depth), then read
// through the tables from the defaults of its dimension; the accuracy preset and the old law
// fields are applied, validate() adds the range errors, and the list is bounded.
#include "jobspec.h"

#include "jobspec_fields.h"
#include "sandpile/contact_law_table.h"

#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sandpile {

using namespace spec_fields;

namespace {

// ---- Raw text checks the parsed document cannot show.

// A valid spec nests 4 deep; this only stops pathological input early.
constexpr int kMaxDepth = 32;
// Errors listed in one answer.
constexpr std::size_t kMaxErrors = 100;
struct TooDeep {};

// nlohmann::json keeps the last of two equal keys without a word; a spec must not say one
// thing twice. Follows the parse events to know each key's path.
class DuplicateKeyFinder {
 public:
  explicit DuplicateKeyFinder(Problems& problems) : problems_(problems) {}

  bool operator()(int depth, json::parse_event_t event, const json& parsed) {
    using Event = json::parse_event_t;
    if (depth > kMaxDepth) throw TooDeep{};
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        frames_.push_back({event == Event::array_start, nextPath(), {}, 0});
        break;
      case Event::key: {
        Frame& frame = frames_.back();
        key_ = parsed.get<std::string>();
        if (!frame.keys.insert(key_).second) {
          problems_.add(childPath(frame.path, key_), "(duplicate key)", "each key at most once");
        }
        break;
      }
      case Event::value:
        nextPath();  // counts array elements
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool array;
    std::string path;
    std::set<std::string> keys;
    std::size_t elements;
  };

  // Path of the value that starts now.
  std::string nextPath() {
    if (frames_.empty()) return "";
    Frame& frame = frames_.back();
    return frame.array ? indexPath(frame.path, frame.elements++) : childPath(frame.path, key_);
  }

  Problems& problems_;
  std::vector<Frame> frames_;
  std::string key_;
};

// nlohmann's messages start with "[json.exception.parse_error.101] "; drop that tag.
std::string parserMessage(const json::exception& error) {
  const std::string_view text = error.what();
  const std::size_t end = text.find("] ");
  return std::string(end == std::string_view::npos ? text : text.substr(end + 2));
}

// run.accuracy (docs/model.md "Accuracy presets"): a preset fills in run.integrator and run.dt
// where the spec leaves them out; given explicitly they override it (the results then warn
// that the preset's measured error does not apply). Without run.accuracy the spec is "paper"
// when it runs the paper's integrator and dt, else "custom". Canonical JSON, which writes all
// three, reads back to the same config.
void applyAccuracyPreset(const json& document, RunConfig& run) {
  const auto r = document.find("run");
  const bool runObject = r != document.end() && r->is_object();
  auto given = [&](const char* key) { return runObject && r->contains(key); };
  if (given("accuracy")) {
    if (run.accuracy == AccuracyPreset::Custom) return;
    const PresetChoice p = presetChoice(run.accuracy);
    if (!given("integrator")) run.integrator = p.integrator;
    if (!given("dt")) run.dt = p.dt;
    return;
  }
  const PresetChoice paper = presetChoice(AccuracyPreset::Paper);
  run.accuracy = run.integrator == paper.integrator && run.dt == paper.dt ? AccuracyPreset::Paper
                                                                          : AccuracyPreset::Custom;
}

// scene.dimension picks the defaults of every absent field (paperDefaults): read it first. A
// value that is not 3 starts from the 2D defaults; a wrong one is reported by the field read.
int dimensionOf(const json& document) {
  if (!document.is_object()) return 2;
  const auto scene = document.find("scene");
  if (scene == document.end() || !scene->is_object()) return 2;
  const auto d = scene->find("dimension");
  return d != scene->end() && d->is_number_integer() && d->get<long long>() == 3 ? 3 : 2;
}

// The old law fields scene.effects.normal_damping and scene.effects.friction: still accepted
// (every stored spec keeps its meaning), never written; each is mapped to its law slot by the
// law table's explicit rule (normalLawFromLegacy, tangentialLawFromLegacy; docs/model.md
// "Contact laws by keyword"). Giving an old field beside its slot is an error: the spec would
// say one thing twice. They are taken out of the document before the table-driven read.
struct LegacyLaws {
  std::optional<bool> normal_damping;
  std::optional<FrictionLaw> friction;
};

LegacyLaws takeLegacyLaws(json& document, Problems& problems) {
  LegacyLaws legacy;
  if (!document.is_object()) return legacy;
  const auto scene = document.find("scene");
  if (scene == document.end() || !scene->is_object()) return legacy;
  const auto effects = scene->find("effects");
  if (effects == scene->end() || !effects->is_object()) return legacy;
  if (const auto d = effects->find("normal_damping"); d != effects->end()) {
    bool value = true;
    const std::size_t before = problems.errors.size();
    readLegacyField(*d, value, "scene.effects.normal_damping", problems);
    if (problems.errors.size() == before) legacy.normal_damping = value;
    effects->erase(d);
  }
  if (const auto f = effects->find("friction"); f != effects->end()) {
    FrictionLaw value = FrictionLaw::ClippedSpring;
    const std::size_t before = problems.errors.size();
    readLegacyField(*f, value, "scene.effects.friction", problems);
    if (problems.errors.size() == before) legacy.friction = value;
    effects->erase(f);
  }
  return legacy;
}

void applyLegacyLaws(const json& document, const LegacyLaws& legacy, SceneConfig& scene,
                     Problems& problems) {
  const json* contact = nullptr;
  if (const auto s = document.find("scene"); s != document.end() && s->is_object())
    if (const auto c = s->find("contact"); c != s->end() && c->is_object()) contact = &*c;
  auto given = [&](const char* key) { return contact && contact->contains(key); };
  if (legacy.normal_damping) {
    if (given("normal"))
      problems.add("scene.effects.normal_damping", *legacy.normal_damping ? "true" : "false",
                   "absent with scene.contact.normal (the old field maps to it: true is "
                   "\"spring_dashpot\", false is \"spring\")");
    else
      scene.contact.normal = normalLawFromLegacy(*legacy.normal_damping);
  }
  if (legacy.friction) {
    if (given("tangential"))
      problems.add("scene.effects.friction", std::string("\"") + toString(*legacy.friction) + "\"",
                   "absent with scene.contact.tangential (the old field maps to it: "
                   "docs/model.md, Contact laws by keyword)");
    else
      scene.contact.tangential =
          tangentialLawFromLegacy(*legacy.friction, scene.dimension, scene.contact.eta_t);
  }
}

SpecResult finish(const json& original, Problems problems) {
  SpecResult result;
  json document = original;
  const LegacyLaws legacy = takeLegacyLaws(document, problems);
  result.config = paperDefaults(dimensionOf(document));
  readFields(document, result.config, problems);
  if (document.is_object()) {
    applyAccuracyPreset(document, result.config.run);
    applyLegacyLaws(document, legacy, result.config.scene, problems);
  }
  result.errors = std::move(problems.errors);
  // Range errors for a field that already has a structural error would be about the
  // default standing in for it: leave them out.
  std::set<std::string> reported;
  for (const FieldError& error : result.errors) reported.insert(error.path);
  for (FieldError& error : validate(result.config)) {
    if (!reported.contains(error.path)) result.errors.push_back(std::move(error));
  }
  // A 1 MiB body of tiny bad elements ([{"a":1},{"a":1},...]) would make a 50 MB answer:
  // the first kMaxErrors are reported, and how many more there were.
  if (result.errors.size() > kMaxErrors) {
    const std::size_t more = result.errors.size() - kMaxErrors;
    result.errors.resize(kMaxErrors);
    result.errors.push_back({"", std::to_string(more) + " more errors not listed",
                             "at most " + std::to_string(kMaxErrors) + " errors are listed"});
  }
  return result;
}

}  // namespace

SpecResult parseJobSpec(const std::string& text) {
  Problems problems;
  json document;
  try {
    DuplicateKeyFinder finder(problems);
    document = json::parse(text, [&finder](int depth, json::parse_event_t event, json& parsed) {
      return finder(depth, event, parsed);
    });
  } catch (const json::parse_error& error) {
    SpecResult result;
    result.errors.push_back({"", "malformed JSON at byte " + std::to_string(error.byte) + ": " +
                                     parserMessage(error),
                             "JSON text (RFC 8259)"});
    return result;
  } catch (const json::exception& error) {  // e.g. out_of_range.406: 1e400 overflows a double
    SpecResult result;
    result.errors.push_back({"", "invalid JSON: " + parserMessage(error), "JSON text (RFC 8259) "
                                                                          "with finite numbers"});
    return result;
  } catch (const TooDeep&) {
    SpecResult result;
    result.errors.push_back({"", "nesting deeper than " + std::to_string(kMaxDepth),
                             "a job spec object"});
    return result;
  }
  return finish(document, std::move(problems));
}

SpecResult jobSpecFromJson(const json& document) { return finish(document, Problems{}); }

json toJson(const JobConfig& config) { return writeFields(config); }

std::string canonicalJson(const JobConfig& config) { return toJson(config).dump(); }

json toJson(const FieldError& error) {
  return {{"path", error.path}, {"value", error.value}, {"allowed", error.allowed}};
}

}  // namespace sandpile
