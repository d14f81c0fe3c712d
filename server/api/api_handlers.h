// The HTTP API's handlers (api/openapi.yaml) as plain request -> response functions over the
// store, the runner and the sweep service: no HTTP library and no socket here, so that every
// route, every problem and every refusal is unit tested in-process (tests/api_handlers_test.cpp).
// The cpp-httplib adapter (http_api.cpp) only turns the library's request into an ApiRequest,
// reads a body where admit() lets it, and writes the ApiResponse back.
//
// Every error is an RFC 9457 problem document (application/problem+json) whose type is
// kProblemBase + a slug listed in the OpenAPI document (components.schemas.Problem).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "sandpile/cost_model.h"
#include "sandpile/kinetic_energy_profile.h"
#include "job_runner.h"
#include "job_store.h"
#include "sweep_service.h"

namespace sandpile {

inline constexpr std::string_view kProblemBase = "https://sandpile.example/problems/";

struct ApiRequest {
  std::string method = "GET";                     // upper case, as sent
  std::string path;                               // decoded path, without the query
  std::multimap<std::string, std::string> query;  // decoded query parameters
  std::map<std::string, std::string> headers;     // lower-case names, the first value of each
  std::string body;                               // read only where admit() allowed it
  std::string id;                                 // the {id} path segment, set by routing

  std::size_t count(const std::string& name) const { return query.count(name); }
  std::optional<std::string> param(const std::string& name) const;
  bool hasHeader(const std::string& lower_name) const { return headers.count(lower_name) > 0; }
  std::string header(const std::string& lower_name) const;
};

// Writes a piece of a streamed body; false when the client is gone.
using ChunkWriter = std::function<bool(const char* data, std::size_t size)>;

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  // When set, the body is produced by stream() after the headers, sent chunked; it returns
  // false (the connection is then cut) when it could not finish. Such a body ignores Range.
  std::function<bool(const ChunkWriter&)> stream;
  // The connection is closed after this response (the request's body was left unread).
  bool close = false;
};

struct ProblemKind {
  int status;
  std::string_view slug;
  std::string_view title;
};

// Every problem type of the API, listed in api/openapi.yaml (components.schemas.Problem).
namespace problems {
inline constexpr ProblemKind kMalformedJson{400, "malformed-json", "Malformed JSON"};
inline constexpr ProblemKind kInvalidParameter{400, "invalid-parameter", "Invalid request parameter"};
inline constexpr ProblemKind kBadRequest{400, "bad-request", "Bad request"};
inline constexpr ProblemKind kBodyNotAllowed{400, "body-not-allowed", "This request takes no body"};
inline constexpr ProblemKind kUnauthorized{401, "unauthorized", "Unauthorized"};
inline constexpr ProblemKind kNotFound{404, "not-found", "Not found"};
inline constexpr ProblemKind kMethodNotAllowed{405, "method-not-allowed", "Method not allowed"};
inline constexpr ProblemKind kJobNotReady{409, "job-not-ready", "Job not finished"};
inline constexpr ProblemKind kJobFailed{409, "job-failed", "Job failed"};
inline constexpr ProblemKind kJobDismissed{409, "job-dismissed", "Job dismissed"};
inline constexpr ProblemKind kJobFinal{409, "job-final", "Job already finished"};
inline constexpr ProblemKind kLengthRequired{411, "length-required", "Length required"};
inline constexpr ProblemKind kPayloadTooLarge{413, "payload-too-large", "Request body too large"};
inline constexpr ProblemKind kUriTooLong{414, "uri-too-long", "Request URI too long"};
inline constexpr ProblemKind kUnsupportedMediaType{415, "unsupported-media-type", "Unsupported media type"};
inline constexpr ProblemKind kRangeNotSatisfiable{416, "range-not-satisfiable", "Range not satisfiable"};
inline constexpr ProblemKind kMisdirected{421, "misdirected-request", "Host not served here"};
inline constexpr ProblemKind kValidation{422, "validation", "Invalid job spec"};
inline constexpr ProblemKind kSweepValidation{422, "sweep-validation", "Invalid sweep request"};
inline constexpr ProblemKind kResourceCap{422, "resource-cap", "Job exceeds the resource cap"};
inline constexpr ProblemKind kIdempotencyKeyReused{422, "idempotency-key-reused",
                                                   "Idempotency key reused with another spec"};
inline constexpr ProblemKind kHeadersTooLarge{431, "headers-too-large", "Request header fields too large"};
inline constexpr ProblemKind kInternal{500, "internal", "Internal server error"};
inline constexpr ProblemKind kOverloaded{503, "overloaded", "Server busy"};
inline constexpr ProblemKind kQueueFull{503, "queue-full", "Too many queued jobs"};
inline constexpr ProblemKind kInsufficientStorage{507, "insufficient-storage", "Insufficient storage"};
}  // namespace problems

