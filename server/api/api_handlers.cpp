// The HTTP API's handlers (api_handlers.h): routing, admission, health and metrics, and the
// job routes (create, list, get, dismiss). A job's outputs are in api_outputs.cpp, sweeps in
// api_sweeps.cpp. No HTTP library here.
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

#include "job_document.h"
#include "job_limits.h"
#include "jobspec.h"
#include "api_storage.h"
#include "api_support.h"
#include "ui_assets.h"

namespace sandpile {

using namespace api_detail;


std::optional<std::string> ApiRequest::param(const std::string& name) const {
  const auto it = query.find(name);
  if (it == query.end()) return std::nullopt;
  return it->second;
}

std::string ApiRequest::header(const std::string& lower_name) const {
  const auto it = headers.find(lower_name);
  return it == headers.end() ? std::string() : it->second;
}


namespace {


json statusDocument(const JobRecord& job) {
  JobDocument document;
  document.jobID = job.id;
  document.status = job.status;
  document.progress = progressPercent(job);
  document.created = job.created;
  document.started = job.started;
  document.finished = job.finished;
  document.updated = job.updated;
  document.message = job.message;
  document.sim_time = job.sim_time;
  if (job.steps_per_second > 0) document.steps_per_second = job.steps_per_second;
  if (job.eta_seconds >= 0) document.eta_seconds = job.eta_seconds;
  return document;  // to_json (job_document.cpp): the status document with its links
}


// The media type of a Content-Type value, lower case, without parameters.
std::string mediaType(const std::string& content_type) {
  std::string type = content_type.substr(0, content_type.find(';'));
  const auto notSpace = [](unsigned char c) { return !std::isspace(c); };
  type.erase(type.begin(), std::find_if(type.begin(), type.end(), notSpace));
  type.erase(std::find_if(type.rbegin(), type.rend(), notSpace).base(), type.end());
  std::transform(type.begin(), type.end(), type.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return type;
}


// Constant-time comparison, so that the token cannot be guessed from response times.
bool sameSecret(const std::string& given, const std::string& secret) {
  unsigned char difference = given.size() == secret.size() ? 0 : 1;
  for (std::size_t i = 0; i < given.size(); ++i)
    difference |= static_cast<unsigned char>(given[i] ^ secret[i % secret.size()]);
  return difference == 0;
}

}  // namespace

ApiHandlers::ApiHandlers(JobStore& store, JobRunner& runner, SweepService& sweeps, ApiOptions options)
    : store_(store), runner_(runner), sweeps_(sweeps), options_(std::move(options)) {}

// Every route once: the path's shape picks the handler by method; a known path with another
// method is a 405 that lists the ones it has (HEAD is GET's).
ApiHandlers::Match ApiHandlers::route(const std::string& method_in, const std::string& path) {
  const std::string method = method_in == "HEAD" ? "GET" : method_in;
  std::vector<std::string> parts;
  if (path.empty() || path[0] != '/') return {};
  for (std::size_t at = 1;;) {
    const std::size_t slash = path.find('/', at);
    parts.push_back(path.substr(at, slash == std::string::npos ? std::string::npos : slash - at));
    if (slash == std::string::npos) break;
    at = slash + 1;
  }
  struct Entry {
    const char* method;
    Handler handler;
  };
  const auto pick = [&](std::initializer_list<Entry> entries, std::string id = "") {
    Match match;
    match.id = std::move(id);
    for (const Entry& e : entries) {
      match.allow += (match.allow.empty() ? "" : ", ") + std::string(e.method);
      if (method == e.method) match.handler = e.handler;
    }
    return match;
  };
  const std::size_t n = parts.size();
  if (ui::isUiPath(path)) return pick({{"GET", &ApiHandlers::uiPage}});
  if (n == 1 && parts[0] == "health") return pick({{"GET", &ApiHandlers::health}});
  if (n == 1 && parts[0] == "metrics") return pick({{"GET", &ApiHandlers::metrics}});
  if (n == 1 && parts[0] == "openapi.yaml") return pick({{"GET", &ApiHandlers::openapiDocument}});
  if (n == 1 && parts[0] == "jobs")
    return pick({{"GET", &ApiHandlers::listJobs}, {"POST", &ApiHandlers::createJob}});
  if (n == 1 && parts[0] == "sweeps")
    return pick({{"GET", &ApiHandlers::listSweeps}, {"POST", &ApiHandlers::createSweep}});
  if (n >= 2 && n <= 3 && !parts[1].empty() && parts[0] == "jobs") {
    if (n == 2)
      return pick({{"GET", &ApiHandlers::getJob}, {"DELETE", &ApiHandlers::dismissJob}}, parts[1]);
    const std::string& leaf = parts[2];
    if (leaf == "results") return pick({{"GET", &ApiHandlers::results}}, parts[1]);
    if (leaf == "outputs") return pick({{"DELETE", &ApiHandlers::deleteOutputs}}, parts[1]);
    if (leaf == "spec") return pick({{"GET", &ApiHandlers::jobSpec}}, parts[1]);
    if (leaf == "series") return pick({{"GET", &ApiHandlers::series}}, parts[1]);
    if (leaf == "spectrum") return pick({{"GET", &ApiHandlers::spectrum}}, parts[1]);
    if (leaf == "spectrum.svg") return pick({{"GET", &ApiHandlers::spectrumPlot}}, parts[1]);
    if (leaf == "series.svg") return pick({{"GET", &ApiHandlers::seriesPlot}}, parts[1]);
    if (leaf == "kinetic-energy") return pick({{"GET", &ApiHandlers::kineticEnergy}}, parts[1]);
    if (leaf == "mode-memory") return pick({{"GET", &ApiHandlers::modeMemory}}, parts[1]);
    if (leaf == "mode-memory-cycles") return pick({{"GET", &ApiHandlers::modeMemoryCycles}}, parts[1]);
    if (leaf == "kinetic-energy.svg") return pick({{"GET", &ApiHandlers::kineticEnergyPlot}}, parts[1]);
  }
  if (n >= 2 && n <= 3 && !parts[1].empty() && parts[0] == "sweeps") {
    if (n == 2)
      return pick({{"GET", &ApiHandlers::getSweep}, {"DELETE", &ApiHandlers::dismissSweep}}, parts[1]);
    const std::string& leaf = parts[2];
    if (leaf == "results") return pick({{"GET", &ApiHandlers::sweepResults}}, parts[1]);
    if (leaf == "alpha.svg") return pick({{"GET", &ApiHandlers::sweepAlphaPlot}}, parts[1]);
    if (leaf == "alpha-vs-ratio.svg") return pick({{"GET", &ApiHandlers::sweepRatioPlot}}, parts[1]);
  }
  return {};
}

bool ApiHandlers::takesBody(const ApiRequest& request) {
  return request.method == "POST" && (request.path == "/jobs" || request.path == "/sweeps");
}

// The Host header's name and port: "name", "name:port", "[v6]" or "[v6]:port", lower case.
bool ApiHandlers::hostAllowed(const std::string& host_in) const {
  if (options_.allowed_hosts.empty()) return true;
  std::string host = host_in;
  std::transform(host.begin(), host.end(), host.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::string name = host, port;
  const std::size_t close = host.rfind(']');
  const std::size_t colon = host.rfind(':');
  if (colon != std::string::npos && (close == std::string::npos || colon > close)) {
    name = host.substr(0, colon);
    port = host.substr(colon + 1);
  }
  if (!port.empty() && options_.bound_port > 0 && port != std::to_string(options_.bound_port)) return false;
  return std::find(options_.allowed_hosts.begin(), options_.allowed_hosts.end(), name) !=
         options_.allowed_hosts.end();
}

// The bearer token: nothing when the request may go on, else the 401's detail.
std::optional<std::string> ApiHandlers::authorizationFailure(const ApiRequest& request) const {
  // The browser view's pages and files hold no data (their script asks with the token).
  if (options_.token.empty() || request.path == "/health" || ui::isUiPath(request.path)) return std::nullopt;
  const std::string header = request.header("authorization");
  if (header.empty()) return "this route needs an Authorization: Bearer token";
  constexpr std::string_view kScheme = "bearer ";
  if (header.size() > kScheme.size()) {
    std::string scheme = header.substr(0, kScheme.size());
    std::transform(scheme.begin(), scheme.end(), scheme.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (scheme == kScheme && sameSecret(header.substr(kScheme.size()), options_.token))
      return std::nullopt;
  }
  return "the bearer token is not valid";
}

std::optional<ApiResponse> ApiHandlers::admit(const ApiRequest& request) const noexcept {
  try {
    // A body announced by the request; it stays unread (and the connection is closed after
    // the answer) unless the route takes one and every check below passes.
    const bool chunked = request.hasHeader("transfer-encoding");
    const bool has_length = request.hasHeader("content-length");
    std::optional<std::int64_t> length;
    if (has_length) length = parseInteger(request.header("content-length"));
    const bool announces_body = chunked || (has_length && (!length || *length > 0));
    const auto refuse = [&](ApiResponse response) {
      if (announces_body) response.close = true;
      return std::optional<ApiResponse>(std::move(response));
    };

    if (options_.token.empty() && !hostAllowed(request.header("host")))
      return refuse(problem(problems::kMisdirected,
                            "Host " + quote(request.header("host")) +
                                " is not a name of this server; without a token it answers only "
                                "requests addressed to the address it is bound to",
                            {{"allowed_hosts", options_.allowed_hosts}}));
    if (const auto failure = authorizationFailure(request)) {
      ApiResponse response = problem(problems::kUnauthorized, *failure);
      response.headers.emplace_back("WWW-Authenticate",
                                    request.hasHeader("authorization")
                                        ? "Bearer realm=\"sandpile\", error=\"invalid_token\""
                                        : "Bearer realm=\"sandpile\"");
      return refuse(std::move(response));
    }
    const Match match = route(request.method, request.path);
    if (match.allow.empty())
      return refuse(problem(problems::kNotFound, "no resource at " + quote(request.path)));
    if (!match.handler) {
      ApiResponse response = problem(problems::kMethodNotAllowed,
                                     quote(request.method) + " is not allowed on " +
                                         quote(request.path) + "; allowed: " + match.allow);
      response.headers.emplace_back("Allow", match.allow);
      return refuse(std::move(response));
    }
    if (!takesBody(request)) {
      if (announces_body)
        return refuse(problem(problems::kBodyNotAllowed,
                              request.method + " " + quote(request.path) +
                                  " takes no request body; it was not read"));
      return std::nullopt;
    }
    // POST: a length we can check before reading, or a chunked body read with the limit.
    if (has_length && !length)
      return refuse(problem(problems::kBadRequest, "Content-Length is not a decimal number"));
    if (!has_length && !chunked)
      return refuse(problem(problems::kLengthRequired,
                            "a " + request.method + " request needs a Content-Length or a chunked body"));
    if (length && static_cast<std::uint64_t>(*length) > options_.max_body_bytes)
      return refuse(problem(problems::kPayloadTooLarge,
                            "the request body is larger than " + std::to_string(options_.max_body_bytes) +
                                " bytes",
                            {{"limit", options_.max_body_bytes}}));
    return std::nullopt;
  } catch (...) {
    ApiResponse response = internalProblem();
    response.close = true;
    return response;
  }
}

ApiResponse ApiHandlers::handle(ApiRequest request) noexcept {
  try {
    if (auto refused = admit(request)) return *refused;
    const Match match = route(request.method, request.path);
    request.id = match.id;
    if (takesBody(request)) {
      if (request.body.size() > options_.max_body_bytes)
        return problem(problems::kPayloadTooLarge,
                       "the request body is larger than " + std::to_string(options_.max_body_bytes) + " bytes",
                       {{"limit", options_.max_body_bytes}});
      if (mediaType(request.header("content-type")) != "application/json") {
        ApiResponse response = problem(problems::kUnsupportedMediaType,
                                       "the request body is sent as application/json, not " +
                                           quote(request.header("content-type")));
        response.headers.emplace_back("Accept-Post", "application/json");
        return response;
      }
    }
    return (this->*match.handler)(request);
  } catch (const StoreError& e) {
    // A write for want of storage (disk full, read-only, I/O error): 507, never a 500.
    if (e.storage) {
      try {
        return storageProblem(e);
      } catch (...) {
      }
    }
    return internalProblem();
  } catch (...) {
    return internalProblem();
  }
}

std::optional<JobRecord> ApiHandlers::findJob(const ApiRequest& request, ApiResponse* notFound) {
  return findRecord(request, "job", notFound, [this](const std::string& id) { return store_.job(id); });
}

// 200 also while degraded: the server serves, and says which storage fails, why and since when.
ApiResponse ApiHandlers::health(const ApiRequest&) {
  return jsonResponse(200, api_storage::healthDocument(runner_.storage()));
}

ApiResponse ApiHandlers::metrics(const ApiRequest&) {
  const auto counts = store_.countsByStatus();
  std::string text =
      "# HELP sandpile_jobs Jobs in the store by status.\n"
      "# TYPE sandpile_jobs gauge\n";
  for (JobStatus status : {JobStatus::Accepted, JobStatus::Running, JobStatus::Successful,
                           JobStatus::Failed, JobStatus::Dismissed}) {
    const auto it = counts.find(status);
    text += std::string("sandpile_jobs{status=\"") + toString(status) + "\"} " +
            std::to_string(it == counts.end() ? 0 : it->second) + "\n";
  }
  text +=
      "# HELP sandpile_simulated_steps_total Time steps simulated by this server process.\n"
      "# TYPE sandpile_simulated_steps_total counter\n"
      "sandpile_simulated_steps_total " +
      std::to_string(runner_.simulatedSteps()) +
      "\n"
      "# HELP sandpile_busy_workers Job workers running a job now.\n"
      "# TYPE sandpile_busy_workers gauge\n"
      "sandpile_busy_workers " +
      std::to_string(runner_.busyWorkers()) + "\n";
  text += api_storage::metricsText(runner_.storage(), store_.diskBytes(), store_.usedBytes(),
                                   runner_.maxStoreBytes());
  ApiResponse response;
  response.content_type = "text/plain; version=0.0.4; charset=utf-8";
  response.body = std::move(text);
  return response;
}

// The server's caps on one job spec, checked before anything is stored: POST /jobs calls it,
// and POST /sweeps checks each child in createSweep. nullopt: within the caps.
std::optional<ApiResponse> ApiHandlers::jobCapProblem(const JobConfig& config) const {
  // The resource caps, from the spec alone (job_limits.h, the cost model of
  // sandpile/cost_model.h): peak particles, particle-steps and peak memory.
  if (auto refused = capRefusal(config, options_.caps))
    return problem(problems::kResourceCap, refused->detail, refused->extra);
  return std::nullopt;
}

std::optional<ApiResponse> ApiHandlers::queueFull(std::int64_t adding) const {
  const auto counts = store_.countsByStatus();
  const auto it = counts.find(JobStatus::Accepted);
  const std::int64_t queued = it == counts.end() ? 0 : static_cast<std::int64_t>(it->second);
  auto refused = queueRefusal(queued, adding, options_.max_queued_jobs);
  if (!refused) return std::nullopt;
  ApiResponse response = problem(problems::kQueueFull, refused->detail, refused->extra);
  response.headers.emplace_back("Retry-After", "60");
  return response;
}

// POST /jobs; the body size and the content type were checked by handle().
ApiResponse ApiHandlers::createJob(const ApiRequest& request) {
  if (auto bad = badIdempotencyKey(request)) return *bad;

  const SpecResult spec = parseJobSpec(request.body);
  if (!spec.ok()) {
    json errors = json::array();
    for (const FieldError& error : spec.errors) errors.push_back(toJson(error));
    // Not JSON at all is a malformed request (400); JSON that is not a valid spec is a
    // semantic error (422).
    if (!json::accept(request.body))
      return problem(problems::kMalformedJson,
                     "the request body is not valid JSON: " + spec.errors.front().value,
                     {{"errors", errors}});
    return problem(problems::kValidation,
                   "the job spec has " + std::to_string(spec.errors.size()) +
                       (spec.errors.size() == 1 ? " error" : " errors") +
                       "; each names its field path, the value given and what is allowed",
                   {{"errors", errors}});
  }

  const JobConfig& config = spec.config;
  if (auto refused = jobCapProblem(config)) return *refused;
  if (auto full = queueFull(1)) return *full;
  if (auto full = storageFull()) return *full;

  const std::string canonical = canonicalJson(config);
  bool created = false;
  const JobRecord job = store_.createJob(canonical, request.header("idempotency-key"), &created);
  runner_.storage().succeeded(StoragePlace::Store);
  if (!created && job.spec_json != canonical)
    return problem(problems::kIdempotencyKeyReused,
                   "Idempotency-Key was used for job " + job.id + " with a different spec",
                   {{"jobID", job.id}});
  if (created) runner_.enqueue(job.id);
  ApiResponse response = jsonResponse(created ? 201 : 200, statusDocument(job));
  response.headers.emplace_back("Location", "/jobs/" + job.id);
  return response;
}

// GET /jobs?status=&limit=&cursor=
ApiResponse ApiHandlers::listJobs(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"status", "limit", "cursor", "sweep"})) return *bad;
  const std::string sweep = request.param("sweep").value_or("");
  if (request.param("sweep") && (!isJobId(sweep) || !store_.sweep(sweep)))
    return problem(problems::kInvalidParameter, "sweep " + quote(sweep) + " is not a sweep of this server",
                   {{"parameter", "sweep"}});
  std::optional<JobStatus> status;
  if (const auto text = request.param("status")) {
    status = parseJobStatus(*text);
    if (!status)
      return problem(problems::kInvalidParameter,
                     "status must be one of accepted, running, successful, failed, "
                     "dismissed, not " + quote(*text),
                     {{"parameter", "status"}});
  }
  int limit = kDefaultLimit;
  std::int64_t after = 0;
  if (auto bad = pageParameters(request, &limit, &after)) return *bad;

