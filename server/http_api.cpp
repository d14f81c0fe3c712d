// The HTTP API (api/openapi.yaml). cpp-httplib lives in this file alone, and only in the
// adapter at the bottom: the handlers are plain ApiRequest -> ApiResponse functions that do
// not throw (each runs behind a catch-all that answers a 500 problem without the exception's
// text). Every error is an RFC 9457 problem document (application/problem+json) whose type is
// kProblemBase + a slug listed in the OpenAPI document.
//
// Debian's cpp-httplib is a compiled library, so its CPPHTTPLIB_* macros are fixed; the limits
// here are set at run time: the thread pool (new_task_queue), the body size (checked by us
// while reading, which also covers chunked uploads that set_payload_max_length does not) and
// the timeouts.
#include "http_api.h"

#include <httplib.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "job_document.h"
#include "job_limits.h"
#include "job_results.h"
#include "jobspec.h"
#include "svg_plot.h"
#include "sweep.h"
#include "sweep_service.h"
#include "sandpile/number_text.h"

namespace sandpile {
namespace {

using json = nlohmann::json;

constexpr std::string_view kProblemBase = "https://sandpile.example/problems/";
constexpr int kDefaultLimit = 20;
constexpr int kMaxLimit = 100;
constexpr std::size_t kMaxIdempotencyKey = 255;
constexpr std::size_t kSeriesChunkBytes = 64 * 1024;

// ---- Plain requests and responses -------------------------------------------------------

struct ApiRequest {
  std::string path;                               // decoded path, without the query
  std::string id;                                 // the {id} path parameter, when the route has one
  std::multimap<std::string, std::string> query;  // decoded query parameters
  std::string idempotency_key;
  bool has_idempotency_key = false;
  std::string body;

  std::size_t count(const std::string& name) const { return query.count(name); }
  std::optional<std::string> param(const std::string& name) const {
    const auto it = query.find(name);
    if (it == query.end()) return std::nullopt;
    return it->second;
  }
};

// Writes a piece of a streamed body; false when the client is gone.
using ChunkWriter = std::function<bool(const char* data, std::size_t size)>;

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  // When set, the body is produced by stream() after the headers, sent chunked; it returns
  // false (the connection is then cut) when it could not finish.
  std::function<bool(const ChunkWriter&)> stream;
};

// JSON text that never throws on bad UTF-8 (values quoted from requests are replaced).
std::string dumpJson(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

ApiResponse svgResponse(std::string svg) {
  ApiResponse response;
  response.content_type = "image/svg+xml";
  response.body = std::move(svg);
  return response;
}

ApiResponse jsonResponse(int status, const json& document) {
  ApiResponse response;
  response.status = status;
  response.body = dumpJson(document);
  return response;
}

// ---- Problems (RFC 9457) ----------------------------------------------------------------

struct ProblemKind {
  int status;
  std::string_view slug;
  std::string_view title;
};

// Every problem type of the API, listed in api/openapi.yaml (components.schemas.Problem).
namespace problems {
constexpr ProblemKind kMalformedJson{400, "malformed-json", "Malformed JSON"};
constexpr ProblemKind kInvalidParameter{400, "invalid-parameter", "Invalid request parameter"};
constexpr ProblemKind kBadRequest{400, "bad-request", "Bad request"};
constexpr ProblemKind kUnauthorized{401, "unauthorized", "Unauthorized"};
constexpr ProblemKind kNotFound{404, "not-found", "Not found"};
constexpr ProblemKind kMethodNotAllowed{405, "method-not-allowed", "Method not allowed"};
constexpr ProblemKind kJobNotReady{409, "job-not-ready", "Job not finished"};
constexpr ProblemKind kJobFailed{409, "job-failed", "Job failed"};
constexpr ProblemKind kJobDismissed{409, "job-dismissed", "Job dismissed"};
constexpr ProblemKind kJobFinal{409, "job-final", "Job already finished"};
constexpr ProblemKind kLengthRequired{411, "length-required", "Length required"};
constexpr ProblemKind kPayloadTooLarge{413, "payload-too-large", "Request body too large"};
constexpr ProblemKind kUriTooLong{414, "uri-too-long", "Request URI too long"};
constexpr ProblemKind kUnsupportedMediaType{415, "unsupported-media-type",
                                            "Unsupported media type"};
constexpr ProblemKind kValidation{422, "validation", "Invalid job spec"};
constexpr ProblemKind kSweepValidation{422, "sweep-validation", "Invalid sweep request"};
constexpr ProblemKind kResourceCap{422, "resource-cap", "Job exceeds the resource cap"};
constexpr ProblemKind kIdempotencyKeyReused{422, "idempotency-key-reused",
                                            "Idempotency key reused with another spec"};
constexpr ProblemKind kQueueFull{503, "queue-full", "Too many queued jobs"};
constexpr ProblemKind kInternal{500, "internal", "Internal server error"};
}  // namespace problems

json problemDocument(const ProblemKind& kind, const std::string& detail) {
  return {{"type", std::string(kProblemBase) + std::string(kind.slug)},
          {"title", kind.title},
          {"status", kind.status},
          {"detail", detail}};
}

// extra: members added to the problem (e.g. "errors"); instance is the request path.
ApiResponse problem(const ProblemKind& kind, const std::string& detail,
                    const json& extra = json::object()) {
  json document = problemDocument(kind, detail);
  for (const auto& [key, value] : extra.items()) document[key] = value;
  ApiResponse response = jsonResponse(kind.status, document);
  response.content_type = "application/problem+json";
  return response;
}

// The last resort: written by hand so that it cannot fail.
ApiResponse internalProblem() {
  ApiResponse response;
  response.status = 500;
  response.content_type = "application/problem+json";
  response.body = "{\"type\":\"" + std::string(kProblemBase) +
                  "internal\",\"title\":\"Internal server error\",\"status\":500,"
                  "\"detail\":\"the server could not complete the request\"}";
  return response;
}

// Runs a handler; whatever it throws becomes a 500 problem that names nothing of it.
template <class Handler>
ApiResponse guarded(Handler&& handler) noexcept {
  try {
    return handler();
  } catch (...) {
    return internalProblem();
  }
}

// Text from a request quoted in a detail: cut short.
std::string quote(const std::string& text) {
  constexpr std::size_t kMax = 64;
  return "'" + (text.size() > kMax ? text.substr(0, kMax) + "..." : text) + "'";
}

std::string joined(const std::vector<std::string>& items, std::string_view separator) {
  std::string text;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) text += separator;
    text += items[i];
  }
  return text;
}

