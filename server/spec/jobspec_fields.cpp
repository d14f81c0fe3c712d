// The job spec's field tables, one per config struct (Section<S>: JSON key -> member), and the
// one generic reader and writer that walk them (jobspec_fields.h). To add a section: give it a
// struct with default member initialisers in the engine's config, a Section<> specialisation
// listing its fields here, one field<> line in its parent's table, and its properties in
// api/job-spec.schema.json (the tests compare the two). The parsing around the tables (raw
// text checks, presets, the old law fields, validation) is in jobspec.cpp.
#include "jobspec_fields.h"

#include "sandpile/contact_law_table.h"
#include "did_you_mean.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace sandpile::spec_fields {
namespace {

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

template <> struct EnumValues<RestMeasure> {
  static constexpr std::array values{RestMeasure::Speed, RestMeasure::Slip};
};

template <> struct EnumValues<KlrCounts> {
  static constexpr std::array values{KlrCounts::Table, KlrCounts::Pile, KlrCounts::All};
};

template <> struct EnumValues<KlrEnergy> {
  static constexpr std::array values{KlrEnergy::Total, KlrEnergy::Translational};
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
std::string allowedKeys(const std::string& key) {
  std::vector<std::string_view> keys;
  for (const Field<S>& field : Section<S>::fields) keys.emplace_back(field.key);
  return unknownKeyAllowed(key, keys);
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
      problems.add(memberPath, excerpt(member), allowedKeys<S>(key));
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
      field<&SleepingConfig::wake_hops>("wake_hops"),
      field<&SleepingConfig::rest_measure>("rest_measure"),
      field<&SleepingConfig::force_steps>("force_steps"),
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
      field<&PileConfig::feed_at_run_interval>("feed_at_run_interval"),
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
      field<&Observables::k_lr_energy>("k_lr_energy"),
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

}  // namespace

void readFields(const json& document, JobConfig& config, Problems& problems) {
  readValue(document, config, "", problems);
}

json writeFields(const JobConfig& config) { return writeValue(config); }

void readLegacyField(const json& value, bool& target, const std::string& path, Problems& problems) {
  readValue(value, target, path, problems);
}

void readLegacyField(const json& value, FrictionLaw& target, const std::string& path, Problems& problems) {
  readValue(value, target, path, problems);
}

}  // namespace sandpile::spec_fields
