#include "job_document.h"

#include <cmath>
#include <stdexcept>
#include <string_view>

namespace sandpile {

using json = nlohmann::json;

const char* toString(JobStatus status) {
  switch (status) {
    case JobStatus::Accepted: return "accepted";
    case JobStatus::Running: return "running";
    case JobStatus::Successful: return "successful";
    case JobStatus::Failed: return "failed";
    case JobStatus::Dismissed: return "dismissed";
  }
  return "invalid";
}

std::optional<JobStatus> parseJobStatus(const std::string& text) {
  for (JobStatus s : {JobStatus::Accepted, JobStatus::Running, JobStatus::Successful,
                      JobStatus::Failed, JobStatus::Dismissed})
    if (text == toString(s)) return s;
  return std::nullopt;
}

bool isFinal(JobStatus status) {
  return status == JobStatus::Successful || status == JobStatus::Failed ||
         status == JobStatus::Dismissed;
}

namespace {

json timeOrNull(const std::string& t) { return t.empty() ? json(nullptr) : json(t); }

json numberOrNull(const std::optional<double>& x) {
  return x && std::isfinite(*x) ? json(*x) : json(nullptr);
}

json link(const std::string& rel, const std::string& href, const std::string& type,
          const std::string& title) {
  return {{"rel", rel}, {"href", href}, {"type", type}, {"title", title}};
}

std::string timeFrom(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? std::string() : it->get<std::string>();
}

std::optional<double> numberFrom(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return std::nullopt;
  return it->get<double>();
}

std::string textOf(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return "";
  if (it->is_string()) return it->get<std::string>();
  if (it->is_null()) return "";
  return it->dump();
}

}  // namespace

void to_json(json& j, const JobDocument& d) {
  const std::string self = "/jobs/" + d.jobID;
  j = {
      {"type", "process"},
      {"processID", "sandpile"},
      {"jobID", d.jobID},
      {"status", toString(d.status)},
      {"progress", d.progress},
      {"created", timeOrNull(d.created)},
      {"started", timeOrNull(d.started)},
      {"finished", timeOrNull(d.finished)},
      {"updated", timeOrNull(d.updated)},
      {"message", d.message},
      {"sim_time", numberOrNull(d.sim_time)},
      {"steps_per_second", numberOrNull(d.steps_per_second)},
      {"eta_seconds", numberOrNull(d.eta_seconds)},
      {"links", json::array({link("self", self, "application/json", "this job's status"),
                             link("results", self + "/results", "application/json",
                                  "results.json of the job"),
                             link("series", self + "/series", "text/csv",
                                  "sampled time series"),
                             link("spectrum", self + "/spectrum", "text/csv",
                                  "averaged periodograms and fits"),
                             link("spec", self + "/spec", "application/json",
                                  "the job spec as the server holds it, every default filled in"),
                             link("spectrum-plot", self + "/spectrum.svg", "image/svg+xml",
                                  "S(f) of x_top on log-log axes with its fit and alpha"),
                             link("series-plot", self + "/series.svg?channel=x_top", "image/svg+xml",
                                  "x_top against time (other channels: ?channel=k_l, ...)")})},
  };
}

void from_json(const json& j, JobDocument& d) {
  d.jobID = j.at("jobID").get<std::string>();
  const std::string status = j.at("status").get<std::string>();
  const auto parsed = parseJobStatus(status);
  if (!parsed) throw std::invalid_argument("unknown job status '" + status + "'");
  d.status = *parsed;
  d.progress = j.at("progress").get<int>();
  d.created = timeFrom(j, "created");
  d.started = timeFrom(j, "started");
  d.finished = timeFrom(j, "finished");
  d.updated = timeFrom(j, "updated");
  d.message = j.contains("message") && j.at("message").is_string() ? j.at("message").get<std::string>() : "";
  d.sim_time = numberFrom(j, "sim_time");
  d.steps_per_second = numberFrom(j, "steps_per_second");
  d.eta_seconds = numberFrom(j, "eta_seconds");
}

ProblemDocument parseProblem(const json& j) {
  ProblemDocument p;
  if (!j.is_object()) return p;
  p.type = textOf(j, "type");
  p.title = textOf(j, "title");
  p.detail = textOf(j, "detail");
  if (j.contains("status") && j.at("status").is_number_integer()) p.status = j.at("status").get<int>();
  if (j.contains("errors") && j.at("errors").is_array())
    for (const json& e : j.at("errors"))
      if (e.is_object()) p.errors.push_back({textOf(e, "path"), textOf(e, "value"), textOf(e, "allowed")});
  return p;
}

std::string describeProblem(const ProblemDocument& p) {
  std::string text = p.title.empty() ? "error" : p.title;
  if (p.status) text += " (" + std::to_string(p.status) + ")";
  if (!p.detail.empty()) text += ": " + p.detail;
  constexpr std::string_view kUnknown = "unknown field";
  for (const FieldProblem& e : p.errors) {
    const std::string path = e.path.empty() ? std::string("(spec)") : e.path;
    if (e.allowed.rfind(kUnknown, 0) == 0)  // "unknown field; did you mean ...? allowed keys: ..."
      text += "\n  " + path + ": unknown field (value " + e.value + ")" + e.allowed.substr(kUnknown.size());
    else if (!e.value.empty() && p.detail.find(e.value) != std::string::npos)  // said once, in the detail
      text += "\n  " + path + ": allowed " + e.allowed;
    else
      text += "\n  " + path + ": value " + e.value + "; allowed " + e.allowed;
  }
  return text;
}

}  // namespace sandpile
