// The job spec <-> JobConfig, table-driven: each config struct has one field table (JSON key ->
// member) in Section<S> below, and one generic reader and writer walk those tables. To add a
// section: give it a struct with default member initialisers in the engine's config, a
// Section<> specialisation listing its fields here, one field<> line in its parent's table,
// and its properties in api/job-spec.schema.json (the tests compare the two).
#include "jobspec.h"

#include "sandpile/contact_law_table.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace sandpile {
namespace {

using json = nlohmann::json;

// Collects structural errors (type, unknown or duplicate key); validate() adds the range ones.
class Problems {
 public:
  void add(std::string path, std::string value, std::string allowed) {
    errors.push_back({std::move(path), std::move(value), std::move(allowed)});
  }
  std::vector<FieldError> errors;
};

std::string childPath(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string indexPath(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

// A JSON value as quoted in an error, cut short so that an error never carries a whole document.
std::string excerpt(const json& value) {
  constexpr std::size_t kMaxLength = 80;
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > kMaxLength) text = text.substr(0, kMaxLength - 3) + "...";
  return text;
}

// ---- Enums: the names are toString()'s (engine/src/config.cpp); only the lists live here.

template <class E> struct EnumValues;
template <> struct EnumValues<FrictionLaw> {  // the old scene.effects.friction
  static constexpr std::array values{FrictionLaw::ClippedSpring, FrictionLaw::None,
                                     FrictionLaw::LiteralFreeze};
};
// The laws' names are the law table's rows (sandpile/contact_law_table.h), in its order.
template <> struct EnumValues<NormalLaw> {
  static inline const std::vector<NormalLaw> values = [] {
    std::vector<NormalLaw> v;
    for (const NormalLawInfo& row : normalLaws()) v.push_back(row.law);
    return v;
  }();
};
template <> struct EnumValues<TangentialLaw> {
  static inline const std::vector<TangentialLaw> values = [] {
    std::vector<TangentialLaw> v;
    for (const TangentialLawInfo& row : tangentialLaws()) v.push_back(row.law);
    return v;
  }();
};
template <> struct EnumValues<IntegratorKind> {
  static constexpr std::array values{IntegratorKind::AdamsBashforth2,
                                     IntegratorKind::VelocityVerlet,
                                     IntegratorKind::SymplecticEuler,
                                     IntegratorKind::AdamsBashforth3};
};
template <> struct EnumValues<AccuracyPreset> {
  static constexpr std::array values{AccuracyPreset::Paper, AccuracyPreset::Fast,
                                     AccuracyPreset::Accurate, AccuracyPreset::Custom};
};
template <> struct EnumValues<FeedPosition> {
  static constexpr std::array values{FeedPosition::Centre, FeedPosition::Uniform,
                                     FeedPosition::Excluded};
};

template <> struct EnumValues<PilePreparation> {
  static constexpr std::array values{PilePreparation::Lattice, PilePreparation::Fed};
};

template <> struct EnumValues<KlrCounts> {
  static constexpr std::array values{KlrCounts::Table, KlrCounts::Pile, KlrCounts::All};
};

template <> struct EnumValues<Detrend> {
  static constexpr std::array values{Detrend::Mean, Detrend::Linear};
};
template <> struct EnumValues<Window> {
  static constexpr std::array values{Window::None, Window::Hann};
};
template <> struct EnumValues<FitBinning> {
  static constexpr std::array values{FitBinning::None, FitBinning::LogBins};
};
template <> struct EnumValues<LifetimeSides> {
  static constexpr std::array values{LifetimeSides::EitherSide, LifetimeSides::EachSide};
};

template <class E> std::string enumChoices() {
  std::string text = "one of";
  for (std::size_t i = 0; i < EnumValues<E>::values.size(); ++i) {
    text += (i == 0 ? " \"" : ", \"") + std::string(toString(EnumValues<E>::values[i])) + "\"";
  }
  return text;
}

// ---- Field tables.

template <class S> struct Field {
  const char* key;
  void (*read)(const json& value, S& target, const std::string& path, Problems& problems);
  json (*write)(const S& source);
};

// Section<S>::fields is the field table of struct S (specialised below, children first).
template <class S> struct Section;

template <class M> struct MemberPointer;
template <class S, class M> struct MemberPointer<M S::*> {
  using Struct = S;
};

// ---- Readers and writers of one value, by type.

// Declared first so that the array reader finds it for its elements.
template <class S>
  requires std::is_class_v<S>
void readValue(const json& value, S& target, const std::string& path, Problems& problems);
template <class S>
  requires std::is_class_v<S>
json writeValue(const S& source);

void readValue(const json& value, double& target, const std::string& path, Problems& problems) {
  if (!value.is_number()) return problems.add(path, excerpt(value), "number");
  target = value.get<double>();
}

void readValue(const json& value, bool& target, const std::string& path, Problems& problems) {
  if (!value.is_boolean()) return problems.add(path, excerpt(value), "boolean");
  target = value.get<bool>();
}

// Only a JSON integer >= 0 that fits 64 bits: not -1, not 1.0, not 1e3. (A document built in
// code may hold a non-negative integer as signed; the parser makes it unsigned.)
void readValue(const json& value, std::uint64_t& target, const std::string& path,
               Problems& problems) {
  const bool ok = value.is_number_unsigned() ||
                  (value.is_number_integer() && value.get<std::int64_t>() >= 0);
  if (!ok) {
    return problems.add(path, excerpt(value),
                        "unsigned 64-bit integer [0, 18446744073709551615]");
  }
  target = value.is_number_unsigned() ? value.get<std::uint64_t>()
                                      : static_cast<std::uint64_t>(value.get<std::int64_t>());
}

// An optional seed (scene.pile.seed): null is absent, as is leaving the key out.
void readValue(const json& value, std::optional<std::uint64_t>& target, const std::string& path,
               Problems& problems) {
  if (value.is_null()) {
    target.reset();
    return;
  }
  std::uint64_t v = 0;
  const std::size_t before = problems.errors.size();
  readValue(value, v, path, problems);
  if (problems.errors.size() == before) target = v;
  else problems.errors.back().allowed += ", or null (absent)";
}

// Only a JSON integer that fits an int: not 1.0, not 1e3.
void readValue(const json& value, int& target, const std::string& path, Problems& problems) {
  constexpr std::int64_t lo = std::numeric_limits<int>::min(), hi = std::numeric_limits<int>::max();
  const bool fits = value.is_number_unsigned()
                        ? value.get<std::uint64_t>() <= static_cast<std::uint64_t>(hi)
                        : value.is_number_integer() && value.get<std::int64_t>() >= lo &&
                              value.get<std::int64_t>() <= hi;
  if (!fits) {
    return problems.add(path, excerpt(value),
                        "integer [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  target = value.get<int>();
}

template <class E>
  requires std::is_enum_v<E>
void readValue(const json& value, E& target, const std::string& path, Problems& problems) {
  if (value.is_string()) {
    const auto& name = value.get_ref<const std::string&>();
    for (const E candidate : EnumValues<E>::values) {
      if (name == toString(candidate)) {
        target = candidate;
        return;
      }
    }
  }
  problems.add(path, excerpt(value), "string, " + enumChoices<E>());
}

template <class T>
void readValue(const json& value, std::vector<T>& target, const std::string& path,
               Problems& problems) {
  if (!value.is_array()) return problems.add(path, excerpt(value), "array");
  target.assign(value.size(), T{});
  for (std::size_t i = 0; i < value.size(); ++i) {
    readValue(value[i], target[i], indexPath(path, i), problems);
  }
}

template <class S>
std::string allowedKeys() {
  std::string text = "unknown field; allowed keys:";
  for (std::size_t i = 0; i < Section<S>::fields.size(); ++i) {
    text += (i == 0 ? " " : ", ") + std::string(Section<S>::fields[i].key);
  }
  return text;
}

// A struct with a field table: a JSON object whose keys are all in the table.
template <class S>
  requires std::is_class_v<S>
void readValue(const json& value, S& target, const std::string& path, Problems& problems) {
  if (!value.is_object()) return problems.add(path, excerpt(value), "object");
  for (const auto& [key, member] : value.items()) {
    const std::string memberPath = childPath(path, key);
    const Field<S>* field = nullptr;
    for (const Field<S>& candidate : Section<S>::fields) {
      if (key == candidate.key) field = &candidate;
    }
    if (field == nullptr) {
      problems.add(memberPath, excerpt(member), allowedKeys<S>());
      continue;
    }
    field->read(member, target, memberPath, problems);
  }
}

json writeValue(double value) { return value; }
json writeValue(bool value) { return value; }
json writeValue(std::uint64_t value) { return value; }
json writeValue(int value) { return value; }
json writeValue(const std::optional<std::uint64_t>& value) { return value ? json(*value) : json(nullptr); }

template <class E>
  requires std::is_enum_v<E>
json writeValue(E value) {
  return toString(value);
}

template <class T> json writeValue(const std::vector<T>& values) {
  json array = json::array();
  for (const T& value : values) array.push_back(writeValue(value));
  return array;
}

template <class S>
  requires std::is_class_v<S>
json writeValue(const S& source) {
  json object = json::object();
  for (const Field<S>& field : Section<S>::fields) object[field.key] = field.write(source);
  return object;
}

// One table row: the JSON key of member Member, with its reader and writer.
template <auto Member, class S = typename MemberPointer<decltype(Member)>::Struct>
constexpr Field<S> field(const char* key) {
  return {key,
          [](const json& value, S& target, const std::string& path, Problems& problems) {
            readValue(value, target.*Member, path, problems);
          },
          [](const S& source) { return writeValue(source.*Member); }};
}

// ---- The spec's layout, one table per struct. Keys are the schema's.

template <> struct Section<ContactParams> {
  static constexpr std::array fields{
      field<&ContactParams::k_n>("k_n"),
      field<&ContactParams::eta_n>("eta_n"),
      field<&ContactParams::k_t>("k_t"),
      field<&ContactParams::eta_t>("eta_t"),
      field<&ContactParams::mu>("mu"),
      field<&ContactParams::normal>("normal"),
      field<&ContactParams::tangential>("tangential"),
  };
};

template <> struct Section<Effects> {
  static constexpr std::array fields{
      field<&Effects::gravity>("gravity"),
      field<&Effects::rotation>("rotation"),
      field<&Effects::feeding>("feeding"),
      field<&Effects::removal>("removal"),
      field<&Effects::freezing>("freezing"),
      field<&Effects::sleeping>("sleeping"),
  };
};

template <> struct Section<SleepingConfig> {
  static constexpr std::array fields{
      field<&SleepingConfig::speed>("speed"),
      field<&SleepingConfig::rest_time>("rest_time"),
      field<&SleepingConfig::check_interval>("check_interval"),
      field<&SleepingConfig::wake_force>("wake_force"),
      field<&SleepingConfig::margin>("margin"),
      field<&SleepingConfig::skip>("skip"),
  };
};

template <> struct Section<FreezingConfig> {
  static constexpr std::array fields{
      field<&FreezingConfig::speed>("speed"),
      field<&FreezingConfig::rest_time>("rest_time"),
      field<&FreezingConfig::check_interval>("check_interval"),
  };
};

template <> struct Section<FeedPauses> {
  static constexpr std::array fields{
      field<&FeedPauses::enabled>("enabled"),
      field<&FeedPauses::cycles>("cycles"),
      field<&FeedPauses::k_star>("k_star"),
      field<&FeedPauses::feed_time_min>("feed_time_min"),
      field<&FeedPauses::feed_time_max>("feed_time_max"),
      field<&FeedPauses::max_pause>("max_pause"),
  };
};

template <> struct Section<FeedConfig> {
  static constexpr std::array fields{
      field<&FeedConfig::interval>("interval"),
      field<&FeedConfig::height>("height"),
      field<&FeedConfig::position>("position"),
      field<&FeedConfig::exclusion>("exclusion"),
      field<&FeedConfig::pauses>("pauses"),
  };
};

template <> struct Section<PileConfig> {
  static constexpr std::array fields{
      field<&PileConfig::slope>("slope"),
      field<&PileConfig::lattice_spacing>("lattice_spacing"),
      field<&PileConfig::settle_time>("settle_time"),
      field<&PileConfig::preparation>("preparation"),
      field<&PileConfig::seed>("seed"),
      field<&PileConfig::feed_interval>("feed_interval"),
      field<&PileConfig::drift_window>("drift_window"),
      field<&PileConfig::drift_windows>("drift_windows"),
      field<&PileConfig::count_tolerance>("count_tolerance"),
      field<&PileConfig::slope_tolerance>("slope_tolerance"),
      field<&PileConfig::feed_max_time>("feed_max_time"),
  };
};

template <> struct Section<Wall> {
  static constexpr std::array fields{
      field<&Wall::px>("px"),
      field<&Wall::py>("py"),
      field<&Wall::nx>("nx"),
      field<&Wall::ny>("ny"),
  };
};

template <> struct Section<SceneConfig> {
  static constexpr std::array fields{
      field<&SceneConfig::dimension>("dimension"),
      field<&SceneConfig::table_width>("table_width"),
      field<&SceneConfig::table>("table"),
      field<&SceneConfig::radius_min>("radius_min"),
      field<&SceneConfig::radius_max>("radius_max"),
      field<&SceneConfig::contact>("contact"),
      field<&SceneConfig::effects>("effects"),
      field<&SceneConfig::feed>("feed"),
      field<&SceneConfig::pile>("pile"),
      field<&SceneConfig::freezing>("freezing"),
      field<&SceneConfig::sleeping>("sleeping"),
      field<&SceneConfig::walls>("walls"),
      field<&SceneConfig::removal_depth>("removal_depth"),
      field<&SceneConfig::removal_interval>("removal_interval"),
      field<&SceneConfig::initial_pile>("initial_pile"),
  };
};

template <> struct Section<RunConfig> {
  static constexpr std::array fields{
      field<&RunConfig::dt>("dt"),
      field<&RunConfig::duration>("duration"),
      field<&RunConfig::transient>("transient"),
      field<&RunConfig::sample_interval>("sample_interval"),
      field<&RunConfig::seed>("seed"),
      field<&RunConfig::integrator>("integrator"),
      field<&RunConfig::accuracy>("accuracy"),
      field<&RunConfig::skin>("skin"),
      field<&RunConfig::max_overlap>("max_overlap"),
      field<&RunConfig::max_kinetic_energy>("max_kinetic_energy"),
      field<&RunConfig::watchdog_interval>("watchdog_interval"),
  };
};

template <> struct Section<Observables> {
  static constexpr std::array fields{
      field<&Observables::x_top>("x_top"),
      field<&Observables::k_lr>("k_lr"),
      field<&Observables::n_lr>("n_lr"),
      field<&Observables::count>("count"),
      field<&Observables::kinetic_energy>("kinetic_energy"),
      field<&Observables::theta>("theta"),
      field<&Observables::kinetic_energy_profile>("kinetic_energy_profile"),
      field<&Observables::kinetic_energy_bin>("kinetic_energy_bin"),
      field<&Observables::k_lr_counts>("k_lr_counts"),
  };
};

template <> struct Section<SpectrumConfig> {
  static constexpr std::array fields{
      field<&SpectrumConfig::segment_length>("segment_length"),
      field<&SpectrumConfig::detrend>("detrend"),
      field<&SpectrumConfig::window>("window"),
  };
};

// PowerLawFitConfig::min_points is not part of the spec: the library's 3 holds.
template <> struct Section<PowerLawFitConfig> {
  static constexpr std::array fields{
      field<&PowerLawFitConfig::f_lo>("f_lo"),
      field<&PowerLawFitConfig::f_hi>("f_hi"),
      field<&PowerLawFitConfig::binning>("binning"),
      field<&PowerLawFitConfig::bins_per_decade>("bins_per_decade"),
  };
};

template <> struct Section<AvalancheAnalysisConfig> {
  static constexpr std::array fields{
      field<&AvalancheAnalysisConfig::k_a>("k_a"),
      field<&AvalancheAnalysisConfig::k_eq>("k_eq"),
      field<&AvalancheAnalysisConfig::mode_window_T>("mode_window_T"),
      field<&AvalancheAnalysisConfig::gamma>("gamma"),
      field<&AvalancheAnalysisConfig::merge_gap>("merge_gap"),
      field<&AvalancheAnalysisConfig::hysteresis_factor>("hysteresis_factor"),
      field<&AvalancheAnalysisConfig::sides>("sides"),
  };
};

template <> struct Section<AnalysisConfig> {
  static constexpr std::array fields{
      field<&AnalysisConfig::enabled>("enabled"),
      field<&AnalysisConfig::spectrum>("spectrum"),
      field<&AnalysisConfig::fit>("fit"),
      field<&AnalysisConfig::avalanche>("avalanche"),
  };
};

template <> struct Section<JobConfig> {
  static constexpr std::array fields{
      field<&JobConfig::scene>("scene"),
      field<&JobConfig::run>("run"),
      field<&JobConfig::observables>("observables"),
      field<&JobConfig::analysis>("analysis"),
  };
};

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
    readValue(*d, value, "scene.effects.normal_damping", problems);
    if (problems.errors.size() == before) legacy.normal_damping = value;
    effects->erase(d);
  }
  if (const auto f = effects->find("friction"); f != effects->end()) {
    FrictionLaw value = FrictionLaw::ClippedSpring;
    const std::size_t before = problems.errors.size();
    readValue(*f, value, "scene.effects.friction", problems);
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
  readValue(document, result.config, "", problems);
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

json toJson(const JobConfig& config) { return writeValue(config); }

std::string canonicalJson(const JobConfig& config) { return toJson(config).dump(); }

json toJson(const FieldError& error) {
  return {{"path", error.path}, {"value", error.value}, {"allowed", error.allowed}};
}

}  // namespace sandpile
