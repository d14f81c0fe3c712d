// The API handlers of sweeps (api_handlers.h): create, list, get, dismiss, the pooled results
// and their plots.
#include "api_handlers.h"


#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "job_limits.h"
#include "jobspec.h"
#include "sweep.h"
#include "sandpile/number_text.h"
#include "api_support.h"

namespace sandpile {

using namespace api_detail;

namespace {


// The outputs worker did not deliver a sweep's table in time (or failed): a 503 to retry.
ApiResponse sweepOutputsPending(const SweepRecord& sweep) {
  ApiResponse response = problem(problems::kOverloaded,
                                 "the results of sweep " + sweep.id +
                                     " are still being computed by the server; retry shortly",
                                 {{"retry_after", 5}});
  response.headers.emplace_back("Retry-After", "5");
  return response;
}

}  // namespace

std::optional<SweepRecord> ApiHandlers::findSweep(const ApiRequest& request, ApiResponse* notFound) {
  return findRecord(request, "sweep", notFound, [this](const std::string& id) { return store_.sweep(id); });
}

// POST /sweeps[?dry_run=true]: the whole grid is validated and costed before anything is
// stored; a dry run answers the plan and its estimate and stores nothing.
ApiResponse ApiHandlers::createSweep(const ApiRequest& request) {
  if (auto bad = badIdempotencyKey(request)) return *bad;
  if (auto bad = repeatedParameter(request, {"dry_run"})) return *bad;
  const std::string dry = request.param("dry_run").value_or("false");
  if (dry != "true" && dry != "false")
    return problem(problems::kInvalidParameter, "dry_run must be true or false, not " + quote(dry),
                   {{"parameter", "dry_run"}});
  json document;
  FieldError unreadable;
  bool malformed = false;
  if (!parseSweepRequest(request.body, document, unreadable, malformed)) {
    const json errors = json::array({toJson(unreadable)});
    if (malformed)
      return problem(problems::kMalformedJson, "the request body is not valid JSON: " + unreadable.value,
                     {{"errors", errors}});
    return problem(problems::kSweepValidation, "the sweep request cannot be read: " + unreadable.value,
                   {{"errors", errors}});
  }
  const SweepPlanResult planned = planSweep(document);
  if (!planned.ok()) {
    json errors = json::array();
    for (const FieldError& error : planned.errors) errors.push_back(toJson(error));
    return problem(problems::kSweepValidation,
                   "the sweep has " + std::to_string(planned.errors.size()) +
                       (planned.errors.size() == 1 ? " error" : " errors") +
                       "; nothing was queued. Each names its field path (grid values as "
                       "grid[i].values[j]), the value given and what is allowed",
                   {{"errors", errors}});
  }
  const SweepPlan& plan = planned.plan;
  // Every child within the per-job caps (replicas differ only in their seeds: one per point).
  for (const SweepChild& c : plan.children) {
    if (c.replica != plan.replica_offset) continue;
    const std::string point = "grid point " + dumpJson(plan.points.at(static_cast<std::size_t>(c.point))) + ": ";
    if (auto refused = capRefusal(c.config, options_.caps, point))
      return problem(problems::kResourceCap, refused->detail, refused->extra);
  }
  const json estimate = sweeps_.estimate(plan);
  const double hours = estimate.value("cpu_hours", 0.0);
  if (!(hours <= sweeps_.options().max_cpu_hours))
    return problem(problems::kResourceCap,
                   "the sweep's estimated cost is " + numberText(hours) + " CPU hours (" +
                       numberText(estimate.value("particle_steps", 0.0)) + " particle-steps in " +
                       std::to_string(plan.children.size()) + " jobs at " +
                       numberText(estimate.value("rate", 0.0)) + " particle-steps/s), over the cap of " +
                       numberText(sweeps_.options().max_cpu_hours) +
                       " CPU hours; nothing was queued. Fewer replicas, points or a shorter run.duration "
                       "bring it down, or run it on SLURM (executor \"external\") on a server with a higher "
                       "--max-sweep-cpu-hours",
                   {{"sweep_estimate", estimate}, {"cap_cpu_hours", sweeps_.options().max_cpu_hours}});
  if (dry != "true") {
    if (auto full = queueFull(static_cast<std::int64_t>(plan.children.size()))) return *full;
    if (auto full = storageFull()) return *full;
  }
  if (dry == "true")
    return jsonResponse(200, {{"dry_run", true},
                              {"estimate", estimate},
                              {"points", plan.points},
                              {"children", plan.children.size()},
                              {"request", plan.request}});
  bool created = false;
  const SweepRecord sweep = sweeps_.submit(plan, estimate, request.header("idempotency-key"), &created);
  if (!created && sweep.request_json != plan.request.dump())
    return problem(problems::kIdempotencyKeyReused,
                   "Idempotency-Key was used for sweep " + sweep.id + " with a different request",
                   {{"sweepID", sweep.id}});
  ApiResponse response = jsonResponse(created ? 201 : 200, sweeps_.status(sweep));
  response.headers.emplace_back("Location", "/sweeps/" + sweep.id);
  return response;
}

// GET /sweeps?limit=&cursor=
ApiResponse ApiHandlers::listSweeps(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"limit", "cursor"})) return *bad;
  int limit = kDefaultLimit;
  std::int64_t after = 0;
  if (auto bad = pageParameters(request, &limit, &after)) return *bad;
  std::vector<SweepRecord> list = store_.sweeps(limit + 1, after);
  const bool more = list.size() > static_cast<std::size_t>(limit);
  if (more) list.resize(static_cast<std::size_t>(limit));
  json documents = json::array();
  for (const SweepRecord& sw : list) documents.push_back(sweeps_.status(sw));
  const json links =
      pageLinks("/sweeps?limit=" + std::to_string(limit), request, after, more ? list.back().seq : -1);
  return jsonResponse(200, {{"sweeps", documents}, {"links", links}});
}

