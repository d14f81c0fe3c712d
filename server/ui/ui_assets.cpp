// The browser view's documents by path (ui_assets.h), from the files embed.cmake embedded.
#include "ui_assets.h"

#include <algorithm>
#include <cstring>

#include <nlohmann/json.hpp>

#include "ui_embedded.h"

namespace sandpile::ui {

namespace {

std::optional<std::string> embeddedAsset(std::string_view name) {
  for (std::size_t i = 0; i < ui_embedded::kAssetsCount; ++i)
    if (name == ui_embedded::kAssets[i].name) return std::string(ui_embedded::kAssets[i].text);
  return std::nullopt;
}

// {"quick-2d.json": {...}, ...}: each example parsed once, so that what the page receives is
// JSON whatever the files hold (one that does not parse is left out).
const std::string& examplesJson() {
  static const std::string text = [] {
    nlohmann::json examples = nlohmann::json::object();
    for (std::size_t i = 0; i < ui_embedded::kExamplesCount; ++i) {
      nlohmann::json spec = nlohmann::json::parse(ui_embedded::kExamples[i].text, nullptr, false);
      if (!spec.is_discarded()) examples[ui_embedded::kExamples[i].name] = std::move(spec);
    }
    return examples.dump(2);
  }();
  return text;
}

bool isId(std::string_view id) {
  return !id.empty() && id.size() <= 64 &&
         std::all_of(id.begin(), id.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

bool isPage(std::string_view path) {
  if (path == "/ui" || path == "/ui/" || path == "/ui/submit") return true;
  for (std::string_view prefix : {std::string_view("/ui/jobs/"), std::string_view("/ui/sweeps/")})
    if (path.substr(0, prefix.size()) == prefix) return isId(path.substr(prefix.size()));
  return false;
}

}  // namespace

bool isUiPath(std::string_view path) {
  return path == "/" || path == "/ui" || path.substr(0, 4) == "/ui/";
}

std::optional<Asset> asset(std::string_view path) {
  const auto file = [](const char* name, const char* type) -> std::optional<Asset> {
    auto text = embeddedAsset(name);
    if (!text) return std::nullopt;
    return Asset{type, std::move(*text)};
  };
  if (path == "/") return file("landing.html", "text/html; charset=utf-8");
  if (isPage(path)) return file("index.html", "text/html; charset=utf-8");
  if (path == "/ui/app.js") return file("app.js", "text/javascript; charset=utf-8");
  if (path == "/ui/app.css") return file("app.css", "text/css; charset=utf-8");
  if (path == "/ui/favicon.svg") return file("favicon.svg", "image/svg+xml");
  if (path == "/ui/examples.json") return Asset{"application/json", examplesJson()};
  return std::nullopt;
}

const std::vector<std::pair<std::string, std::string>>& securityHeaders() {
  static const std::vector<std::pair<std::string, std::string>> headers = {
      {"Content-Security-Policy",
       "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "
       "connect-src 'self'; form-action 'none'; base-uri 'none'; frame-ancestors 'none'"},
      {"X-Content-Type-Options", "nosniff"},
      {"Referrer-Policy", "no-referrer"},
      {"X-Frame-Options", "DENY"},
      {"Cache-Control", "no-cache"},
  };
  return headers;
}

}  // namespace sandpile::ui
