// A sweep's results table and its plots (sweep_service.h): one row per grid point, the
// replicas pooled by aggregateReplicas, as JSON and CSV, and alpha against T and T / T*.
#include "sweep_service.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>

#include "field_units.h"
#include "jobspec.h"
#include "sandpile/number_text.h"
#include "sandpile/replicas.h"
#include "svg_plot.h"
#include "sweep_t_star.h"

namespace sandpile {
namespace {

using json = nlohmann::json;

constexpr const char* kFeedField = "scene.feed.interval";

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

double numberOr(const json& j, const char* key, double fallback = NAN) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return fallback;
  return j[key].get<double>();
}

json fitJson(const std::optional<PowerLawFit>& fit) {
  if (!fit) return nullptr;
  return {{"value", number(fit->value)},
          {"stderr", number(fit->std_error)},
          {"stderr_method", fit->stderr_method},
          {"segments", fit->segments},
          {"points", fit->points},
          {"fit_range", json::array({number(fit->f_lo), number(fit->f_hi)})}};
}

// The sweep's axes from its stored request.
std::vector<std::string> axisFields(const json& request) {
  std::vector<std::string> fields;
  for (const json& a : request.at("grid")) fields.push_back(a.at("field").get<std::string>());
  return fields;
}

std::string valueText(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

// Lines of a points plot: x from x_field, one line per combination of the other axes.
PointsPlot linesBy(const json& results, const std::string& x_field,
                   const std::function<double(const json& row)>& x_of) {
  PointsPlot plot;
  std::map<std::string, PointsLine> lines;
  std::vector<std::string> order;
  for (const json& row : results.at("rows")) {
    std::string key;
    for (const auto& [field, value] : row.at("parameters").items())
      if (field != x_field) key += (key.empty() ? "" : ", ") + field + " = " + valueText(value);
    if (key.empty()) key = "alpha";
    if (!lines.count(key)) order.push_back(key);
    PointsLine& l = lines[key];
    l.label = key;
    // 2D: alpha of x_top; 3D: alpha_phi, the paper's 3D counterpart (§6).
    const json& a = row.at("alpha").is_object() || !row.contains("alpha_phi") ? row.at("alpha") : row.at("alpha_phi");
    l.x.push_back(x_of(row));
    l.y.push_back(a.is_object() ? numberOr(a, "value") : NAN);
    l.y_err.push_back(a.is_object() ? numberOr(a, "stderr") : NAN);
  }
  for (const std::string& k : order) {
    PointsLine l = lines[k];
    // Sorted by x, so the joining line runs left to right.
    std::vector<std::size_t> idx(l.x.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return l.x[a] < l.x[b]; });
    PointsLine sorted{l.label, {}, {}, {}};
    for (std::size_t i : idx) {
      sorted.x.push_back(l.x[i]);
      sorted.y.push_back(l.y[i]);
      sorted.y_err.push_back(l.y_err[i]);
    }
    // Shorter legend labels: drop the common "scene." prefixes.
    std::string label = sorted.label;
    for (std::size_t at; (at = label.find("scene.")) != std::string::npos;) label.erase(at, 6);
    sorted.label = label;
    plot.lines.push_back(std::move(sorted));
  }
  if (!results.value("complete", false)) {
    int done = 0;
    for (const json& row : results.at("rows")) done += row.value("complete", false) ? 1 : 0;
    plot.note = "partial: " + std::to_string(done) + " of " + std::to_string(results.at("rows").size()) +
                " points have all their replicas; the sweep is still running";
  }
  return plot;
}

}  // namespace

Series loadSeries(JobStore& store, const std::string& job_id) {
  Series series;
  std::vector<std::string> names;
  for (const auto& [name, unit] : store.seriesColumns(job_id)) {
    series.addColumn(name, unit);
    names.push_back(name);
  }
  store.readSeries(job_id, names, [&](std::size_t, const std::vector<std::vector<double>>& block) {
    for (std::size_t c = 0; c < block.size(); ++c) {
      std::vector<double>& v = series.columns()[c].values;
      v.insert(v.end(), block[c].begin(), block[c].end());
    }
  });
  return series;
}

