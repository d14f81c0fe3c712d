// The browser view (docs/ui.md): the pages under /ui/ and the landing page /, served by the
// API's handlers like any route but without the token, because they hold no data: every page
// is the same HTML shell whose one script (/ui/app.js) asks the API for what it shows, with
// the token from sessionStorage in the Authorization header. The examples of api/examples/
// are embedded too (/ui/examples.json), for the submit page.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sandpile::ui {

struct Asset {
  std::string content_type;
  std::string body;
};

// Whether a path belongs to the browser view: "/", "/ui" or anything under "/ui/". Such paths
// need no token (ApiHandlers::admit), and a GET of one is answered by asset().
bool isUiPath(std::string_view path);

// The document at a path of the browser view: "/" (the landing page), the pages "/ui",
// "/ui/", "/ui/submit", "/ui/jobs/{id}" and "/ui/sweeps/{id}" (one HTML shell; {id} 1 to 64
// lower-case hexadecimal digits), and the files "/ui/app.js", "/ui/app.css",
// "/ui/favicon.svg" and "/ui/examples.json" ({"name.json": spec, ...}). nullopt: none.
std::optional<Asset> asset(std::string_view path);

// The headers of every answer of the browser view: a Content-Security-Policy that allows the
// server's own script, style sheet, images (and blob: images, the plots fetched with the
// token) and API calls, nothing inline, no eval, no frames, no other host; no MIME sniffing;
// no referrer; not framed.
const std::vector<std::pair<std::string, std::string>>& securityHeaders();

}  // namespace sandpile::ui
