// The HTTP API's handlers (api_handlers.h): routing, admission, and one plain request ->
// response function per route. No HTTP library here.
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
#include "analysis_output.h"
#include "job_results.h"
#include "jobspec.h"
#include "svg_plot.h"
#include "sweep.h"
#include "sandpile/number_text.h"

namespace sandpile {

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

using json = nlohmann::json;

constexpr int kDefaultLimit = 20;
constexpr int kMaxLimit = 100;
constexpr std::size_t kMaxIdempotencyKey = 255;
constexpr std::size_t kSeriesChunkBytes = 64 * 1024;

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

json problemDocument(const ProblemKind& kind, const std::string& detail) {
  return {{"type", std::string(kProblemBase) + std::string(kind.slug)},
          {"title", kind.title},
          {"status", kind.status},
          {"detail", detail}};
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

// The format query parameter (csv by default, or json); its problem when it is another.
std::optional<ApiResponse> formatParameter(const ApiRequest& request, std::string* format) {
  *format = request.param("format").value_or("csv");
  if (*format == "csv" || *format == "json") return std::nullopt;
  return problem(problems::kInvalidParameter, "format must be csv or json, not " + quote(*format),
                 {{"parameter", "format"}});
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

// A column of the kinetic-energy profile (served by /kinetic-energy, not by /series).
bool isProfileColumn(const std::string& name) {
  return name.rfind(kKineticEnergyColumnPrefix, 0) == 0;
}

// Streams the CSV of `names` (head first), block by block from the store: never the whole
// body in memory.
ApiResponse csvStream(JobStore& store, const std::string& id, std::vector<std::string> names, std::string head) {
  ApiResponse response;
  response.content_type = "text/csv; charset=utf-8";
  response.stream = [&store, id, names = std::move(names), head = std::move(head)](const ChunkWriter& write) {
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


std::optional<ApiResponse> badIdempotencyKey(const ApiRequest& request) {
  const std::string key = request.header("idempotency-key");
  if (request.hasHeader("idempotency-key") &&
      (key.empty() || key.size() > kMaxIdempotencyKey ||
       !std::all_of(key.begin(), key.end(),
                    [](char c) { return c >= 0x20 && c <= 0x7e; })))
    return problem(problems::kInvalidParameter,
                   "Idempotency-Key must be 1 to 255 printable ASCII characters",
                   {{"parameter", "Idempotency-Key"}});
  return std::nullopt;
}

// The record of a request's {id} (a job or a sweep, both 32 hex characters), or the 404
// problem to answer.
template <class Lookup>
auto findRecord(const ApiRequest& request, const std::string& kind, ApiResponse* notFound,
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

ApiResponse problem(const ProblemKind& kind, const std::string& detail, const json& extra) {
  json document = problemDocument(kind, detail);
  for (const auto& [key, value] : extra.items()) document[key] = value;
  ApiResponse response = jsonResponse(kind.status, document);
  response.content_type = "application/problem+json";
  return response;
}

ApiResponse internalProblem() {
  ApiResponse response;
  response.status = 500;
  response.content_type = "application/problem+json";
  response.body = "{\"type\":\"" + std::string(kProblemBase) +
                  "internal\",\"title\":\"Internal server error\",\"status\":500,"
                  "\"detail\":\"the server could not complete the request\"}";
  return response;
}

ApiResponse overloadedProblem(int retry_after_seconds) {
  ApiResponse response = problem(problems::kOverloaded,
                                 "every HTTP worker is busy and the request queue is full; retry after " +
                                     std::to_string(retry_after_seconds) + " s",
                                 {{"retry_after", retry_after_seconds}});
  response.headers.emplace_back("Retry-After", std::to_string(retry_after_seconds));
  response.close = true;
  return response;
}

std::string rawHttpResponse(const ApiResponse& response) {
  const char* reason = "Error";
  switch (response.status) {
    case 400: reason = "Bad Request"; break;
    case 408: reason = "Request Timeout"; break;
    case 413: reason = "Payload Too Large"; break;
    case 431: reason = "Request Header Fields Too Large"; break;
    case 500: reason = "Internal Server Error"; break;
    case 503: reason = "Service Unavailable"; break;
    default: break;
  }
  std::string text = "HTTP/1.1 " + std::to_string(response.status) + " " + reason + "\r\n";
  text += "Content-Type: " + response.content_type + "\r\n";
  for (const auto& [name, value] : response.headers) text += name + ": " + value + "\r\n";
  text += "Content-Length: " + std::to_string(response.body.size()) + "\r\nConnection: close\r\n\r\n";
  return text + response.body;
}

ApiResponse applyRange(ApiResponse response, const std::string& range) {
  if (response.status != 200 || response.stream) return response;
  constexpr std::string_view kUnit = "bytes=";
  if (range.compare(0, kUnit.size(), kUnit) != 0) return response;
  const std::string spec = range.substr(kUnit.size());
  const std::size_t dash = spec.find('-');
  if (spec.find(',') != std::string::npos || dash == std::string::npos) return response;
  const std::string first = spec.substr(0, dash), last = spec.substr(dash + 1);
  const std::uint64_t size = response.body.size();
  std::uint64_t from = 0, to = 0;  // inclusive
  if (first.empty()) {  // the last n bytes
    const auto n = parseInteger(last);
    if (!n || *n == 0) return response;
    from = size - std::min<std::uint64_t>(size, static_cast<std::uint64_t>(*n));
    to = size == 0 ? 0 : size - 1;
  } else {
    const auto a = parseInteger(first);
    const auto b = last.empty() ? std::optional<std::int64_t>() : parseInteger(last);
    if (!a || (!last.empty() && (!b || *b < *a))) return response;
    from = static_cast<std::uint64_t>(*a);
    to = b ? std::min<std::uint64_t>(static_cast<std::uint64_t>(*b), size == 0 ? 0 : size - 1) : size - 1;
  }
  if (size == 0 || from >= size) {
    ApiResponse refused = problem(problems::kRangeNotSatisfiable,
                                  "the range " + quote(range) + " starts at or past the end of the " +
                                      std::to_string(size) + "-byte document",
                                  {{"size", size}});
    refused.headers.emplace_back("Content-Range", "bytes */" + std::to_string(size));
    return refused;
  }
  response.status = 206;
  response.headers.emplace_back("Content-Range", "bytes " + std::to_string(from) + "-" + std::to_string(to) +
                                                     "/" + std::to_string(size));
  response.body = response.body.substr(from, to - from + 1);
  return response;
}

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
  if (n == 1 && parts[0] == "health") return pick({{"GET", &ApiHandlers::health}});
  if (n == 1 && parts[0] == "metrics") return pick({{"GET", &ApiHandlers::metrics}});
  if (n == 1 && parts[0] == "jobs")
    return pick({{"GET", &ApiHandlers::listJobs}, {"POST", &ApiHandlers::createJob}});
  if (n == 1 && parts[0] == "sweeps")
    return pick({{"GET", &ApiHandlers::listSweeps}, {"POST", &ApiHandlers::createSweep}});
  if (n >= 2 && n <= 3 && !parts[1].empty() && parts[0] == "jobs") {
    if (n == 2)
      return pick({{"GET", &ApiHandlers::getJob}, {"DELETE", &ApiHandlers::dismissJob}}, parts[1]);
    const std::string& leaf = parts[2];
    if (leaf == "results") return pick({{"GET", &ApiHandlers::results}}, parts[1]);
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
  if (options_.token.empty() || request.path == "/health") return std::nullopt;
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
  } catch (...) {
    return internalProblem();
  }
}

std::optional<JobRecord> ApiHandlers::findJob(const ApiRequest& request, ApiResponse* notFound) {
  return findRecord(request, "job", notFound, [this](const std::string& id) { return store_.job(id); });
}

ApiResponse ApiHandlers::health(const ApiRequest&) { return jsonResponse(200, {{"status", "ok"}}); }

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

  const std::string canonical = canonicalJson(config);
  bool created = false;
  const JobRecord job = store_.createJob(canonical, request.header("idempotency-key"), &created);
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

// GET /jobs/{id}/results
ApiResponse ApiHandlers::results(const ApiRequest& request) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
  auto text = store_.results(request.id);
  if (!text) return problem(problems::kNotFound, "job " + request.id + " has no results");
  ApiResponse response;
  response.body = std::move(*text);
  return response;
}

// GET /jobs/{id}/series?channels=&format=
ApiResponse ApiHandlers::series(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"channels", "format"})) return *bad;
  std::string format;
  if (auto bad = formatParameter(request, &format)) return *bad;
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);