json SweepService::pointRow(int point, const json& parameters,
                            const std::vector<JobRecord>& children) {
  std::vector<JobAnalysis> analyses;
  std::optional<JobConfig> config;
  int failed = 0, dismissed = 0;
  std::vector<std::string> ids;
  for (const JobRecord& job : children) {
    if (job.status == JobStatus::Failed) ++failed;
    if (job.status == JobStatus::Dismissed) ++dismissed;
    if (job.status != JobStatus::Successful) continue;
    const JobConfig c = parseJobSpec(job.spec_json).config;
    if (!config) config = c;
    analyses.push_back(analyseSeries(loadSeries(store_, job.id), c));
    ids.push_back(job.id);
  }
  json row = {{"point", point},
              {"parameters", parameters},
              {"replicas", children.size()},
              {"replicas_successful", analyses.size()},
              {"replicas_failed", failed},
              {"replicas_dismissed", dismissed},
              {"complete", analyses.size() == children.size()},
              {"jobs", ids}};
  if (!config) {
    for (const char* k : {"alpha", "alpha_K", "alpha_phi", "alpha_theta", "T_a", "f_w", "T_s", "Ts_over_Ta", "T_star"})
      row[k] = nullptr;
    row["messages"] = json::array({"no replica of this point has finished successfully yet"});
    return row;
  }
  const ReplicaAggregate a = aggregateReplicas(analyses, config->analysis, config->scene.feed.interval);
  row["alpha"] = fitJson(a.alpha);
  row["alpha_K"] = fitJson(a.alpha_K);
  row["alpha_phi"] = fitJson(a.alpha_phi);  // 3D scenes
  row["alpha_theta"] = fitJson(a.alpha_theta);
  row["T_a"] = a.T_a ? json{{"value", number(a.T_a->value)}, {"stderr", number(a.T_a->std_error)},
                            {"runs", a.T_a->count}, {"censored", a.T_a->censored}}
                     : json(nullptr);
  row["f_w"] = a.f_w ? json{{"value", number(a.f_w->mean)}, {"stderr", number(a.f_w->std_error)},
                            {"replicas", a.f_w->count}}
                     : json(nullptr);
  row["T_s"] = a.time_scales ? number(a.time_scales->T_s) : json(nullptr);
  row["Ts_over_Ta"] = a.time_scales ? number(a.time_scales->ratio) : json(nullptr);
  row["T_star"] = a.time_scales ? number(a.time_scales->T_star) : json(nullptr);
  row["messages"] = a.messages;
  return row;
}

json SweepService::results(const SweepRecord& sweep) {
  const json request = json::parse(sweep.request_json);
  const std::vector<std::string> fields = axisFields(request);
  const std::vector<JobRecord> children = store_.sweepJobs(sweep.id);
  std::map<int, std::vector<JobRecord>> byPoint;
  for (const JobRecord& job : children) byPoint[job.sweep_point].push_back(job);
  // The grid values of point p, last axis fastest (as planSweep numbers them).
  const json& grid = request.at("grid");
  const auto parametersOf = [&](int p) {
    json values = json::object();
    std::size_t rest = static_cast<std::size_t>(p);
    for (std::size_t k = grid.size(); k-- > 0;) {
      const json& v = grid[k].at("values");
      values[fields[k]] = v[rest % v.size()];
      rest /= v.size();
    }
    return values;
  };
  json rows = json::array();
  bool complete = true;
  for (const auto& [point, jobs] : byPoint) {
    int successful = 0, finished = 0;
    for (const JobRecord& j : jobs) {
      successful += j.status == JobStatus::Successful;
      finished += isFinal(j.status);
    }
    json row;
    {
      std::lock_guard lock(cache_mutex_);
      const CachedRow& c = cache_[sweep.id][point];
      if (c.successful == successful && c.finished == finished) row = c.row;
    }
    if (row.is_null()) {  // outside the lock: the analyses take a while
      row = pointRow(point, parametersOf(point), jobs);
      std::lock_guard lock(cache_mutex_);
      cache_[sweep.id][point] = {successful, finished, row};
    }
    complete = complete && row.value("complete", false);
    rows.push_back(std::move(row));
  }
  // The paper's T* per table width from the reference row (sweep_t_star.h), recomputed with
  // the rows: a reference point that finishes later gives its group T* then.
  const json base = request.value("base", json::object());
  double baseT = JobConfig{}.scene.feed.interval;
  if (base.contains("scene") && base["scene"].contains("feed") && base["scene"]["feed"].value("interval", json()).is_number())
    baseT = base["scene"]["feed"]["interval"].get<double>();
  return withTStarReference({{"sweepID", sweep.id}, {"complete", complete}, {"axes", fields}, {"rows", rows}}, baseT,
                            request.value("t_star_reference_interval", kTStarReferenceInterval));
}