// A problem response; extra: members added to the document (e.g. "errors").
ApiResponse problem(const ProblemKind& kind, const std::string& detail,
                    const nlohmann::json& extra = nlohmann::json::object());
// The 500 problem, written by hand so that it cannot fail; it names nothing of the cause.
ApiResponse internalProblem();
// The 503 answer when every HTTP worker is busy and the queue is full: Retry-After in seconds.
ApiResponse overloadedProblem(int retry_after_seconds);
// A complete HTTP/1.1 response (status line, headers, body) with "Connection: close", for
// answers written straight to a socket before any request reached the HTTP library.
std::string rawHttpResponse(const ApiResponse& response);

// One byte range of a complete 200 body (RFC 9110 section 14), from a Range header value:
// "bytes=a-b", "bytes=a-" or "bytes=-n" give 206 with Content-Range; a range that starts past
// the end gives the 416 problem with "Content-Range: bytes */size". Several ranges, another
// unit or a malformed value: the header is ignored and the whole body served (200), as RFC
// 9110 allows; so is any streamed body. One range or none, never one copy per range.
ApiResponse applyRange(ApiResponse response, const std::string& range);

struct ApiOptions {
  // When not empty, every route but /health needs "Authorization: Bearer <token>".
  std::string token;
  // When not empty and no token is set, the Host header must name one of these (host, or
  // host:port with the bound port): a browser page on another origin that rebinds its DNS
  // name to this address sends its own name and is refused (421). Empty: not checked.
  std::vector<std::string> allowed_hosts;
  int bound_port = 0;                      // the port Host may name (0: any)
  std::size_t max_body_bytes = 1 << 20;    // request bodies, chunked ones included [bytes]
  // The per-job resource caps (sandpile/cost_model.h, docs/reliability.md "Input limits"),
  // estimated from the spec alone, and the bound on accepted jobs not yet started.
  ResourceCaps caps;
  std::int64_t max_queued_jobs = 20000;    // accepted jobs not yet started, sweeps' included [1]
  std::size_t max_list_items = 16;         // names in a list parameter such as channels
};

class ApiHandlers {
 public:
  ApiHandlers(JobStore& store, JobRunner& runner, SweepService& sweeps, ApiOptions options);

  // From the request line and headers alone, before any body is read: the Host check, the
  // bearer token, the route and its methods, and the body's framing (a route that takes none
  // refuses one unread; a POST needs a length or a chunked body within max_body_bytes).
  // nullopt: go on, reading the body first when takesBody().
  std::optional<ApiResponse> admit(const ApiRequest& request) const noexcept;
  // POST /jobs and POST /sweeps take a body; no other request does.
  static bool takesBody(const ApiRequest& request);
  // The whole request (admit() again, then the route's handler); never throws: anything
  // thrown becomes the 500 problem.
  ApiResponse handle(ApiRequest request) noexcept;

  // Set once the listening socket is bound (port 0 binds any free port).
  void setBoundPort(int port) { options_.bound_port = port; }
  const ApiOptions& options() const { return options_; }

 private:
  using Handler = ApiResponse (ApiHandlers::*)(const ApiRequest&);
  struct Match {
    Handler handler = nullptr;     // null: no route for this method
    std::string allow;             // the route's methods, when the path is known
    std::string id;
  };
  static Match route(const std::string& method, const std::string& path);

