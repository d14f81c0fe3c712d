// A small HTTP client for the job service: the only place the client touches cpp-httplib.
#pragma once

#include <memory>
#include <string>

namespace sandpile::client {

struct HttpResponse {
  bool reached = false;       // false: no answer (refused, timed out, bad URL); see error
  std::string error;          // why not reached
  int status = 0;
  std::string content_type;   // as sent
  std::string body;
};

class HttpClient {
 public:
  // base_url: scheme://host[:port] (http or, where httplib was built with TLS, https); token:
  // sent as "Authorization: Bearer <token>" when not empty.
  HttpClient(const std::string& base_url, const std::string& token);
  ~HttpClient();
  HttpClient(const HttpClient&) = delete;
  HttpClient& operator=(const HttpClient&) = delete;

  // path: absolute path with its query already percent-encoded.
  HttpResponse get(const std::string& path);
  HttpResponse post(const std::string& path, const std::string& body, const std::string& content_type);
  HttpResponse del(const std::string& path);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Percent-encodes a query parameter value (unreserved characters and ',' left as they are).
std::string encodeQueryValue(const std::string& value);

}  // namespace sandpile::client