  const auto columns = store_.seriesColumns(request.id);
  if (columns.empty())
    return problem(problems::kNotFound, "job " + request.id + " has no series stored");
  // The kinetic-energy profile's columns are left out here: /kinetic-energy serves them.
  std::vector<std::string> available;
  bool profile = false;
  for (const auto& column : columns) {
    if (isProfileColumn(column.first)) profile = true;
    else available.push_back(column.first);
  }
  const std::string elsewhere =
      profile ? " (the kinetic-energy profile's columns are at /jobs/" + request.id + "/kinetic-energy)" : "";

  std::vector<std::string> names;
  if (const auto channels = request.param("channels")) {
    // A bounded list, each name once (in the order first given): a list that repeats a name
    // would otherwise multiply the CSV's width and the store reads.
    const std::size_t items = static_cast<std::size_t>(std::count(channels->begin(), channels->end(), ',')) + 1;
    if (items > options_.max_list_items)
      return problem(problems::kInvalidParameter,
                     "channels lists " + std::to_string(items) + " names; at most " +
                         std::to_string(options_.max_list_items) + " are allowed (available: " +
                         joined(available, ", ") + ")",
                     {{"parameter", "channels"}, {"limit", options_.max_list_items}});
    std::vector<std::string> unknown;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = channels->find(',', start);
      std::string name = channels->substr(start, comma == std::string::npos ? std::string::npos
                                                                           : comma - start);
      if (std::find(available.begin(), available.end(), name) == available.end())
        unknown.push_back(quote(name));
      else if (std::find(names.begin(), names.end(), name) == names.end())
        names.push_back(std::move(name));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (!unknown.empty())
      return problem(problems::kInvalidParameter,
                     "unknown channel" + std::string(unknown.size() == 1 ? " " : "s ") +
                         joined(unknown, ", ") + "; available: " + joined(available, ", ") + elsewhere,
                     {{"parameter", "channels"}, {"available", available}});
  } else {
    names = available;
  }
  std::vector<std::string> units;
  for (const std::string& name : names)
    for (const auto& column : columns)
      if (column.first == name) units.push_back(column.second);