  std::optional<std::string> authorizationFailure(const ApiRequest& request) const;
  bool hostAllowed(const std::string& host) const;

  ApiResponse health(const ApiRequest&);
  ApiResponse metrics(const ApiRequest&);
  // GET /openapi.yaml: api/openapi.yaml as built into the binary (api_openapi.cpp).
  ApiResponse openapiDocument(const ApiRequest&);
  ApiResponse createJob(const ApiRequest&);
  ApiResponse listJobs(const ApiRequest&);
  ApiResponse getJob(const ApiRequest&);
  // GET /jobs/{id}/spec: the job's spec as the server holds it (canonical, every default filled in).
  ApiResponse jobSpec(const ApiRequest&);
  // GET of the browser view's pages and files ("/", "/ui", "/ui/..."; api_ui.cpp, server/ui).
  ApiResponse uiPage(const ApiRequest&);
  ApiResponse dismissJob(const ApiRequest&);
  ApiResponse results(const ApiRequest&);
  ApiResponse series(const ApiRequest&);
  ApiResponse seriesJson(const std::string& id, const std::vector<std::string>& names,
                         const std::vector<std::string>& units);
  ApiResponse spectrum(const ApiRequest&);
  ApiResponse spectrumPlot(const ApiRequest&);
  ApiResponse seriesPlot(const ApiRequest&);
  // The mode-memory experiment's tables and cycles (scene.feed.pauses), CSV from results.json.
  ApiResponse modeMemory(const ApiRequest&);
  ApiResponse modeMemoryCycles(const ApiRequest&);
  ApiResponse modeMemoryCsv(const ApiRequest&, bool cycles);
  ApiResponse kineticEnergy(const ApiRequest&);
  ApiResponse kineticEnergyPlot(const ApiRequest&);
  // The stored kinetic-energy profile of a successful job: its bins and the series columns
  // (t first), or the problem to answer (job unknown, not successful, or without a profile).
  struct StoredProfile {
    KineticEnergyBins bins;
    double sample_interval = 0;  // [sqrt(d/g)]
    std::string t_unit;
    std::vector<std::string> columns;
  };
  std::optional<StoredProfile> storedProfile(const ApiRequest& request, ApiResponse* refusal);
  ApiResponse createSweep(const ApiRequest&);
  ApiResponse listSweeps(const ApiRequest&);
  ApiResponse getSweep(const ApiRequest&);
  ApiResponse dismissSweep(const ApiRequest&);
  ApiResponse sweepResults(const ApiRequest&);
  ApiResponse sweepAlphaPlot(const ApiRequest&);
  ApiResponse sweepRatioPlot(const ApiRequest&);

  std::optional<ApiResponse> jobCapProblem(const JobConfig& config) const;
  // 503 + Retry-After when `adding` more jobs would pass max_queued_jobs accepted jobs.
  std::optional<ApiResponse> queueFull(std::int64_t adding) const;
  // 507 + Retry-After while new work must wait for storage (JobRunner::storageRefusal).
  std::optional<ApiResponse> storageFull() const;
  // The 507 of a write that failed for want of storage (StoreError::storage), reported to the
  // runner's storage health.
  ApiResponse storageProblem(const StoreError& error);
  // DELETE /jobs/{id}/outputs: a finished job's stored data deleted, the job kept (api_storage.cpp).
  ApiResponse deleteOutputs(const ApiRequest&);
  std::optional<JobRecord> findJob(const ApiRequest& request, ApiResponse* notFound);
  // The job of {id} when it is successful, else the problem to answer (unknown, or not done).
  std::optional<JobRecord> successfulJob(const ApiRequest& request, ApiResponse* refusal);
  std::optional<SweepRecord> findSweep(const ApiRequest& request, ApiResponse* notFound);

  JobStore& store_;
  JobRunner& runner_;
  SweepService& sweeps_;
  ApiOptions options_;
};

}  // namespace sandpile
