#include "http_client.h"

#include <httplib.h>

#include <cctype>
#include <cstdio>

namespace sandpile::client {

struct HttpClient::Impl {
  std::string base_url;
  std::string token;
  std::unique_ptr<httplib::Client> client;  // null when the URL was not understood
  std::string url_error;
};

HttpClient::HttpClient(const std::string& base_url, const std::string& token)
    : impl_(std::make_unique<Impl>()) {
  impl_->base_url = base_url;
  impl_->token = token;
  std::string url = base_url;
  while (!url.empty() && url.back() == '/') url.pop_back();
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0) {
    impl_->url_error = "the server URL '" + base_url + "' does not start with http:// or https://";
    return;
  }
  impl_->client = std::make_unique<httplib::Client>(url);
  if (!impl_->client->is_valid()) {
    impl_->url_error = "the server URL '" + base_url + "' is not supported";
    impl_->client.reset();
    return;
  }
  impl_->client->set_connection_timeout(5, 0);
  impl_->client->set_read_timeout(120, 0);
  impl_->client->set_write_timeout(60, 0);
  impl_->client->set_keep_alive(true);
  if (!token.empty()) impl_->client->set_bearer_token_auth(token);
}

HttpClient::~HttpClient() = default;

namespace {

HttpResponse convert(const httplib::Result& result) {
  HttpResponse response;
  if (!result) {
    response.error = httplib::to_string(result.error());
    return response;
  }
  response.reached = true;
  response.status = result->status;
  response.content_type = result->get_header_value("Content-Type");
  response.body = result->body;
  return response;
}

HttpResponse notReached(const std::string& why) {
  HttpResponse response;
  response.error = why;
  return response;
}

}  // namespace

HttpResponse HttpClient::get(const std::string& path) {
  if (!impl_->client) return notReached(impl_->url_error);
  return convert(impl_->client->Get(path));
}

HttpResponse HttpClient::post(const std::string& path, const std::string& body,
                              const std::string& content_type) {
  if (!impl_->client) return notReached(impl_->url_error);
  return convert(impl_->client->Post(path, body, content_type));
}

HttpResponse HttpClient::del(const std::string& path) {
  if (!impl_->client) return notReached(impl_->url_error);
  return convert(impl_->client->Delete(path));
}

std::string encodeQueryValue(const std::string& value) {
  std::string out;
  for (unsigned char c : value) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == ',') {
      out += static_cast<char>(c);
    } else {
      char buffer[4];
      std::snprintf(buffer, sizeof buffer, "%%%02X", c);
      out += buffer;
    }
  }
  return out;
}

}  // namespace sandpile::client