std::string SweepService::resultsCsv(const json& results) {
  const std::vector<std::string> fields = results.at("axes").get<std::vector<std::string>>();
  // The units line of every CSV of the service (one name=unit pair per column, in order), then
  // what the columns mean.
  std::string out = "# units:";
  for (const std::string& f : fields) out += " " + f + "=" + specFieldUnit(f);
  out += " replicas=1 replicas_successful=1 complete=- alpha=1 alpha_stderr=1 alpha_segments=1 alpha_K=1 "
         "alpha_K_stderr=1 T_a=sqrt(d/g) T_a_stderr=sqrt(d/g) T_a_runs=1 f_w=particles f_w_stderr=particles "
         "T_s=sqrt(d/g) Ts_over_Ta=1 T_star=sqrt(d/g) alpha_phi=1 alpha_phi_stderr=1 alpha_theta=1 "
         "alpha_theta_stderr=1 T_star_reference=sqrt(d/g) T_over_T_star=1\n";
  out += "# complete: 1 when every replica of the point succeeded; T_s, Ts_over_Ta, T_star from the point's own "
         "T_a and f_w; T_star_reference, the paper's T* = T_a / f_w of the point of the same other axes at "
         "scene.feed.interval = " +
         numberText(results.value("t_star_reference_interval", kTStarReferenceInterval)) +
         " (empty when the sweep has none), and T_over_T_star = T / T_star_reference\n";
  for (const std::string& f : fields) out += f + ",";
  out += "replicas,replicas_successful,complete,alpha,alpha_stderr,alpha_segments,alpha_K,"
         "alpha_K_stderr,T_a,T_a_stderr,T_a_runs,f_w,f_w_stderr,T_s,Ts_over_Ta,T_star,"
         "alpha_phi,alpha_phi_stderr,alpha_theta,alpha_theta_stderr,T_star_reference,T_over_T_star\n";
  const auto cell = [](const json& v) -> std::string {
    if (v.is_null()) return "";
    if (v.is_number_float()) return numberText(v.get<double>());
    if (v.is_string()) return v.get<std::string>();
    return v.dump();
  };
  const auto member = [](const json& o, const char* k) { return o.is_object() && o.contains(k) ? o[k] : json(nullptr); };
  for (const json& row : results.at("rows")) {
    for (const std::string& f : fields) out += cell(row.at("parameters").at(f)) + ",";
    out += cell(row["replicas"]) + "," + cell(row["replicas_successful"]) + "," +
           (row.value("complete", false) ? "1" : "0") + ",";
    out += cell(member(row["alpha"], "value")) + "," + cell(member(row["alpha"], "stderr")) + "," +
           cell(member(row["alpha"], "segments")) + ",";
    out += cell(member(row["alpha_K"], "value")) + "," + cell(member(row["alpha_K"], "stderr")) + ",";
    out += cell(member(row["T_a"], "value")) + "," + cell(member(row["T_a"], "stderr")) + "," +
           cell(member(row["T_a"], "runs")) + ",";
    out += cell(member(row["f_w"], "value")) + "," + cell(member(row["f_w"], "stderr")) + ",";
    out += cell(row["T_s"]) + "," + cell(row["Ts_over_Ta"]) + "," + cell(row["T_star"]) + ",";
    out += cell(member(row["alpha_phi"], "value")) + "," + cell(member(row["alpha_phi"], "stderr")) + ",";
    out += cell(member(row["alpha_theta"], "value")) + "," + cell(member(row["alpha_theta"], "stderr")) + ",";
    out += cell(row.value("T_star_reference", json())) + "," + cell(row.value("T_over_T_star", json())) + "\n";
  }
  return out;
}