// ---- Status documents (OGC API - Processes statusInfo) ------------------------------------

bool isJobId(const std::string& id) {
  return id.size() == 32 && std::all_of(id.begin(), id.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

json link(const std::string& rel, const std::string& href, const std::string& type,
          const std::string& title) {
  return {{"rel", rel}, {"href", href}, {"type", type}, {"title", title}};
}

// A list page's links: self (with the cursor it was asked with, if any) and, when there are
// more, next (the cursor after the last record's seq; next_seq < 0 when there are none).
json pageLinks(const std::string& base, const ApiRequest& request, std::int64_t after,
               std::int64_t next_seq) {
  json links = json::array(
      {link("self", base + (request.param("cursor") ? "&cursor=" + std::to_string(after) : ""),
            "application/json", "this page")});
  if (next_seq >= 0)
    links.push_back(link("next", base + "&cursor=" + std::to_string(next_seq), "application/json",
                         "the next page"));
  return links;
}

// 0..100, rounded down while the job runs so that 100 means done.
int progressPercent(const JobRecord& job) {
  if (job.status == JobStatus::Successful) return 100;
  const double p = std::isfinite(job.progress) ? job.progress : 0.0;
  return static_cast<int>(std::clamp(std::floor(p), 0.0, 100.0));
}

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

// Why a job has no outputs yet (or never will).
ApiResponse notSuccessfulProblem(const JobRecord& job) {
  const json extra = {{"job_status", toString(job.status)}};
  switch (job.status) {
    case JobStatus::Accepted:
      return problem(problems::kJobNotReady, "job is accepted (queued, not started yet)", extra);
    case JobStatus::Running:
      return problem(problems::kJobNotReady,
                     "job is running (" + std::to_string(progressPercent(job)) + " %)", extra);
    case JobStatus::Failed:
      return problem(problems::kJobFailed,
                     "job failed: " + (job.message.empty() ? "(no message)" : job.message), extra);
    case JobStatus::Dismissed:
      return problem(problems::kJobDismissed, "job was dismissed; it has no outputs", extra);
    case JobStatus::Successful:
      break;
  }
  return internalProblem();
}

// ---- Query parameters ---------------------------------------------------------------------

// A strict decimal integer (no sign, no spaces, no leading '+').
std::optional<std::int64_t> parseInteger(const std::string& text) {
  if (text.empty() || text.size() > 18 ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  std::int64_t value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (result.ec != std::errc() || result.ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

// A parameter given twice is ambiguous: reject it.
std::optional<ApiResponse> repeatedParameter(const ApiRequest& request,
                                             std::initializer_list<const char*> names) {
  for (const char* name : names) {
    if (request.count(name) > 1)
      return problem(problems::kInvalidParameter,
                     std::string("query parameter '") + name + "' given more than once",
                     {{"parameter", name}});
  }
  return std::nullopt;
}

// limit (1..kMaxLimit) and cursor (a seq this server gave out) of a list route.
std::optional<ApiResponse> pageParameters(const ApiRequest& request, int* limit, std::int64_t* after) {
  if (const auto text = request.param("limit")) {
    const auto value = parseInteger(*text);
    if (!value || *value < 1 || *value > kMaxLimit)
      return problem(problems::kInvalidParameter,
                     "limit must be an integer from 1 to " + std::to_string(kMaxLimit) + ", not " +
                         quote(*text),
                     {{"parameter", "limit"}});
    *limit = static_cast<int>(*value);
  }
  if (const auto text = request.param("cursor")) {
    const auto value = parseInteger(*text);
    if (!value)
      return problem(problems::kInvalidParameter,
                     "cursor " + quote(*text) + " is not one this server gave out",
                     {{"parameter", "cursor"}});
    *after = *value;
  }
  return std::nullopt;
}

std::optional<std::string> formatParameter(const ApiRequest& request, std::string* format) {
  *format = request.param("format").value_or("csv");
  if (*format == "csv" || *format == "json") return std::nullopt;
  return "format must be csv or json, not " + quote(*format);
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

// ---- Series as CSV ------------------------------------------------------------------------

// Thrown from inside readSeries' callback to stop it when the client has gone.
struct ClientGone {};


}  // namespace

// ---- The handlers ---------------------------------------------------------------------------

struct HttpApi::Impl {
  Impl(JobStore& s, JobRunner& r, ServerOptions o)
      : store(s), runner(r), options(std::move(o)), sweeps(s, r, options.sweeps) {}

  JobStore& store;
  JobRunner& runner;
  ServerOptions options;
  SweepService sweeps;
  httplib::Server server;
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> in_run{false};
  std::thread::id run_thread;  // set by run() before in_run

  // The record of a request's {id} (a job or a sweep, both 32 hex characters), or the 404
  // problem to answer.
  template <class Lookup>
  static auto findRecord(const ApiRequest& request, const std::string& kind, ApiResponse* notFound,
                         Lookup lookup) -> decltype(lookup(request.id)) {
    if (!isJobId(request.id)) {
      *notFound = problem(problems::kNotFound,
                          "no " + kind + " " + quote(request.id) + ": " + kind +
                              " ids are 32 lowercase hexadecimal characters");
      return std::nullopt;
    }
    auto record = lookup(request.id);
    if (!record) *notFound = problem(problems::kNotFound, "no " + kind + " " + request.id);
    return record;
  }
  std::optional<JobRecord> findJob(const ApiRequest& request, ApiResponse* notFound) {
    return findRecord(request, "job", notFound, [this](const std::string& id) { return store.job(id); });
  }

  ApiResponse health(const ApiRequest&) { return jsonResponse(200, {{"status", "ok"}}); }

  ApiResponse metrics(const ApiRequest&) {
    const auto counts = store.countsByStatus();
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
        std::to_string(runner.simulatedSteps()) +
        "\n"
        "# HELP sandpile_busy_workers Job workers running a job now.\n"
        "# TYPE sandpile_busy_workers gauge\n"
        "sandpile_busy_workers " +
        std::to_string(runner.busyWorkers()) + "\n";
    ApiResponse response;
    response.content_type = "text/plain; version=0.0.4; charset=utf-8";
    response.body = std::move(text);
    return response;
  }

  // 503 + Retry-After when `adding` more jobs would pass --max-queued-jobs accepted jobs.
  std::optional<ApiResponse> queueFull(std::int64_t adding) {
    const auto counts = store.countsByStatus();
    const auto it = counts.find(JobStatus::Accepted);
    const std::int64_t queued = it == counts.end() ? 0 : static_cast<std::int64_t>(it->second);
    auto refused = queueRefusal(queued, adding, options.max_queued_jobs);
    if (!refused) return std::nullopt;
    ApiResponse response = problem(problems::kQueueFull, refused->detail, refused->extra);
    response.headers.emplace_back("Retry-After", "60");
    return response;
  }

  static std::optional<ApiResponse> badIdempotencyKey(const ApiRequest& request) {
    if (request.has_idempotency_key &&
        (request.idempotency_key.empty() || request.idempotency_key.size() > kMaxIdempotencyKey ||
         !std::all_of(request.idempotency_key.begin(), request.idempotency_key.end(),
                      [](char c) { return c >= 0x20 && c <= 0x7e; })))
      return problem(problems::kInvalidParameter,
                     "Idempotency-Key must be 1 to 255 printable ASCII characters",
                     {{"parameter", "Idempotency-Key"}});
    return std::nullopt;
  }

  // POST /jobs; the content type and the body size are checked by the adapter.
  ApiResponse createJob(const ApiRequest& request) {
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

    // The resource caps and the queue bound, from the spec alone (job_limits.h).
    const JobConfig& config = spec.config;
    if (auto refused = capRefusal(config, options.caps())) return problem(problems::kResourceCap, refused->detail, refused->extra);
    if (auto full = queueFull(1)) return *full;

    const std::string canonical = canonicalJson(config);
    bool created = false;
    const JobRecord job = store.createJob(canonical, request.idempotency_key, &created);
    if (!created && job.spec_json != canonical)
      return problem(problems::kIdempotencyKeyReused,
                     "Idempotency-Key was used for job " + job.id + " with a different spec",
                     {{"jobID", job.id}});
    if (created) runner.enqueue(job.id);
    ApiResponse response = jsonResponse(created ? 201 : 200, statusDocument(job));
    response.headers.emplace_back("Location", "/jobs/" + job.id);
    return response;
  }

  // GET /jobs?status=&limit=&cursor=
  ApiResponse listJobs(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"status", "limit", "cursor", "sweep"})) return *bad;
    const std::string sweep = request.param("sweep").value_or("");
    if (request.param("sweep") && (!isJobId(sweep) || !store.sweep(sweep)))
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

    std::vector<JobRecord> jobs = store.jobs(status, limit + 1, after, sweep);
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

  ApiResponse getJob(const ApiRequest& request) {
    ApiResponse notFound;
    const auto job = findJob(request, &notFound);
    if (!job) return notFound;
    return jsonResponse(200, statusDocument(*job));
  }

  // DELETE /jobs/{id}
  ApiResponse dismissJob(const ApiRequest& request) {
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
    if (!runner.dismiss(request.id)) {
      const auto now = store.job(request.id);
      if (!now) return problem(problems::kNotFound, "no job " + request.id);
      return finalProblem(*now);  // it finished meanwhile
    }
    const auto now = store.job(request.id);
    if (!now) return problem(problems::kNotFound, "no job " + request.id);
    return jsonResponse(200, statusDocument(*now));
  }

  // GET /jobs/{id}/results
  ApiResponse results(const ApiRequest& request) {
    ApiResponse notFound;
    const auto job = findJob(request, &notFound);
    if (!job) return notFound;
    if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
    auto text = store.results(request.id);
    if (!text) return problem(problems::kNotFound, "job " + request.id + " has no results");
    ApiResponse response;
    response.body = std::move(*text);
    return response;
  }

  // GET /jobs/{id}/series?channels=&format=
  ApiResponse series(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"channels", "format"})) return *bad;
    std::string format;
    if (auto bad = formatParameter(request, &format))
      return problem(problems::kInvalidParameter, *bad, {{"parameter", "format"}});
    ApiResponse notFound;
    const auto job = findJob(request, &notFound);
    if (!job) return notFound;
    if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);

    const auto columns = store.seriesColumns(request.id);
    if (columns.empty())
      return problem(problems::kNotFound, "job " + request.id + " has no series stored");
    std::vector<std::string> available;
    for (const auto& column : columns) available.push_back(column.first);

    std::vector<std::string> names;
    if (const auto channels = request.param("channels")) {
      std::vector<std::string> unknown;
      std::size_t start = 0;
      while (true) {
        const std::size_t comma = channels->find(',', start);
        std::string name = channels->substr(start, comma == std::string::npos ? std::string::npos
                                                                             : comma - start);
        if (std::find(available.begin(), available.end(), name) == available.end())
          unknown.push_back(quote(name));
        else
          names.push_back(std::move(name));
        if (comma == std::string::npos) break;
        start = comma + 1;
      }
      if (!unknown.empty())
        return problem(problems::kInvalidParameter,
                       "unknown channel" + std::string(unknown.size() == 1 ? " " : "s ") +
                           joined(unknown, ", ") + "; available: " + joined(available, ", "),
                       {{"parameter", "channels"}, {"available", available}});
    } else {
      names = available;
    }
    std::vector<std::string> units;
    for (const std::string& name : names)
      for (const auto& column : columns)
        if (column.first == name) units.push_back(column.second);

    if (format == "json") return seriesJson(request.id, names, units);

    // CSV, streamed block by block from the store: never the whole body in memory.
    const std::string head = seriesCsvHeader(names, units);
    ApiResponse response;
    response.content_type = "text/csv; charset=utf-8";
    response.stream = [&store = store, id = request.id, names, head](const ChunkWriter& write) {
      std::string buffer = head;
      buffer.reserve(kSeriesChunkBytes + 4096);
      try {
        store.readSeries(id, names, [&](std::size_t, const std::vector<std::vector<double>>& block) {
          const std::size_t rows = block.empty() ? 0 : block.front().size();
          for (std::size_t row = 0; row < rows; ++row) {
            for (std::size_t c = 0; c < block.size(); ++c) {
              if (c) buffer += ',';
              appendCsvNumber(buffer, block[c][row]);
            }
            buffer += '\n';
            if (buffer.size() >= kSeriesChunkBytes) {
              if (!write(buffer.data(), buffer.size())) throw ClientGone{};
              buffer.clear();
            }
          }
        });
      } catch (...) {
        return false;
      }
      return buffer.empty() || write(buffer.data(), buffer.size());
    };
    return response;
  }

  ApiResponse seriesJson(const std::string& id, const std::vector<std::string>& names,
                         const std::vector<std::string>& units) {
    std::vector<std::vector<double>> values(names.size());
    const std::size_t rows =
        store.readSeries(id, names, [&](std::size_t, const std::vector<std::vector<double>>& block) {
          for (std::size_t c = 0; c < block.size() && c < values.size(); ++c)
            values[c].insert(values[c].end(), block[c].begin(), block[c].end());
        });
    json columns = json::array();
    json data = json::object();
    for (std::size_t c = 0; c < names.size(); ++c) {
      columns.push_back({{"name", names[c]}, {"unit", units[c]}});
      data[names[c]] = values[c];  // non-finite values are written as null
    }
    return jsonResponse(200, {{"columns", columns}, {"rows", rows}, {"data", data}});
  }

  // GET /jobs/{id}/spectrum?format=
  ApiResponse spectrum(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"format"})) return *bad;
    std::string format;
    if (auto bad = formatParameter(request, &format))
      return problem(problems::kInvalidParameter, *bad, {{"parameter", "format"}});
    ApiResponse notFound;
    const auto job = findJob(request, &notFound);
    if (!job) return notFound;
    if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
    auto text = format == "csv" ? store.spectrumCsv(request.id) : store.spectrumJson(request.id);
    if (!text || text->empty())
      return problem(problems::kNotFound,
                     "job " + request.id +
                         " has no spectrum: the analysis was disabled or the series is shorter "
                         "than one spectrum segment (see analysis_messages in its results)");
    ApiResponse response;
    response.content_type = format == "csv" ? "text/csv; charset=utf-8" : "application/json";
    response.body = std::move(*text);
    return response;
  }

  // GET /jobs/{id}/spectrum.svg: log-log S(f) of x_top, its standard-error band and the fit.
  ApiResponse spectrumPlot(const ApiRequest& request) {
    ApiResponse notFound;
    const auto job = findJob(request, &notFound);
    if (!job) return notFound;
    if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
    const auto text = store.spectrumJson(request.id);
    const json spectrum = text && !text->empty() ? json::parse(*text, nullptr, false) : json();
    if (!spectrum.is_object() || !spectrum.contains("x_top") || !spectrum["x_top"].is_object())
      return problem(problems::kNotFound,
                     "job " + request.id +
                         " has no spectrum of x_top: the analysis was disabled or the series is "
                         "shorter than one spectrum segment (see analysis_messages in its results)");
    const auto numbers = [](const json& array) {
      std::vector<double> values;
      if (array.is_array())
        for (const json& v : array) values.push_back(v.is_number() ? v.get<double>() : NAN);
      return values;
    };
    const json& x = spectrum["x_top"];
    SpectrumPlot plot;
    plot.f = numbers(x.value("f", json()));
    plot.S = numbers(x.value("S", json()));
    plot.S_stderr = numbers(x.value("S_stderr", json()));
    plot.S_fit = numbers(x.value("S_fit", json()));
    if (spectrum.contains("units") && spectrum["units"].is_object()) {
      plot.f_unit = spectrum["units"].value("f", plot.f_unit);
      plot.S_unit = spectrum["units"].value("x_top", plot.S_unit);
    }
    const auto results = store.results(request.id);
    const json r = results ? json::parse(*results, nullptr, false) : json();
    if (r.is_object() && r.contains("alpha") && r["alpha"].is_object()) {
      const json& alpha = r["alpha"];
      if (alpha.value("value", json()).is_number()) plot.alpha = alpha["value"].get<double>();
      if (alpha.value("stderr", json()).is_number()) plot.alpha_stderr = alpha["stderr"].get<double>();
      const json range = alpha.value("fit_range", json());
      if (range.is_array() && range.size() == 2 && range[0].is_number() && range[1].is_number()) {
        plot.f_lo = range[0].get<double>();
        plot.f_hi = range[1].get<double>();
      }
    }
    plot.title = "Spectrum of x_top, job " + request.id;
    return svgResponse(spectrumSvg(plot));
  }

  // GET /jobs/{id}/series.svg?channel=: one channel against t, min/max-downsampled.
  ApiResponse seriesPlot(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"channel"})) return *bad;
    ApiResponse notFound;
    const auto job = findJob(request, &notFound);
    if (!job) return notFound;
    const std::string channel = request.param("channel").value_or("x_top");
    if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
    const auto columns = store.seriesColumns(request.id);
    if (columns.empty())
      return problem(problems::kNotFound, "job " + request.id + " has no series stored");
    std::vector<std::string> available;
    std::string unit, t_unit = "sqrt(d/g)";
    bool found = false, has_t = false;
    for (const auto& [name, u] : columns) {
      available.push_back(name);
      if (name == channel) found = true, unit = u;
      if (name == "t") has_t = true, t_unit = u;
    }
    if (!found || !has_t)
      return problem(problems::kInvalidParameter,
                     "unknown channel " + quote(channel) + "; available: " + joined(available, ", "),
                     {{"parameter", "channel"}, {"available", available}});
    SeriesPlot plot;
    store.readSeries(request.id, {"t", channel},
                     [&](std::size_t, const std::vector<std::vector<double>>& block) {
                       plot.t.insert(plot.t.end(), block[0].begin(), block[0].end());
                       plot.y.insert(plot.y.end(), block[1].begin(), block[1].end());
                     });
    plot.name = channel;
    plot.unit = unit;
    plot.t_unit = t_unit;
    plot.title = channel + " of job " + request.id;
    return svgResponse(seriesSvg(plot));
  }

  // ---- Sweeps ----------------------------------------------------------------------------

  std::optional<SweepRecord> findSweep(const ApiRequest& request, ApiResponse* notFound) {
    return findRecord(request, "sweep", notFound, [this](const std::string& id) { return store.sweep(id); });
  }

  // POST /sweeps[?dry_run=true]: the whole grid is validated and costed before anything is
  // stored; a dry run answers the plan and its estimate and stores nothing.
  ApiResponse createSweep(const ApiRequest& request) {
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
      if (c.replica != 0) continue;
      const std::string point = "grid point " + dumpJson(plan.points.at(static_cast<std::size_t>(c.point))) + ": ";
      if (auto refused = capRefusal(c.config, options.caps(), point))
        return problem(problems::kResourceCap, refused->detail, refused->extra);
    }
    const json estimate = sweeps.estimate(plan);
    const double hours = estimate.value("cpu_hours", 0.0);
    if (!(hours <= sweeps.options().max_cpu_hours))
      return problem(problems::kResourceCap,
                     "the sweep's estimated cost is " + numberText(hours) + " CPU hours (" +
                         numberText(estimate.value("particle_steps", 0.0)) + " particle-steps in " +
                         std::to_string(plan.children.size()) + " jobs at " +
                         numberText(estimate.value("rate", 0.0)) + " particle-steps/s), over the cap of " +
                         numberText(sweeps.options().max_cpu_hours) +
                         " CPU hours; nothing was queued. Fewer replicas, points or a shorter run.duration "
                         "bring it down, or run it on SLURM (executor \"external\") on a server with a higher "
                         "--max-sweep-cpu-hours",
                     {{"sweep_estimate", estimate}, {"cap_cpu_hours", sweeps.options().max_cpu_hours}});
    if (dry != "true")
      if (auto full = queueFull(static_cast<std::int64_t>(plan.children.size()))) return *full;
    if (dry == "true")
      return jsonResponse(200, {{"dry_run", true},
                                {"estimate", estimate},
                                {"points", plan.points},
                                {"children", plan.children.size()},
                                {"request", plan.request}});
    bool created = false;
    const SweepRecord sweep = sweeps.submit(plan, estimate, request.idempotency_key, &created);
    if (!created && sweep.request_json != plan.request.dump())
      return problem(problems::kIdempotencyKeyReused,
                     "Idempotency-Key was used for sweep " + sweep.id + " with a different request",
                     {{"sweepID", sweep.id}});
    ApiResponse response = jsonResponse(created ? 201 : 200, sweeps.status(sweep));
    response.headers.emplace_back("Location", "/sweeps/" + sweep.id);
    return response;
  }

  // GET /sweeps?limit=&cursor=
  ApiResponse listSweeps(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"limit", "cursor"})) return *bad;
    int limit = kDefaultLimit;
    std::int64_t after = 0;
    if (auto bad = pageParameters(request, &limit, &after)) return *bad;
    std::vector<SweepRecord> list = store.sweeps(limit + 1, after);
    const bool more = list.size() > static_cast<std::size_t>(limit);
    if (more) list.resize(static_cast<std::size_t>(limit));
    json documents = json::array();
    for (const SweepRecord& sw : list) documents.push_back(sweeps.status(sw));
    const json links =
        pageLinks("/sweeps?limit=" + std::to_string(limit), request, after, more ? list.back().seq : -1);
    return jsonResponse(200, {{"sweeps", documents}, {"links", links}});
  }

  ApiResponse getSweep(const ApiRequest& request) {
    ApiResponse notFound;
    const auto sweep = findSweep(request, &notFound);
    if (!sweep) return notFound;
    return jsonResponse(200, sweeps.status(*sweep));
  }

  // DELETE /sweeps/{id}: every child not yet finished is dismissed; finished ones keep their
  // results (and the sweep's results table keeps their rows).
  ApiResponse dismissSweep(const ApiRequest& request) {
    ApiResponse notFound;
    const auto sweep = findSweep(request, &notFound);
    if (!sweep) return notFound;
    const json before = sweeps.status(*sweep);
    const std::string status = before.value("status", "");
    if (status == "successful" || status == "failed" || status == "dismissed")
      return problem(problems::kJobFinal,
                     "sweep is already " + status + "; only a sweep with children still accepted or running can be dismissed",
                     {{"sweep_status", status}});
    const int dismissed = sweeps.dismiss(*sweep);
    json document = sweeps.status(*store.sweep(sweep->id));
    document["children_dismissed"] = dismissed;
    return jsonResponse(200, document);
  }

  // GET /sweeps/{id}/results?format=csv|json
  ApiResponse sweepResults(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"format"})) return *bad;
    std::string format;
    if (auto bad = formatParameter(request, &format))
      return problem(problems::kInvalidParameter, *bad, {{"parameter", "format"}});
    ApiResponse notFound;
    const auto sweep = findSweep(request, &notFound);
    if (!sweep) return notFound;
    const json results = sweeps.results(*sweep);
    if (format == "json") return jsonResponse(200, results);
    ApiResponse response;
    response.content_type = "text/csv; charset=utf-8";
    response.body = SweepService::resultsCsv(results);
    return response;
  }

  // GET /sweeps/{id}/alpha.svg?x=field
  ApiResponse sweepAlphaPlot(const ApiRequest& request) {
    if (auto bad = repeatedParameter(request, {"x"})) return *bad;
    ApiResponse notFound;
    const auto sweep = findSweep(request, &notFound);
    if (!sweep) return notFound;
    const json results = sweeps.results(*sweep);
    const std::string x = request.param("x").value_or("");
    const auto axes = results.at("axes").get<std::vector<std::string>>();
    if (!x.empty() && std::find(axes.begin(), axes.end(), x) == axes.end())
      return problem(problems::kInvalidParameter,
                     "x must be one of the sweep's axes (" + joined(axes, ", ") + "), not " + quote(x),
                     {{"parameter", "x"}, {"available", axes}});
    return svgResponse(SweepService::alphaSvg(results, x));
  }

  // GET /sweeps/{id}/alpha-vs-ratio.svg
  ApiResponse sweepRatioPlot(const ApiRequest& request) {
    ApiResponse notFound;
    const auto sweep = findSweep(request, &notFound);
    if (!sweep) return notFound;
    return svgResponse(SweepService::alphaVsRatioSvg(sweeps.results(*sweep)));
  }

  // ---- The httplib adapter --------------------------------------------------------------

  static ApiRequest toApiRequest(const httplib::Request& req) {
    ApiRequest request;
    request.path = req.path;
    if (req.matches.size() > 1) request.id = req.matches[1].str();
    for (const auto& [key, value] : req.params) request.query.emplace(key, value);
    request.has_idempotency_key = req.has_header("Idempotency-Key");
    if (request.has_idempotency_key) request.idempotency_key = req.get_header_value("Idempotency-Key");
    return request;
  }

  static void send(ApiResponse&& response, httplib::Response& res) {
    res.status = response.status;
    for (auto& [key, value] : response.headers) res.set_header(key, value);
    if (response.stream) {
      res.set_chunked_content_provider(
          response.content_type,
          [stream = std::move(response.stream)](std::size_t, httplib::DataSink& sink) {
            bool ok = false;
            try {
              ok = stream([&sink](const char* data, std::size_t size) {
                return sink.write(data, size);
              });
            } catch (...) {
              ok = false;
            }
            if (ok) sink.done();
            return ok;
          });
    } else {
      res.set_content(response.body, response.content_type);
    }
  }

  using Method = ApiResponse (Impl::*)(const ApiRequest&);

  httplib::Server::Handler route(Method method) {
    return [this, method](const httplib::Request& req, httplib::Response& res) {
      ApiResponse response = guarded([&] { return (this->*method)(toApiRequest(req)); });
      send(std::move(response), res);
    };
  }

  static httplib::Server::Handler methodNotAllowed(std::string allow) {
    return [allow = std::move(allow)](const httplib::Request& req, httplib::Response& res) {
      ApiResponse response = guarded([&] {
        ApiResponse r = problem(problems::kMethodNotAllowed,
                                req.method + " is not allowed on " + quote(req.path) +
                                    "; allowed: " + allow);
        r.headers.emplace_back("Allow", allow);
        return r;
      });
      send(std::move(response), res);
    };
  }

  // POST /jobs and /sweeps: content type, then the body read with our own size limit
  // (chunked too), then the handler.
  void postJson(const httplib::Request& req, httplib::Response& res,
                const httplib::ContentReader& reader, Method handler) {
    ApiResponse response = guarded([&] {
      const std::size_t limit = options.max_body_bytes;
      const auto tooLarge = [&] {
        ApiResponse r = problem(problems::kPayloadTooLarge,
                                "the request body is larger than " + std::to_string(limit) +
                                    " bytes");
        r.headers.emplace_back("Connection", "close");
        return r;
      };
      if (req.has_header("Content-Length")) {
        const auto length = parseInteger(req.get_header_value("Content-Length"));
        if (!length) {
          ApiResponse r = problem(problems::kBadRequest, "Content-Length is not a decimal number");
          r.headers.emplace_back("Connection", "close");
          return r;
        }
        if (static_cast<std::uint64_t>(*length) > limit) return tooLarge();
      } else if (!req.has_header("Transfer-Encoding")) {
        // httplib would read such a body until the client closes: refuse it unread.
        ApiResponse r = problem(problems::kLengthRequired,
                                "a request body needs a Content-Length or a chunked body");
        r.headers.emplace_back("Connection", "close");
        return r;
      }
      const bool json_body = mediaType(req.get_header_value("Content-Type")) == "application/json";
      std::string body;
      std::size_t received = 0;
      bool over = false;
      const bool read = reader([&](const char* data, std::size_t size) {
        if (size > limit - received) {
          over = true;
          return false;
        }
        received += size;
        if (json_body) body.append(data, size);  // otherwise drained, to keep the connection
        return true;
      });
      if (over || res.status == 413) return tooLarge();
      if (!json_body) {
        ApiResponse r = problem(problems::kUnsupportedMediaType,
                                "the request body is sent as application/json, not " +
                                    quote(req.get_header_value("Content-Type")));
        r.headers.emplace_back("Accept-Post", "application/json");
        if (!read) r.headers.emplace_back("Connection", "close");
        return r;
      }
      if (!read) {
        ApiResponse r = problem(problems::kBadRequest, "the request body could not be read");
        r.headers.emplace_back("Connection", "close");
        return r;
      }
      ApiRequest request = toApiRequest(req);
      request.body = std::move(body);
      return (this->*handler)(request);
    });
    send(std::move(response), res);
  }

  // The bearer token: nothing when the request may go on, else the 401's detail.
  std::optional<std::string> authorizationFailure(const httplib::Request& req) const {
    if (options.token.empty() || req.path == "/health") return std::nullopt;
    const std::string header = req.get_header_value("Authorization");
    if (header.empty()) return "this route needs an Authorization: Bearer token";
    constexpr std::string_view kScheme = "bearer ";
    if (header.size() > kScheme.size()) {
      std::string scheme = header.substr(0, kScheme.size());
      std::transform(scheme.begin(), scheme.end(), scheme.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (scheme == kScheme && sameSecret(header.substr(kScheme.size()), options.token))
        return std::nullopt;
    }
    return "the bearer token is not valid";
  }

  static void setUnauthorizedHeaders(const httplib::Request& req, httplib::Response& res) {
    res.set_header("WWW-Authenticate", req.has_header("Authorization")
                                           ? "Bearer realm=\"sandpile\", error=\"invalid_token\""
                                           : "Bearer realm=\"sandpile\"");
    if (req.has_header("Content-Length") || req.has_header("Transfer-Encoding"))
      res.set_header("Connection", "close");  // its body stays unread
  }

  // Checked before routing, so before any body is read.
  httplib::Server::HandlerResponse authorize(const httplib::Request& req, httplib::Response& res) {
    const auto failure = authorizationFailure(req);
    if (!failure) return httplib::Server::HandlerResponse::Unhandled;
    ApiResponse response = guarded([&] { return problem(problems::kUnauthorized, *failure); });
    send(std::move(response), res);
    setUnauthorizedHeaders(req, res);
    return httplib::Server::HandlerResponse::Handled;
  }

  // Errors httplib answers itself (no route, unreadable request, body over the limit) get a
  // problem body too; a response that already has one is left alone.
  static httplib::Server::HandlerResponse errorBody(const httplib::Request& req,
                                                    httplib::Response& res) {
    if (!res.body.empty() || res.is_chunked_content_provider_ || res.content_length_ > 0)
      return httplib::Server::HandlerResponse::Unhandled;
    ApiResponse response = guarded([&] {
      // httplib refuses a body without Content-Length or chunked encoding with a plain 400.
      const bool bodyMethod = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
      if (res.status == 400 && bodyMethod && !req.has_header("Content-Length") &&
          !req.has_header("Transfer-Encoding"))
        return problem(problems::kLengthRequired,
                       "a " + req.method + " request needs a Content-Length or a chunked body");
      switch (res.status) {
        case 401: return problem(problems::kUnauthorized, "this route needs a valid bearer token");
        case 404: return problem(problems::kNotFound, "no resource at " + quote(req.path));
        case 413: return problem(problems::kPayloadTooLarge, "the request body is too large");
        case 414: return problem(problems::kUriTooLong, "the request URI is too long");
        case 500: return internalProblem();
        default:
          if (res.status >= 500) return internalProblem();
          // Whatever else httplib refuses (a bad request line or header, an unknown method).
          return problem({res.status, problems::kBadRequest.slug, problems::kBadRequest.title},
                         "the request could not be understood");
      }
    });
    send(std::move(response), res);
    return httplib::Server::HandlerResponse::Handled;
  }

  void setUpRoutes() {
    const int threads = std::max(1, options.http_threads);
    server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
    server.set_payload_max_length(options.max_body_bytes);
    server.set_read_timeout(10, 0);
    server.set_write_timeout(30, 0);
    server.set_keep_alive_timeout(5);

    // "Expect: 100-continue": refuse a request without the token (first, as without Expect)
    // or with a body over the limit before the body is sent. Only the status and headers are
    // set here (errorBody writes the problem): httplib sends no Content-Length for a body set
    // in this handler.
    server.set_expect_100_continue_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (authorizationFailure(req)) {
        res.status = 401;
        setUnauthorizedHeaders(req, res);
        return 401;
      }
      if (req.has_header("Content-Length")) {
        const auto length = parseInteger(req.get_header_value("Content-Length"));
        if (length && static_cast<std::uint64_t>(*length) > options.max_body_bytes) {
          res.status = 413;
          res.set_header("Connection", "close");
          return 413;
        }
      }
      return 100;
    });
    server.set_pre_routing_handler(
        [this](const httplib::Request& req, httplib::Response& res) { return authorize(req, res); });
    server.set_error_handler(httplib::Server::HandlerWithResponse(&Impl::errorBody));
    server.set_exception_handler(
        [](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
          res.headers.clear();
          send(internalProblem(), res);
        });

    // Every route once: the table registers the handlers and, from the methods each path
    // has, the 405 answers for the others (HEAD is GET's, answered by httplib).
    const std::string job = R"(/jobs/([^/]+))";
    const std::string sweep = R"(/sweeps/([^/]+))";
    struct Route {
      std::string method, pattern;
      Method handler;
    };
    const std::vector<Route> routes = {
        {"GET", "/health", &Impl::health},
        {"GET", "/metrics", &Impl::metrics},
        {"POST", "/jobs", &Impl::createJob},
        {"GET", "/jobs", &Impl::listJobs},
        {"GET", job, &Impl::getJob},
        {"DELETE", job, &Impl::dismissJob},
        {"GET", job + "/results", &Impl::results},
        {"GET", job + "/series", &Impl::series},
        {"GET", job + "/spectrum", &Impl::spectrum},
        {"GET", job + "/spectrum\\.svg", &Impl::spectrumPlot},
        {"GET", job + "/series\\.svg", &Impl::seriesPlot},
        {"POST", "/sweeps", &Impl::createSweep},
        {"GET", "/sweeps", &Impl::listSweeps},
        {"GET", sweep, &Impl::getSweep},
        {"DELETE", sweep, &Impl::dismissSweep},
        {"GET", sweep + "/results", &Impl::sweepResults},
        {"GET", sweep + "/alpha\\.svg", &Impl::sweepAlphaPlot},
        {"GET", sweep + "/alpha-vs-ratio\\.svg", &Impl::sweepRatioPlot},
    };
    std::vector<std::pair<std::string, std::vector<std::string>>> methods;  // pattern -> its methods
    for (const Route& r : routes) {
      if (r.method == "POST") {
        // A body: read by postJson with our own size limit, then the handler.
        server.Post(r.pattern, [this, handler = r.handler](const httplib::Request& req, httplib::Response& res,
                                                           const httplib::ContentReader& reader) {
          postJson(req, res, reader, handler);
        });
      } else if (r.method == "DELETE") {
        server.Delete(r.pattern, route(r.handler));
      } else {
        server.Get(r.pattern, route(r.handler));
      }
      auto it = std::find_if(methods.begin(), methods.end(), [&](const auto& m) { return m.first == r.pattern; });
      if (it == methods.end()) it = methods.insert(methods.end(), {r.pattern, {}});
      it->second.push_back(r.method);
    }
    for (auto& [pattern, has] : methods) {
      std::sort(has.begin(), has.end(), [](const std::string& x, const std::string& y) {
        return (x == "GET" ? 0 : x == "POST" ? 1 : 2) < (y == "GET" ? 0 : y == "POST" ? 1 : 2);
      });
      const std::string allow = joined(has, ", ");
      const auto lacks = [&](const char* m) { return std::find(has.begin(), has.end(), m) == has.end(); };
      if (lacks("POST")) server.Post(pattern, methodNotAllowed(allow));
      if (lacks("DELETE")) server.Delete(pattern, methodNotAllowed(allow));
      server.Put(pattern, methodNotAllowed(allow));
      server.Patch(pattern, methodNotAllowed(allow));
      server.Options(pattern, methodNotAllowed(allow));
    }
  }
};

