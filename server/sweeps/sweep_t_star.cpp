// The paper's T* for a sweep's results table (sweep_t_star.h).
#include "sweep_t_star.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "sandpile/number_text.h"

namespace sandpile {
namespace {

using json = nlohmann::json;

constexpr const char* kFeedField = "scene.feed.interval";

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

double valueOf(const json& part) {
  if (!part.is_object() || !part.contains("value") || !part["value"].is_number()) return NAN;
  return part["value"].get<double>();
}

std::string valueText(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

// "scene.table_width = 40, scene.feed.height = 20", or the whole grid when no other axis.
std::string groupText(const json& parameters) {
  std::string text;
  for (const auto& [field, value] : parameters.items())
    text += (text.empty() ? "" : ", ") + field + " = " + valueText(value);
  return text.empty() ? "the grid (no axis but scene.feed.interval)" : text;
}

struct Reference {
  json parameters;
  json point = nullptr;
  double T_a = NAN, f_w = NAN, T_star = NAN;
  int matches = 0;
  std::string message;
};

}  // namespace

json withTStarReference(json results, double base_feed_interval, double reference_interval) {
  const std::vector<std::string> axes = results.at("axes").get<std::vector<std::string>>();
  const bool onAxis = std::find(axes.begin(), axes.end(), kFeedField) != axes.end();
  const auto feedOf = [&](const json& row) {
    if (!onAxis) return base_feed_interval;
    const json& v = row.at("parameters").at(kFeedField);
    return v.is_number() ? v.get<double>() : NAN;
  };
  const auto groupOf = [](const json& row) {
    json group = json::object();
    for (const auto& [field, value] : row.at("parameters").items())
      if (field != kFeedField) group[field] = value;
    return group;
  };
  const auto isReference = [&](double T) {
    return std::abs(T - reference_interval) <= 1e-9 * std::abs(reference_interval);
  };

  std::map<std::string, Reference> references;
  std::vector<std::string> order;
  for (const json& row : results.at("rows")) {
    const json group = groupOf(row);
    const std::string key = group.dump();
    auto [it, added] = references.try_emplace(key);
    if (added) {
      it->second.parameters = group;
      order.push_back(key);
    }
    Reference& r = it->second;
    if (!isReference(feedOf(row))) continue;
    if (r.matches++ == 0) {
      r.point = row.at("point");
      r.T_a = valueOf(row.value("T_a", json()));
      r.f_w = valueOf(row.value("f_w", json()));
    }
  }
  const std::string at = std::string(kFeedField) + " = " + numberText(reference_interval);
  for (auto& [key, r] : references) {
    const std::string where = " for " + groupText(r.parameters);
    if (r.matches == 0) {
      r.message = "no grid point at " + at + where +
                  (onAxis ? "" : " (scene.feed.interval is not an axis; the base's is " +
                                     numberText(base_feed_interval) + ")") +
                  ": the paper takes T* = T_a / f(w) at T = 80 (the sweep's t_star_reference_interval)";
    } else if (!std::isfinite(r.T_a)) {
      r.message = "the reference point " + r.point.dump() + " (" + at + where +
                  ") has no T_a yet (no replica finished, or no avalanche run inside its series)";
    } else if (!(r.f_w > 0) || !std::isfinite(r.f_w)) {
      r.message = "the reference point " + r.point.dump() + " (" + at + where + ") has no f(w) yet";
    } else {
      r.T_star = r.T_a / r.f_w;
      if (r.matches > 1)
        r.message = "note: " + std::to_string(r.matches) + " grid points at " + at + where +
                    "; T* is taken from the first, point " + r.point.dump();
    }
  }
  for (json& row : results.at("rows")) {
    const Reference& r = references.at(groupOf(row).dump());
    const double T = feedOf(row);
    row["T_star_reference"] = number(r.T_star);
    row["T_over_T_star"] = number(T / r.T_star);
    if (!std::isfinite(r.T_star)) {
      if (!row.contains("messages") || !row["messages"].is_array()) row["messages"] = json::array();
      row["messages"].push_back("T_over_T_star: " + r.message);
    }
  }
  json table = json::array();
  for (const std::string& key : order) {
    const Reference& r = references.at(key);
    table.push_back({{"parameters", r.parameters},
                     {"point", r.point},
                     {"feed_interval", reference_interval},
                     {"T_a", number(r.T_a)},
                     {"f_w", number(r.f_w)},
                     {"T_star", number(r.T_star)},
                     {"message", r.message.empty() ? json(nullptr) : json(r.message)}});
  }
  results["t_star_reference_interval"] = reference_interval;
  results["t_star_references"] = std::move(table);
  return results;
}

}  // namespace sandpile