  if (format == "json") return seriesJson(request.id, names, units);

  return csvStream(store_, request.id, names, seriesCsvHeader(names, units));
}

ApiResponse ApiHandlers::seriesJson(const std::string& id, const std::vector<std::string>& names,
                       const std::vector<std::string>& units) {
  std::vector<std::vector<double>> values(names.size());
  const std::size_t rows =
      store_.readSeries(id, names, [&](std::size_t, const std::vector<std::vector<double>>& block) {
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
ApiResponse ApiHandlers::spectrum(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"format"})) return *bad;
  std::string format;
  if (auto bad = formatParameter(request, &format)) return *bad;
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
  auto text = format == "csv" ? store_.spectrumCsv(request.id) : store_.spectrumJson(request.id);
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
ApiResponse ApiHandlers::spectrumPlot(const ApiRequest& request) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
  const auto text = store_.spectrumJson(request.id);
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
  const auto results = store_.results(request.id);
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
ApiResponse ApiHandlers::seriesPlot(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"channel"})) return *bad;
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  const std::string channel = request.param("channel").value_or("x_top");
  if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
  const auto columns = store_.seriesColumns(request.id);
  if (columns.empty())
    return problem(problems::kNotFound, "job " + request.id + " has no series stored");
  std::vector<std::string> available;
  std::string unit, t_unit = "sqrt(d/g)";
  bool found = false, has_t = false;
  for (const auto& [name, u] : columns) {
    if (isProfileColumn(name)) continue;  // /kinetic-energy.svg draws the profile
    available.push_back(name);
    if (name == channel) found = true, unit = u;
    if (name == "t") has_t = true, t_unit = u;
  }
  if (!found || !has_t)
    return problem(problems::kInvalidParameter,
                   "unknown channel " + quote(channel) + "; available: " + joined(available, ", "),
                   {{"parameter", "channel"}, {"available", available}});
  SeriesPlot plot;
  store_.readSeries(request.id, {"t", channel},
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

// ---- The mode-memory experiment ---------------------------------------------------------

// GET /jobs/{id}/mode-memory (Tables SM1, SM2) and /jobs/{id}/mode-memory-cycles (one row per
// stop/restart cycle): CSV made from the key mode_memory of the stored results.json.
ApiResponse ApiHandlers::modeMemory(const ApiRequest& request) { return modeMemoryCsv(request, false); }
ApiResponse ApiHandlers::modeMemoryCycles(const ApiRequest& request) { return modeMemoryCsv(request, true); }

ApiResponse ApiHandlers::modeMemoryCsv(const ApiRequest& request, bool cycles) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  if (job->status != JobStatus::Successful) return notSuccessfulProblem(*job);
  const auto text = store_.results(request.id);
  const json results = text ? json::parse(*text, nullptr, false) : json();
  if (!results.is_object() || !results.contains("mode_memory") || !results["mode_memory"].is_object())
    return problem(problems::kNotFound,
                   "job " + request.id +
                       " has no mode-memory tables: its spec has no scene.feed.pauses.enabled, or the "
                       "analysis did not compute them (see analysis_messages in its results)");
  ApiResponse response;
  response.content_type = "text/csv; charset=utf-8";
  response.body = cycles ? sandpile::modeMemoryCyclesCsv(results["mode_memory"])
                         : sandpile::modeMemoryTablesCsv(results["mode_memory"]);
  return response;
}