HttpApi::HttpApi(JobStore& store, JobRunner& runner, ServerOptions options)
    : impl_(std::make_unique<Impl>(store, runner, std::move(options))) {
  impl_->setUpRoutes();
}

HttpApi::~HttpApi() { stop(); }

bool HttpApi::run(const std::function<void(int)>& on_bound) {
  Impl& impl = *impl_;
  impl.run_thread = std::this_thread::get_id();
  impl.in_run = true;
  struct Leave {
    std::atomic<bool>& flag;
    ~Leave() { flag = false; }
  } leave{impl.in_run};
  if (impl.stop_requested) return true;
  int port = impl.options.port;
  if (port == 0) {
    port = impl.server.bind_to_any_port(impl.options.host);
    if (port < 0) return false;
  } else if (!impl.server.bind_to_port(impl.options.host, port)) {
    return false;
  }
  if (impl.stop_requested) return true;
  if (on_bound) on_bound(port);
  return impl.server.listen_after_bind();
}

void HttpApi::stop() {
  Impl& impl = *impl_;
  impl.stop_requested = true;
  // run() checks stop_requested before it listens; once it listens, server.stop() ends it.
  // In between, wait until it listens so that this stop is not lost (unless stop() comes
  // from on_bound, on run()'s own thread).
  // (run_thread is read only after in_run was seen true, which run() sets after it.)
  while (impl.in_run && std::this_thread::get_id() != impl.run_thread &&
         !impl.server.is_running())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  impl.server.stop();
}

}  // namespace sandpile
