// GET /openapi.yaml: the HTTP contract (api/openapi.yaml), built into the binary so that the
// server answers with the document of its own version, wherever it runs.
#include "api_handlers.h"

#include "openapi_yaml.h"  // generated from api/openapi.yaml (openapi_embed.cmake)

namespace sandpile {

ApiResponse ApiHandlers::openapiDocument(const ApiRequest&) {
  ApiResponse response;
  response.content_type = "application/yaml; charset=utf-8";
  response.body = std::string(api_detail::kOpenapiYaml);
  return response;
}

}  // namespace sandpile
