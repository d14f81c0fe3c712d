// What the API handlers share (api_handlers.cpp: routing, admission, jobs; api_outputs.cpp:
// a job's outputs; api_sweeps.cpp: sweeps): responses, quoting, ids, query parameters. Internal
// to the handlers: nothing outside server/api/api_*.cpp includes it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "api_handlers.h"

namespace sandpile::api_detail {

using json = nlohmann::json;

inline constexpr int kDefaultLimit = 20;  // a list page's records when no limit is given

// JSON text that never throws on bad UTF-8 (values quoted from requests are replaced).
std::string dumpJson(const json& value);

// An image/svg+xml 200 response.
ApiResponse svgResponse(std::string svg);

// An application/json response of `document` (dumpJson).
ApiResponse jsonResponse(int status, const json& document);

// Text from a request quoted in a detail: cut short.
std::string quote(const std::string& text);

// The items with `separator` between them.
std::string joined(const std::vector<std::string>& items, std::string_view separator);

// 32 lowercase hexadecimal characters: the form of a job's and a sweep's id.
bool isJobId(const std::string& id);

// A list page's links: self (with the cursor it was asked with, if any) and, when there are
// more, next (the cursor after the last record's seq; next_seq < 0 when there are none).
json pageLinks(const std::string& base, const ApiRequest& request, std::int64_t after,
               std::int64_t next_seq);

// 0..100, rounded down while the job runs so that 100 means done.
int progressPercent(const JobRecord& job);

// A strict decimal integer (no sign, no spaces, no leading '+').
std::optional<std::int64_t> parseInteger(const std::string& text);

// A parameter given twice is ambiguous: reject it.
std::optional<ApiResponse> repeatedParameter(const ApiRequest& request,
                                             std::initializer_list<const char*> names);

// limit (1..100) and cursor (a seq this server gave out) of a list route.
std::optional<ApiResponse> pageParameters(const ApiRequest& request, int* limit, std::int64_t* after);

// The format query parameter (csv by default, or json); its problem when it is another.
std::optional<ApiResponse> formatParameter(const ApiRequest& request, std::string* format);

// The units query parameter of a CSV output: true (the default) keeps its comment lines (line
// 1 "# units: name=unit ...", then any "# " notes), false leaves them out, so that the body is
// the header row and the rows alone; its problem when it is neither.
std::optional<ApiResponse> unitsParameter(const ApiRequest& request, bool* units);
// The parameters every table output reads (series, spectrum, a sweep's results): none given
// twice (those of `names`, which include format and units), then format and units.
std::optional<ApiResponse> tableParameters(const ApiRequest& request, std::initializer_list<const char*> names,
                                           std::string* format, bool* units);
// csv without its leading comment lines (those that start with '#').
std::string withoutCommentLines(std::string csv);

// The problem of an Idempotency-Key header that is empty, over 255 characters or not
// printable ASCII; none when it is absent or well formed.
std::optional<ApiResponse> badIdempotencyKey(const ApiRequest& request);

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

}  // namespace sandpile::api_detail