// ---- The kinetic-energy profile ----------------------------------------------------------

std::optional<ApiHandlers::StoredProfile> ApiHandlers::storedProfile(const ApiRequest& request,
                                                                     ApiResponse* refusal) {
  const auto job = findJob(request, refusal);
  if (!job) return std::nullopt;
  if (job->status != JobStatus::Successful) {
    *refusal = notSuccessfulProblem(*job);
    return std::nullopt;
  }
  const SpecResult spec = parseJobSpec(job->spec_json);
  if (!spec.ok() || !spec.config.observables.kinetic_energy_profile) {
    *refusal = problem(problems::kNotFound,
                       "job " + request.id +
                           " has no kinetic-energy profile: its spec has observables.kinetic_energy_profile "
                           "false (set it true, 2D only, to record one)");
    return std::nullopt;
  }
  StoredProfile profile;
  profile.bins = kineticEnergyBins(spec.config.scene, spec.config.observables);
  profile.sample_interval = spec.config.run.sample_interval;
  std::map<std::string, std::string> stored;
  for (const auto& [name, unit] : store_.seriesColumns(request.id)) stored[name] = unit;
  profile.columns.push_back("t");
  for (std::size_t b = 0; b < profile.bins.count; ++b) profile.columns.push_back(kineticEnergyColumn(b));
  for (const std::string& name : profile.columns)
    if (!stored.count(name)) {
      *refusal = problem(problems::kNotFound, "job " + request.id + " has no stored column " + name +
                                                  " of its kinetic-energy profile");
      return std::nullopt;
    }
  profile.t_unit = stored["t"];
  return profile;
}

// GET /jobs/{id}/kinetic-energy: the profile as CSV, one row per sample, one column per bin.
ApiResponse ApiHandlers::kineticEnergy(const ApiRequest& request) {
  ApiResponse refusal;
  const auto profile = storedProfile(request, &refusal);
  if (!profile) return refusal;
  return csvStream(store_, request.id, profile->columns, kineticEnergyCsvHeader(profile->bins, profile->t_unit));
}

