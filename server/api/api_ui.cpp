// The browser view's routes of the API's handlers (api_handlers.h): its pages and files
// (server/ui, docs/ui.md), answered with its security headers, and GET /jobs/{id}/spec, which
// the job page shows while the job runs (results.json has the spec only once it succeeded).
#include <string>
#include <utility>

#include "api_handlers.h"
#include "api_support.h"
#include "ui_assets.h"

namespace sandpile {

using namespace api_detail;

ApiResponse ApiHandlers::uiPage(const ApiRequest& request) {
  auto asset = ui::asset(request.path);
  ApiResponse response = asset ? ApiResponse{} : problem(problems::kNotFound, "no page at " + quote(request.path));
  if (asset) {
    response.content_type = std::move(asset->content_type);
    response.body = std::move(asset->body);
  }
  for (const auto& header : ui::securityHeaders()) response.headers.push_back(header);
  return response;
}

ApiResponse ApiHandlers::jobSpec(const ApiRequest& request) {
  ApiResponse notFound;
  const auto job = findJob(request, &notFound);
  if (!job) return notFound;
  // The canonical spec the store holds, written by the server itself; parsed again so that
  // what is served is one JSON document however it was stored.
  const json spec = json::parse(job->spec_json, nullptr, false);
  if (spec.is_discarded()) return internalProblem();
  return jsonResponse(200, spec);
}

}  // namespace sandpile
