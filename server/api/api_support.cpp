// What the API handlers share (api_support.h), and the problem responses of api_handlers.h.
#include "api_support.h"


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

namespace sandpile {

namespace api_detail {

namespace {

constexpr int kMaxLimit = 100;
constexpr std::size_t kMaxIdempotencyKey = 255;


json problemDocument(const ProblemKind& kind, const std::string& detail) {
  return {{"type", std::string(kProblemBase) + std::string(kind.slug)},
          {"title", kind.title},
          {"status", kind.status},
          {"detail", detail}};
}


json link(const std::string& rel, const std::string& href, const std::string& type,
          const std::string& title) {
  return {{"rel", rel}, {"href", href}, {"type", type}, {"title", title}};
}

}  // namespace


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


// ---- Status documents (OGC API - Processes statusInfo) ------------------------------------

bool isJobId(const std::string& id) {
  return id.size() == 32 && std::all_of(id.begin(), id.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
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



std::optional<ApiResponse> tableParameters(const ApiRequest& request, std::initializer_list<const char*> names,
                                           std::string* format, bool* units) {
  if (auto bad = repeatedParameter(request, names)) return bad;
  if (auto bad = formatParameter(request, format)) return bad;
  return unitsParameter(request, units);
}

std::optional<ApiResponse> unitsParameter(const ApiRequest& request, bool* units) {
  const std::string value = request.param("units").value_or("true");
  *units = value == "true";
  if (value == "true" || value == "false") return std::nullopt;
  return problem(problems::kInvalidParameter,
                 "units must be true (the CSV starts with its '# units:' line and notes) or false (header "
                 "row and rows only), not " + quote(value),
                 {{"parameter", "units"}});
}

std::string withoutCommentLines(std::string csv) {
  std::size_t at = 0;
  while (at < csv.size() && csv[at] == '#') {
    const std::size_t end = csv.find('\n', at);
    at = end == std::string::npos ? csv.size() : end + 1;
  }
  csv.erase(0, at);
  return csv;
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

}  // namespace api_detail

using namespace api_detail;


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

}  // namespace sandpile
