#include "http_client.h"

#include <httplib.h>

#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace sandpile::client {

struct HttpClient::Impl {
  std::string base_url;
  std::string token;
  std::unique_ptr<httplib::Client> client;  // null when the URL was not understood
  std::string url_error;
  std::string scheme, host, port;           // of base_url, for naming why it was not reached
};

namespace {

// scheme://host[:port][/], the host a name, an IPv4 address or [IPv6]; false for anything else
// (a path, a query, user info), with why.
bool splitUrl(const std::string& url, std::string* scheme, std::string* host, std::string* port, std::string* why) {
  const std::size_t colon = url.find("://");
  *scheme = url.substr(0, colon);
  std::string rest = url.substr(colon + 3);
  if (const std::size_t slash = rest.find_first_of("/?#"); slash != std::string::npos) {
    if (rest.substr(slash) != "/") {
      *why = "has a path or query ('" + rest.substr(slash) +
             "'): give only scheme://host:port, the server's routes (/jobs, /sweeps, ...) are at its root";
      return false;
    }
    rest.resize(slash);
  }
  if (rest.find('@') != std::string::npos) {
    *why = "has user info before '@': the token goes in --token or $SANDPILE_TOKEN";
    return false;
  }
  std::size_t portAt = std::string::npos;
  if (!rest.empty() && rest[0] == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string::npos) {
      *why = "has an unclosed '[' in its IPv6 host";
      return false;
    }
    *host = rest.substr(1, close - 1);
    if (close + 1 < rest.size()) portAt = rest[close + 1] == ':' ? close + 1 : std::string::npos - 1;
  } else {
    portAt = rest.find(':');
    *host = rest.substr(0, portAt);
  }
  if (portAt == std::string::npos - 1) {
    *why = "has text after its IPv6 host that is not :PORT";
    return false;
  }
  *port = *scheme == "https" ? "443" : "80";
  if (portAt != std::string::npos) {
    *port = rest.substr(portAt + 1);
    const bool digits = !port->empty() && port->size() <= 5 &&
                        std::all_of(port->begin(), port->end(), [](unsigned char c) { return std::isdigit(c); });
    if (!digits || std::stoi(*port) < 1 || std::stoi(*port) > 65535) {
      *why = "has port '" + *port + "'; allowed an integer from 1 to 65535";
      return false;
    }
  }
  if (host->empty()) {
    *why = "has no host";
    return false;
  }
  return true;
}

// Why a connection to host:port failed, found by resolving and connecting once more: an
// unknown host, a refused port, or no answer in time.
std::string connectionFailure(const std::string& host, const std::string& port) {
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found); rc != 0)
    return "unknown host '" + host + "' (" + gai_strerror(rc) + "): check --server or $SANDPILE_SERVER";
  std::string why = "cannot connect to " + host + ":" + port;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    const int fd = socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK, a->ai_protocol);
    if (fd < 0) continue;
    int error = 0;
    if (connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      error = errno;
      if (error == EINPROGRESS) {
        pollfd p{fd, POLLOUT, 0};
        socklen_t length = sizeof error;
        if (poll(&p, 1, 5000) == 1) getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length);
        else error = ETIMEDOUT;
      }
    }
    close(fd);
    if (error == 0) {
      why = "the connection to " + host + ":" + port + " was made, then failed (the server may have been busy; retry)";
      break;
    }
    if (error == ECONNREFUSED)
      why = "connection refused: nothing listens on port " + port + " of " + host +
            " (is sandpile-server running? start it with bash scripts/run.sh, or check --server)";
    else if (error == ETIMEDOUT)
      why = "no answer from " + host + ":" + port + " within 5 s (a host that is down, or a firewall)";
    else
      why = "cannot connect to " + host + ":" + port + ": " + std::strerror(error);
  }
  freeaddrinfo(found);
  return why;
}

}  // namespace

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
  std::string why;
  if (!splitUrl(url, &impl_->scheme, &impl_->host, &impl_->port, &why)) {
    impl_->url_error = "the server URL '" + base_url + "' " + why;
    return;
  }
  if (url.back() == '/') url.pop_back();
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

// What went wrong, in words (httplib names only the stage: "Connection", "SSLConnection").
std::string failureText(const std::string& host, const std::string& port, httplib::Error error) {
  switch (error) {
    case httplib::Error::Connection:
    case httplib::Error::ConnectionTimeout: return connectionFailure(host, port);
    case httplib::Error::SSLConnection:
    case httplib::Error::SSLServerVerification:
      return "the TLS handshake with " + host + ":" + port +
             " failed: sandpile-server speaks plain HTTP, not https (use http://" + host + ":" + port +
             ", or the https address of a TLS proxy in front of it)";
    case httplib::Error::Read: return "the connection closed before a whole answer came (Read); retry";
    case httplib::Error::Write: return "the connection closed while the request was sent (Write); retry";
    default: return httplib::to_string(error);
  }
}

HttpResponse convert(const std::string& host, const std::string& port, const httplib::Result& result) {
  HttpResponse response;
  if (!result) {
    response.error = failureText(host, port, result.error());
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
  return convert(impl_->host, impl_->port, impl_->client->Get(path));
}

HttpResponse HttpClient::post(const std::string& path, const std::string& body,
                              const std::string& content_type) {
  if (!impl_->client) return notReached(impl_->url_error);
  return convert(impl_->host, impl_->port, impl_->client->Post(path, body, content_type));
}

HttpResponse HttpClient::del(const std::string& path) {
  if (!impl_->client) return notReached(impl_->url_error);
  return convert(impl_->host, impl_->port, impl_->client->Delete(path));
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