std::string SweepService::alphaSvg(const json& results, const std::string& x_field) {
  const std::vector<std::string> fields = results.at("axes").get<std::vector<std::string>>();
  std::string x = x_field;
  if (x.empty()) x = std::find(fields.begin(), fields.end(), kFeedField) != fields.end() ? kFeedField : fields.at(0);
  PointsPlot plot = linesBy(results, x, [&](const json& row) {
    const json& v = row.at("parameters").at(x);
    return v.is_number() ? v.get<double>() : NAN;
  });
  plot.log_x = true;
  for (const PointsLine& l : plot.lines)
    for (double v : l.x)
      if (!(v > 0)) plot.log_x = false;
  plot.title = "alpha of x_top against " + x;
  plot.x_label = x == kFeedField ? "feed interval T [sqrt(d/g)]" : x;
  plot.y_label = "alpha (S(f) ~ f^alpha), \xC2\xB1 1 standard error";
  return pointsSvg(plot);
}

std::string SweepService::alphaVsRatioSvg(const json& results, const std::string& t_star) {
  const bool own = t_star == "point";
  const char* key = own ? "Ts_over_Ta" : "T_over_T_star";
  PointsPlot plot = linesBy(results, kFeedField, [key](const json& row) {
    const json v = row.value(key, json());
    return v.is_number() ? v.get<double>() : NAN;
  });
  plot.log_x = true;
  plot.y_label = "alpha, \xC2\xB1 1 standard error";
  if (own) {
    plot.title = "alpha of x_top against each point's own T_s / T_a";
    plot.x_label = "T f(w) / T_a with the point's own T_a and f(w) [1] (not the paper's T*)";
    return pointsSvg(plot);
  }
  const std::string T = numberText(results.value("t_star_reference_interval", kTStarReferenceInterval));
  plot.title = "alpha of x_top against T / T* (paper Fig. aTaTs)";
  plot.x_label = "T / T* [1], T* = T_a / f(w) at T = " + T + " of each line";
  // The lines without a T* are not drawn: say which.
  std::string missing;
  for (const json& r : results.value("t_star_references", json::array()))
    if (!r.value("T_star", json()).is_number()) {
      std::string group;
      for (const auto& [field, value] : r.at("parameters").items())
        group += (group.empty() ? "" : ", ") + field + " = " + valueText(value);
      missing += (missing.empty() ? "" : "; ") + (group.empty() ? std::string("the grid") : group);
    }
  for (std::size_t at; (at = missing.find("scene.")) != std::string::npos;) missing.erase(at, 6);
  if (!missing.empty())
    plot.note = (plot.note.empty() ? "" : plot.note + ". ") + "no T* (no finished point at T = " + T + ") for: " + missing;
  // No line has a T*: say why rather than draw an empty frame.
  bool any = false;
  for (const PointsLine& l : plot.lines)
    for (double v : l.x) any = any || std::isfinite(v);
  if (!any) {
    std::vector<std::string> why = {"Nothing to draw: no line has T* = T_a / f(w) from a point at T = " + T + "."};
    for (const json& r : results.value("t_star_references", json::array()))
      if (r.value("message", json()).is_string()) why.push_back(r["message"].get<std::string>());
    why.push_back("Add T = " + T + " to the scene.feed.interval axis, or set t_star_reference_interval to one of its");
    why.push_back("values; ?t_star=point plots against each point's own T_s / T_a.");
    return messageSvg(plot.title, why);
  }
  return pointsSvg(plot);
}

}  // namespace sandpile
