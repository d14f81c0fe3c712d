// Sweep requests: grid expansion, validation, replica seeds, cost (sweep.h).
#include "sweep.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "did_you_mean.h"
#include "jobspec.h"
#include "sandpile/cost_model.h"
#include "sandpile/fingerprint.h"
#include "sandpile/number_text.h"

namespace sandpile {
namespace {

using json = nlohmann::json;

std::string shortDump(const json& value) {
  std::string text = value.dump();
  if (text.size() > 80) text = text.substr(0, 77) + "...";
  return text;
}

std::vector<std::string> splitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

// True when path names a leaf (not a section) of the full default spec.
bool isSpecField(const std::string& path) {
  static const json full = toJson(JobConfig{});
  const json* at = &full;
  for (const std::string& key : splitPath(path)) {
    if (key.empty() || !at->is_object() || !at->contains(key)) return false;
    at = &(*at)[key];
  }
  return !at->is_object();
}

// Sets the leaf at path in spec, creating the sections on the way.
void setPath(json& spec, const std::string& path, const json& value) {
  json* at = &spec;
  for (const std::string& key : splitPath(path)) {
    if (!at->is_object()) *at = json::object();
    at = &(*at)[key];
  }
  *at = value;
}

std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

void add(std::vector<FieldError>& errors, std::string path, std::string value, std::string allowed) {
  errors.push_back({std::move(path), std::move(value), std::move(allowed)});
}

// The axes, each checked on its own (a field the spec has, not the seed, not twice, 1..1000
// values).
std::vector<SweepAxis> readAxes(const json& grid, std::vector<FieldError>& errors) {
  std::vector<SweepAxis> axes;
  if (!grid.is_array() || grid.empty() || grid.size() > static_cast<std::size_t>(kMaxSweepAxes)) {
    add(errors, "grid", shortDump(grid),
        "an array of 1 to " + std::to_string(kMaxSweepAxes) + " axes {\"field\": path, \"values\": [...]}");
    return axes;
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const std::string at = "grid[" + std::to_string(i) + "]";
    const json& axis = grid[i];
    if (!axis.is_object()) {
      add(errors, at, shortDump(axis), "an object {\"field\": path, \"values\": [...]}");
      continue;
    }
    for (const auto& [key, value] : axis.items())
      if (key != "field" && key != "values") add(errors, at + "." + key, shortDump(value), unknownKeyAllowed(key, {"field", "values"}));
    const json field = axis.value("field", json());
    const json values = axis.value("values", json());
    bool good = true;
    if (!field.is_string() || !isSpecField(field.get<std::string>())) {
      add(errors, at + ".field", shortDump(field),
          "a job-spec field path such as \"scene.feed.interval\" or \"scene.table_width\" "
          "(api/job-spec.schema.json)");
      good = false;
    } else if (field == "run.seed") {
      add(errors, at + ".field", "\"run.seed\"",
          "any job-spec field but run.seed: each replica gets its own seed (set replicas)");
      good = false;
    } else if (!seen.insert(field.get<std::string>()).second) {
      add(errors, at + ".field", shortDump(field), "a field not already on another axis");
      good = false;
    }
    if (!values.is_array() || values.empty() || values.size() > 1000) {
      add(errors, at + ".values", shortDump(values), "an array of 1 to 1000 values");
      good = false;
    }
    if (good) axes.push_back({field.get<std::string>(), values.get<std::vector<json>>()});
  }
  if (axes.size() != grid.size()) axes.clear();  // expand nothing from a broken grid
  return axes;
}

}  // namespace

std::uint64_t pileReplicaSeed(std::uint64_t base_seed, int replica) {
  return splitmix64(base_seed ^ splitmix64(0x70696c65ULL + static_cast<std::uint64_t>(replica))) >> 11;
}

// No point's values are an empty object (a grid has 1 to 8 axes): a seed of its own.
std::uint64_t commonReplicaSeed(std::uint64_t base_seed, int replica) {
  return replicaSeed(base_seed, json::object(), replica);
}

std::uint64_t replicaSeed(std::uint64_t base_seed, const json& point_values, int replica) {
  const std::uint64_t h = splitmix64(base_seed ^ splitmix64(fnv1a(point_values.dump())) ^
                                     splitmix64(0x5eedULL + static_cast<std::uint64_t>(replica)));
  return h >> 11;  // 53 bits
}

namespace {
struct TooDeep {};

// nlohmann's messages start with "[json.exception.parse_error.101] "; drop that tag.
std::string parserMessage(const json::exception& error) {
  const std::string text = error.what();
  const std::size_t end = text.find("] ");
  return end == std::string::npos ? text : text.substr(end + 2);
}
}  // namespace

bool parseSweepRequest(const std::string& text, json& document, FieldError& error, bool& malformed) {
  malformed = false;
  try {
    document = json::parse(text, [](int depth, json::parse_event_t, json&) {
      if (depth > kMaxSweepDepth) throw TooDeep{};
      return true;
    });
    return true;
  } catch (const json::parse_error& e) {
    malformed = true;
    error = {"", "malformed JSON at byte " + std::to_string(e.byte) + ": " + parserMessage(e), "JSON text (RFC 8259)"};
  } catch (const json::exception& e) {  // out_of_range.406: 1e400 overflows a double
    malformed = !json::accept(text);      // as POST /jobs decides it (nlohmann's acceptor refuses it too)
    error = {"", "invalid JSON: " + parserMessage(e), "JSON text (RFC 8259) with finite numbers"};
  } catch (const TooDeep&) {
    malformed = !json::accept(text);  // the acceptor keeps no document and does not recurse
    error = {"", "nesting deeper than " + std::to_string(kMaxSweepDepth), "a sweep request object"};
  }
  document = json();
  return false;
}

SweepPlanResult planSweep(const json& request) {
  SweepPlanResult out;
  SweepPlan& plan = out.plan;
  std::vector<FieldError>& errors = out.errors;
  if (!request.is_object()) {
    add(errors, "", shortDump(request),
        "a sweep request object {\"base\", \"grid\", \"replicas\", \"executor\", \"t_star_reference_interval\"}");
    return out;
  }
  for (const auto& [key, value] : request.items())
    if (key != "base" && key != "grid" && key != "replicas" && key != "executor" &&
        key != "t_star_reference_interval" && key != "pile_seeds" && key != "run_seeds" && key != "replica_offset")
      add(errors, key, shortDump(value),
          unknownKeyAllowed(key, {"base", "grid", "replicas", "replica_offset", "executor",
                                  "t_star_reference_interval", "pile_seeds", "run_seeds"}));

  plan.base = request.value("base", json::object());
  if (!plan.base.is_object()) add(errors, "base", shortDump(plan.base), "a job spec object");
  const json replicas = request.value("replicas", json(1));
  if (!replicas.is_number_integer() || replicas.get<long long>() < 1 ||
      replicas.get<long long>() > kMaxSweepReplicas)
    add(errors, "replicas", shortDump(replicas), "an integer from 1 to " + std::to_string(kMaxSweepReplicas));
  else
    plan.replicas = replicas.get<int>();
  // New replicas for a sweep already run: its replicas are replica_offset, replica_offset + 1, ...
  const json offset = request.value("replica_offset", json(0));
  if (!offset.is_number_integer() || offset.get<long long>() < 0 || offset.get<long long>() > kMaxSweepReplicaOffset)
    add(errors, "replica_offset", shortDump(offset),
        "an integer from 0 to " + std::to_string(kMaxSweepReplicaOffset) +
            ": the index of the first replica (the replicas of an earlier sweep of the same request, for new seeds)");
  else
    plan.replica_offset = offset.get<int>();
  const json executor = request.value("executor", json("local"));
  if (executor != "local" && executor != "external")
    add(errors, "executor", shortDump(executor),
        "\"local\" (this server's workers) or \"external\" (export to SLURM, then import)");
  else
    plan.executor = executor.get<std::string>();
  // As scene.feed.interval is bounded (engine/src/config.cpp): (0, 1e7] time units.
  const json reference = request.value("t_star_reference_interval", json(kTStarReferenceInterval));
  if (!reference.is_number() || !(reference.get<double>() > 0) || !(reference.get<double>() <= 1e7))
    add(errors, "t_star_reference_interval", shortDump(reference),
        "a number in (0, 1e+07], the feed interval T whose grid point gives T* = T_a / f(w) for its "
        "table width (default 80, the paper's) [sqrt(d/g)]");
  else
    plan.t_star_reference_interval = reference.get<double>();
  // The two seed choices: "per_child" (the default) or "per_replica"; `allowed` says what each does.
  const auto perChildOrReplica = [&](const char* key, std::string& into, const std::string& allowed) {
    const json v = request.value(key, json("per_child"));
    if (v != "per_child" && v != "per_replica") add(errors, key, shortDump(v), allowed);
    else into = v.get<std::string>();
  };
  perChildOrReplica("pile_seeds", plan.pile_seeds,
                    "\"per_child\" (each child's pile from its own run.seed) or \"per_replica\" (replica r of every "
                    "point gets scene.pile.seed from the base run.seed and r: one pile per replica)");
  perChildOrReplica("run_seeds", plan.run_seeds,
                    "\"per_child\" (each child its own run.seed, from the base run.seed, its point and its replica) or "
                    "\"per_replica\" (replica r of every point the same run.seed: common random numbers, paired points)");
  if (!request.contains("grid")) add(errors, "grid", "(missing)", "an array of 1 to 8 axes");
  else plan.axes = readAxes(request["grid"], errors);
  if (!errors.empty() || !plan.base.is_object()) return out;

  // The base alone: its own errors are reported once, as base.<path>.
  const SpecResult base = jobSpecFromJson(plan.base);
  std::set<std::string> gridFields;
  for (const SweepAxis& a : plan.axes) gridFields.insert(a.field);
  for (const FieldError& e : base.errors)
    if (!gridFields.count(e.path)) add(errors, "base" + (e.path.empty() ? "" : "." + e.path), e.value, e.allowed);
  if (!errors.empty()) return out;
  const std::uint64_t baseSeed = base.config.run.seed;

  // Stops multiplying once past the cap: 8 axes of 512 values are 2^72 points, which wrap to
  // 0 in 64 bits.
  std::size_t points = 1;
  for (const SweepAxis& a : plan.axes)
    points = std::min<std::size_t>(points * a.values.size(), kMaxSweepChildren + 1);
  if (points * static_cast<std::size_t>(plan.replicas) > static_cast<std::size_t>(kMaxSweepChildren)) {
    add(errors, "replicas", std::to_string(plan.replicas),
        "at most " + std::to_string(kMaxSweepChildren) + " children in all; this grid has " +
            (points > static_cast<std::size_t>(kMaxSweepChildren) ? "more than " + std::to_string(kMaxSweepChildren)
                                                                   : std::to_string(points)) +
            " points");
    return out;
  }

  // Every point, last axis fastest; a value's error is reported once, at its grid position.
  std::set<std::string> reported;
  for (std::size_t p = 0; p < points; ++p) {
    json spec = plan.base, values = json::object();
    std::vector<std::size_t> index(plan.axes.size());
    for (std::size_t rest = p, k = plan.axes.size(); k-- > 0;) {
      index[k] = rest % plan.axes[k].values.size();
      rest /= plan.axes[k].values.size();
    }
    for (std::size_t k = 0; k < plan.axes.size(); ++k) {
      const json& v = plan.axes[k].values[index[k]];
      setPath(spec, plan.axes[k].field, v);
      values[plan.axes[k].field] = v;
    }
    const SpecResult child = jobSpecFromJson(spec);
    if (!child.ok()) {
      for (const FieldError& e : child.errors) {
        std::string path = "base." + e.path;
        for (std::size_t k = 0; k < plan.axes.size(); ++k)
          if (e.path == plan.axes[k].field)
            path = "grid[" + std::to_string(k) + "].values[" + std::to_string(index[k]) + "]";
        // A combination error (e.g. a dt above the limit for one table width) names the point.
        if (path.rfind("base.", 0) == 0) path = "grid point " + values.dump() + ": " + e.path;
        if (reported.insert(path).second) add(errors, path, e.value, e.allowed);
      }
      continue;
    }
    plan.points.push_back(values);
    for (int r = plan.replica_offset; r < plan.replica_offset + plan.replicas; ++r) {
      SweepChild c;
      c.point = static_cast<int>(p);
      c.replica = r;
      c.seed = plan.run_seeds == "per_replica" ? commonReplicaSeed(baseSeed, r) : replicaSeed(baseSeed, values, r);
      c.config = child.config;
      c.config.run.seed = c.seed;
      // One pile per replica, unless the base or the grid names it.
      if (plan.pile_seeds == "per_replica" && !c.config.scene.pile.seed)
        c.config.scene.pile.seed = pileReplicaSeed(baseSeed, r);
      c.spec_json = canonicalJson(c.config);
      plan.children.push_back(std::move(c));
    }
  }
  if (!errors.empty()) {
    plan.children.clear();
    plan.points.clear();
    return out;
  }
  json grid = json::array();
  for (const SweepAxis& a : plan.axes) grid.push_back({{"field", a.field}, {"values", a.values}});
  plan.request = {{"base", toJson(base.config)}, {"grid", grid}, {"replicas", plan.replicas},
                  {"executor", plan.executor}};
  // Absent at the default, so that a request that leaves it out, or gives 80, is stored as
  // before (the same idempotency comparison).
  if (plan.t_star_reference_interval != kTStarReferenceInterval)
    plan.request["t_star_reference_interval"] = plan.t_star_reference_interval;
  if (plan.pile_seeds != "per_child") plan.request["pile_seeds"] = plan.pile_seeds;
  if (plan.run_seeds != "per_child") plan.request["run_seeds"] = plan.run_seeds;
  if (plan.replica_offset != 0) plan.request["replica_offset"] = plan.replica_offset;
  return out;
}

JobCostEstimate estimateJobCost(const JobConfig& config) {
  const CostEstimate e = estimateCost(config);
  return {e.peak_particles, e.steps, e.particle_steps, e.pile_particle_steps};
}

json estimateSweepCost(const SweepPlan& plan, double rate, const std::string& rate_source, int workers,
                       const std::function<bool(const JobConfig&)>& pile_cached) {
  // Children run whole on one worker each: the wall time is at least the longest child.
  // A pile shared by several children is built by the first and read from the cache by the
  // others: its part is counted once, and not at all when the cache holds it already.
  double total = 0, largest = 0;
  std::map<std::uint64_t, bool> piles;  // fingerprint -> in the cache before the sweep
  std::size_t sleeping = 0, freezing = 0, cached = 0;
  for (const SweepChild& c : plan.children) {
    sleeping += c.config.scene.effects.sleeping ? 1 : 0;
    freezing += c.config.scene.effects.freezing ? 1 : 0;
    const JobCostEstimate e = estimateJobCost(c.config);
    const auto [pile, newPile] = piles.emplace(pileFingerprint(c.config), false);
    if (newPile && pile_cached && pile_cached(c.config)) pile->second = true, ++cached;
    const bool builds = newPile && !pile->second;
    total += builds ? e.particle_steps : e.particle_steps - e.pile_particle_steps;
    largest = std::max(largest, pile->second ? e.particle_steps - e.pile_particle_steps : e.particle_steps);
  }
  const double cpu = rate > 0 ? total / rate : NAN;
  const double longest = rate > 0 ? largest / rate : NAN;
  const int w = std::max(1, workers);
  json out = {{"children", plan.children.size()},
          {"piles", piles.size()},
          {"cached_piles", cached},
          {"points", plan.points.size()},
          {"particle_steps", total},
          {"cpu_seconds", cpu},
          {"cpu_hours", cpu / 3600.0},
          {"wall_seconds", std::max(cpu / w, longest)},
          {"workers", w},
          {"rate", rate},
          {"rate_source", rate_source},
          {"formula",
           "per child (sandpile/cost_model.h): pile steps (scene.pile.settle_time / run.dt, plus "
           "(scene.pile.feed_max_time + scene.pile.settle_time) / run.dt for preparation \"fed\") x "
           "(initial pile + table particles), once per distinct pile that the server's pile cache does not "
           "hold yet (cached_piles do not count), + run steps ((run.transient + "
           "run.duration) / run.dt) x (initial pile + table + half the fed particles); the initial pile "
           "is the lattice fill of the 2D heap or 3D cone over the table; cpu_seconds = particle_steps / "
           "rate; wall_seconds = max(cpu_seconds / workers, longest child)"},
              {"sleeping_children", sleeping},
              {"freezing_children", freezing}};
  // The model counts every particle awake every step. With scene.effects.sleeping the grains
  // at rest cost almost nothing and quiet time is jumped over, and frozen spheres are not
  // integrated, so the figures are an upper bound, by how much depends on how much of the
  // pile rests.
  if (sleeping + freezing > 0) {
    const std::string of = " of " + std::to_string(plan.children.size()) + " children";
    std::string what;
    if (sleeping > 0)
      what = std::to_string(sleeping) + of + " sleep (scene.effects.sleeping; measured 11 to 39 times the cost "
             "at T = 80 and 2.2 times at (w, H, T) = (160, 20, 5), docs/performance.md \"Sleeping\")";
    if (freezing > 0)
      what += (what.empty() ? "" : " and ") + std::to_string(freezing) + of +
              " freeze (scene.effects.freezing; measured 2.4 times at (30, 30, 2) in 3D, docs/model.md)";
    out["upper_bound"] = what + ": their resting grains are counted as awake, so this is an upper bound";
  }
  return out;
}

}  // namespace sandpile