  std::vector<JobRecord> jobs = store_.jobs(status, limit + 1, after, sweep);
  const bool more = jobs.size() > static_cast<std::size_t>(limit);
  if (more) jobs.resize(static_cast<std::size_t>(limit));

  json documents = json::array();
  for (const JobRecord& job : jobs) documents.push_back(statusDocument(job));
  std::string query = status ? std::string("status=") + toString(*status) + "&" : "";
  if (!sweep.empty()) query += "sweep=" + sweep + "&";
  query += "limit=" + std::to_string(limit);
  const json links = pageLinks("/jobs?" + query, request, after, more ? jobs.back().seq : -1);
  return jsonResponse(200, {{"jobs", documents}, {"links", links}});
}

ApiResponse ApiHandlers::getJob(const ApiRequest& request) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  return jsonResponse(200, statusDocument(*job));
}

// DELETE /jobs/{id}
ApiResponse ApiHandlers::dismissJob(const ApiRequest& request) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  const auto finalProblem = [](const JobRecord& j) {
    return problem(problems::kJobFinal,
                   std::string("job is already ") + toString(j.status) +
                       "; only accepted or running jobs can be dismissed",
                   {{"job_status", toString(j.status)}});
  };
  if (isFinal(job->status)) return finalProblem(*job);
  if (!runner_.dismiss(request.id)) {
    const auto now = store_.job(request.id);
    if (!now) return problem(problems::kNotFound, "no job " + request.id);
    return finalProblem(*now);  // it finished meanwhile
  }
  const auto now = store_.job(request.id);
  if (!now) return problem(problems::kNotFound, "no job " + request.id);
  return jsonResponse(200, statusDocument(*now));
}

}  // namespace sandpile
