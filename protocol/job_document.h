// The request/response types of the HTTP API (api/openapi.yaml) shared by the server and the
// client: the job status (OGC API - Processes statusInfo), the status document, and the
// RFC 9457 problem document. Only nlohmann::json here: no store, no HTTP library.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sandpile {

enum class JobStatus { Accepted, Running, Successful, Failed, Dismissed };
const char* toString(JobStatus status);                 // "accepted", "running", ...
std::optional<JobStatus> parseJobStatus(const std::string& text);
// successful, failed or dismissed: a state that never changes.
bool isFinal(JobStatus status);

// A job's status document (GET /jobs/{id}). Times are RFC 3339 UTC, "" when not yet (null in
// JSON); the optional numbers are null in JSON when unknown.
struct JobDocument {
  std::string jobID;
  JobStatus status = JobStatus::Accepted;
  int progress = 0;                          // 0..100
  std::string created, started, finished, updated;
  std::string message;
  std::optional<double> sim_time;            // simulated time reached [sqrt(d/g)]
  std::optional<double> steps_per_second;    // recent speed
  std::optional<double> eta_seconds;         // estimated seconds to finish
};

// The status document with type, processID and the links (self, results, series, spectrum, spec, and the
// plots spectrum-plot and series-plot).
void to_json(nlohmann::json& j, const JobDocument& document);
// Throws nlohmann::json::exception (or std::invalid_argument for an unknown status) when a
// member is missing or of the wrong type.
void from_json(const nlohmann::json& j, JobDocument& document);

// One error of an invalid job spec: the field path, the value given, what is allowed.
struct FieldProblem {
  std::string path, value, allowed;
};

// An RFC 9457 problem document (application/problem+json).
struct ProblemDocument {
  std::string type, title, detail;
  int status = 0;
  std::vector<FieldProblem> errors;  // for an invalid spec
};

// Lenient: members missing or of another type are left empty.
ProblemDocument parseProblem(const nlohmann::json& j);
// "title (status): detail" and one line per field error: "path: value V; allowed A".
std::string describeProblem(const ProblemDocument& problem);

}  // namespace sandpile