ApiResponse ApiHandlers::getSweep(const ApiRequest& request) {
  ApiResponse notFound;
  const auto sweep = findSweep(request, &notFound);
  if (!sweep) return notFound;
  return jsonResponse(200, sweeps_.status(*sweep));
}

// DELETE /sweeps/{id}: every child not yet finished is dismissed; finished ones keep their
// results (and the sweep's results table keeps their rows).
ApiResponse ApiHandlers::dismissSweep(const ApiRequest& request) {
  ApiResponse notFound;
  const auto sweep = findSweep(request, &notFound);
  if (!sweep) return notFound;
  const json before = sweeps_.status(*sweep);
  const std::string status = before.value("status", "");
  if (status == "successful" || status == "failed" || status == "dismissed")
    return problem(problems::kJobFinal,
                   "sweep is already " + status + "; only a sweep with children still accepted or running can be dismissed",
                   {{"sweep_status", status}});
  const int dismissed = sweeps_.dismiss(*sweep);
  json document = sweeps_.status(*store_.sweep(sweep->id));
  document["children_dismissed"] = dismissed;
  return jsonResponse(200, document);
}

// GET /sweeps/{id}/results?format=csv|json&units=
ApiResponse ApiHandlers::sweepResults(const ApiRequest& request) {
  std::string format;
  bool units = true;
  if (auto bad = tableParameters(request, {"format", "units"}, &format, &units)) return *bad;
  ApiResponse notFound;
  const auto sweep = findSweep(request, &notFound);
  if (!sweep) return notFound;
  const auto outputs = sweeps_.outputs(*sweep);
  if (!outputs) return sweepOutputsPending(*sweep);
  if (format == "json") return jsonResponse(200, outputs->results);
  ApiResponse response;
  response.content_type = "text/csv; charset=utf-8";
  response.body = units ? outputs->results_csv : withoutCommentLines(outputs->results_csv);
  return response;
}

// GET /sweeps/{id}/alpha.svg?x=field
ApiResponse ApiHandlers::sweepAlphaPlot(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"x"})) return *bad;
  ApiResponse notFound;
  const auto sweep = findSweep(request, &notFound);
  if (!sweep) return notFound;
  const auto outputs = sweeps_.outputs(*sweep);
  if (!outputs) return sweepOutputsPending(*sweep);
  const json& results = outputs->results;
  const std::string x = request.param("x").value_or("");
  const auto axes = results.at("axes").get<std::vector<std::string>>();
  if (!x.empty() && std::find(axes.begin(), axes.end(), x) == axes.end())
    return problem(problems::kInvalidParameter,
                   "x must be one of the sweep's axes (" + joined(axes, ", ") + "), not " + quote(x),
                   {{"parameter", "x"}, {"available", axes}});
  // The default axis was drawn by the outputs worker; another one is drawn from its table.
  return svgResponse(x.empty() ? outputs->alpha_svg : SweepService::alphaSvg(results, x));
}

// GET /sweeps/{id}/alpha-vs-ratio.svg?t_star=reference|point: alpha against the paper's
// T / T* (T* from each line's point at the reference interval), or against each point's own
// T_s / T_a.
ApiResponse ApiHandlers::sweepRatioPlot(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"t_star"})) return *bad;
  const std::string t_star = request.param("t_star").value_or("reference");
  if (t_star != "reference" && t_star != "point")
    return problem(problems::kInvalidParameter,
                   "t_star must be reference (the paper's T* = T_a / f(w) at the sweep's "
                   "t_star_reference_interval) or point (each point's own T_s / T_a), not " + quote(t_star),
                   {{"parameter", "t_star"}});
  ApiResponse notFound;
  const auto sweep = findSweep(request, &notFound);
  if (!sweep) return notFound;
  const auto outputs = sweeps_.outputs(*sweep);
  if (!outputs) return sweepOutputsPending(*sweep);
  // The paper's plot was drawn by the outputs worker; the other one is drawn from its table.
  return svgResponse(t_star == "reference" ? outputs->ratio_svg : SweepService::alphaVsRatioSvg(outputs->results, t_star));
}

}  // namespace sandpile