// GET /jobs/{id}/kinetic-energy.svg?scale=linear|log&decades=N: the profile as a grey-scale
// heat map, time along x, at most kMaxColumns time columns (each the mean of its samples) and
// kMaxRows x rows (each the sum of its bins).
ApiResponse ApiHandlers::kineticEnergyPlot(const ApiRequest& request) {
  constexpr std::size_t kMaxColumns = 600, kMaxRows = 400;
  if (auto bad = repeatedParameter(request, {"scale", "decades"})) return *bad;
  const std::string scale = request.param("scale").value_or("linear");
  if (scale != "linear" && scale != "log")
    return problem(problems::kInvalidParameter, "scale must be linear or log, not " + quote(scale),
                   {{"parameter", "scale"}});
  int decades = 4;
  if (const auto text = request.param("decades")) {
    const auto value = parseInteger(*text);
    if (!value || *value < 1 || *value > 12)
      return problem(problems::kInvalidParameter,
                     "decades (of the log scale) must be an integer from 1 to 12, not " + quote(*text),
                     {{"parameter", "decades"}});
    decades = static_cast<int>(*value);
  }
  ApiResponse refusal;
  const auto profile = storedProfile(request, &refusal);
  if (!profile) return refusal;

  // The samples first (t alone), then every column once, into at most kMaxColumns means.
  std::size_t samples = 0;
  store_.readSeries(request.id, {"t"}, [&](std::size_t, const std::vector<std::vector<double>>& block) {
    samples += block[0].size();
  });
  const std::size_t bins = profile->bins.count;
  const std::size_t columns = std::min(samples, kMaxColumns);
  const std::size_t group = (bins + kMaxRows - 1) / kMaxRows;  // bins per x row
  const std::size_t rows = (bins + group - 1) / group;
  HeatMapPlot plot;
  plot.log_scale = scale == "log";
  plot.decades = decades;
  plot.t_unit = profile->t_unit;
  plot.value_label = "kinetic energy";
  plot.value_unit = "m g d";
  plot.title = "Kinetic energy over x and t, job " + request.id;
  plot.note = "per x bin of " + numberText(profile->bins.width * static_cast<double>(group)) + " d" +
              (samples > columns ? ", each time column the mean of its samples" : "") +
              (samples == 0 ? "; no samples" : "");
  for (std::size_t r = 0; r <= rows; ++r)
    plot.x_edges.push_back(r == rows ? profile->bins.right : profile->bins.lower(r * group));
  // Column c holds the samples [first(c), first(c + 1)); a sample is drawn over the sample
  // interval that ends at its time.
  const auto columnOf = [&](std::size_t sample) { return sample * columns / samples; };
  const auto first = [&](std::size_t c) { return (c * samples + columns - 1) / columns; };
  plot.t_edges.assign(samples > 0 ? columns + 1 : 0, 0.0);
  plot.values.assign(columns * rows, 0.0);
  if (samples > 0) {
    store_.readSeries(request.id, profile->columns, [&](std::size_t at, const std::vector<std::vector<double>>& block) {
      const std::vector<double>& t = block[0];
      for (std::size_t k = 0; k < t.size() && at + k < samples; ++k) {
        const std::size_t c = columnOf(at + k);
        if (at + k == first(c)) plot.t_edges[c] = t[k] - profile->sample_interval;
        if (at + k + 1 == samples) plot.t_edges[columns] = t[k];
        for (std::size_t b = 1; b < block.size(); ++b)
          if (k < block[b].size()) plot.values[c * rows + (b - 1) / group] += block[b][k];
      }
    });
    for (std::size_t c = 0; c < columns; ++c) {
      const double n = static_cast<double>(first(c + 1) - first(c));
      for (std::size_t r = 0; r < rows; ++r) plot.values[c * rows + r] /= n;
    }
  }
  return svgResponse(heatMapSvg(plot));
}

// ---- Sweeps ----------------------------------------------------------------------------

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
    if (c.replica != 0) continue;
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
  if (dry != "true")
    if (auto full = queueFull(static_cast<std::int64_t>(plan.children.size()))) return *full;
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

// GET /sweeps/{id}/results?format=csv|json
ApiResponse ApiHandlers::sweepResults(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"format"})) return *bad;
  std::string format;
  if (auto bad = formatParameter(request, &format)) return *bad;
  ApiResponse notFound;
  const auto sweep = findSweep(request, &notFound);
  if (!sweep) return notFound;
  const auto outputs = sweeps_.outputs(*sweep);
  if (!outputs) return sweepOutputsPending(*sweep);
  if (format == "json") return jsonResponse(200, outputs->results);
  ApiResponse response;
  response.content_type = "text/csv; charset=utf-8";
  response.body = outputs->results_csv;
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
