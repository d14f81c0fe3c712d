// The cpp-httplib adapter (http_api.h): with guarded_server.{h,cpp}, the only files that include
// httplib.h. The handlers are in api_handlers.cpp; this file turns the library's request into an
// ApiRequest and an ApiResponse back, and puts the library between the connections
// (connection_pool.h) and the handlers so that what cpp-httplib 0.11.4 mishandles never reaches
// its code (docs/reliability.md "How a request is served"):
//
// - Connections. An accepted socket goes to the connection pool (GuardedServer's on_accept):
//   the pool's watcher holds it until a request's headers have arrived, then a worker serves
//   one request with GuardedServer::serveRequest over a stream of ours (SocketStream below),
//   whose reads share one deadline per request (read_timeout_ms) and whose writes each wait at
//   most write_timeout_ms.
// - Bodies. Every request is answered in the pre-routing handler, before httplib reads any
//   body, except POST /jobs and POST /sweeps whose bodies are read by us with the size limit
//   (chunked too). A body on any other request is refused unread and the connection closed
//   (finding 6).
// - Ranges. httplib's range code (one copy of the body per range: finding 5) never runs: the
//   parsed ranges are dropped before routing and applyRange() serves one range or none.
#include "http_api.h"

#include <httplib.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "api_handlers.h"
#include "connection_pool.h"
#include "guarded_server.h"

namespace sandpile {

bool isLoopbackHost(const std::string& host) {
  if (host == "localhost" || host == "::1" || host == "[::1]") return true;
  in_addr address{};
  return inet_pton(AF_INET, host.c_str(), &address) == 1 && (ntohl(address.s_addr) >> 24) == 127;
}

std::vector<std::string> allowedHostNames(const std::string& host) {
  if (host.empty() || host == "0.0.0.0" || host == "::" || host == "[::]") return {};
  std::string name = host;
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (name.find(':') != std::string::npos && name.front() != '[') name = "[" + name + "]";
  std::vector<std::string> names = {name};
  if (isLoopbackHost(host))
    for (const char* loopback : {"127.0.0.1", "localhost", "[::1]"})
      if (name != loopback) names.push_back(loopback);
  return names;
}

namespace {

// Set by the logger (which sees every response httplib writes) when the response closes the
// connection; read by the worker that served it.
thread_local bool t_close_after = false;
// A refusal decided in the Expect: 100-continue handler, written by the error handler.
thread_local std::optional<ApiResponse> t_pending;
// Set when the response of the request being served is one of ours (send() below): the error
// handler leaves those as they are and gives a problem body to httplib's own errors only.
thread_local bool t_answered = false;

// A connection's socket as the httplib::Stream that a request is served over.
class SocketStream final : public httplib::Stream {
 public:
  explicit SocketStream(ConnectionSocket& socket) : socket_(socket) {}

  bool is_readable() const override { return socket_.readable(); }
  bool is_writable() const override { return socket_.writable(); }
  ssize_t read(char* ptr, std::size_t size) override { return socket_.read(ptr, size); }
  ssize_t write(const char* ptr, std::size_t size) override { return socket_.write(ptr, size); }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { socket_.address(false, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { socket_.address(true, ip, port); }
  socket_t socket() const override { return socket_.fd(); }

 private:
  ConnectionSocket& socket_;
};

}  // namespace

// ---- The adapter ----------------------------------------------------------------------------

struct HttpApi::Impl {
  Impl(JobStore& s, JobRunner& r, ServerOptions o)
      : store(s),
        runner(r),
        options(std::move(o)),
        sweeps(s, r, options.sweeps),
        handlers(s, r, sweeps, apiOptions(options)),
        server([this](socket_t sock) { pool.add(sock); }),
        pool(options, [this](Connection& c) {
          return serveOne(c, c.requests >= std::max(1, options.keep_alive_requests));
        }) {}

  static ApiOptions apiOptions(const ServerOptions& o) {
    ApiOptions a;
    a.token = o.token;
    if (o.token.empty()) a.allowed_hosts = allowedHostNames(o.host);
    a.max_body_bytes = o.max_body_bytes;
    a.caps = o.caps();
    a.max_queued_jobs = o.max_queued_jobs;
    a.max_list_items = o.max_list_items;
    return a;
  }

  JobStore& store;
  JobRunner& runner;
  ServerOptions options;
  SweepService sweeps;
  ApiHandlers handlers;
  GuardedServer server;  // hands every accepted socket to pool
  ConnectionPool pool;
  std::atomic<bool> stop_requested{false};
  std::atomic<bool> in_run{false};
  std::thread::id run_thread;  // set by run() before in_run

  static ApiRequest toApiRequest(const httplib::Request& req) {
    ApiRequest request;
    request.method = req.method;
    request.path = req.path;
    for (const auto& [key, value] : req.params) request.query.emplace(key, value);
    for (const auto& [key, value] : req.headers) {
      std::string name = key;
      std::transform(name.begin(), name.end(), name.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (name == "remote_addr" || name == "remote_port") continue;  // added by httplib
      request.headers.emplace(std::move(name), value);  // the first of a repeated header
    }
    return request;
  }

  // One request on a connection; true when the connection may be kept.
  bool serveOne(Connection& connection, bool last) {
    t_close_after = false;
    t_pending.reset();
    t_answered = false;
    SocketStream stream(connection.socket);
    bool connection_closed = false;
    const bool ok = server.serveRequest(stream, last, connection_closed);
    return ok && !connection_closed && !t_close_after && !last;
  }

  static void send(ApiResponse&& response, httplib::Response& res) {
    t_answered = true;
    res.status = response.status;
    for (auto& [key, value] : response.headers) res.set_header(key, value);
    if (response.close) res.set_header("Connection", "close");
    if (response.stream) {
      res.set_chunked_content_provider(
          response.content_type,
          [stream = std::move(response.stream)](std::size_t, httplib::DataSink& sink) {
            bool ok = false;
            try {
              ok = stream([&sink](const char* data, std::size_t size) { return sink.write(data, size); });
            } catch (...) {
              ok = false;
            }
            if (ok) sink.done();
            return ok;
          });
    } else {
      res.set_content(response.body, response.content_type);
    }
  }

  // Every request but the two POSTs is answered here, before httplib reads any body.
  httplib::Server::HandlerResponse preRoute(const httplib::Request& req, httplib::Response& res) {
    ApiRequest request = toApiRequest(req);
    if (auto refused = handlers.admit(request)) {
      send(std::move(*refused), res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (ApiHandlers::takesBody(request)) return httplib::Server::HandlerResponse::Unhandled;
    const std::string range = request.header("range");
    ApiResponse response = handlers.handle(std::move(request));
    if (!range.empty() && req.method == "GET") response = applyRange(std::move(response), range);
    send(std::move(response), res);
    return httplib::Server::HandlerResponse::Handled;
  }

  // POST /jobs and /sweeps (admitted): the body read with our own size limit, chunked too.
  void postJson(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
    ApiRequest request = toApiRequest(req);
    const std::size_t limit = options.max_body_bytes;
    std::string body;
    bool over = false;
    const bool read = reader([&](const char* data, std::size_t size) {
      if (size > limit - body.size()) {
        over = true;
        return false;
      }
      body.append(data, size);
      return true;
    });
    ApiResponse response;
    if (over || res.status == 413) {
      response = problem(problems::kPayloadTooLarge,
                         "the request body is larger than " + std::to_string(limit) + " bytes",
                         {{"limit", limit}});
      response.close = true;
    } else if (!read) {
      response = problem(problems::kBadRequest, "the request body could not be read");
      response.close = true;
    } else {
      request.body = std::move(body);
      response = handlers.handle(std::move(request));
    }
    send(std::move(response), res);
  }

  // Errors httplib answers itself (an unreadable request line or header, a URI too long, a
  // refusal decided in the 100-continue handler) get a problem body too.
  static httplib::Server::HandlerResponse errorBody(const httplib::Request& req, httplib::Response& res) {
    if (t_pending) {
      ApiResponse pending = std::move(*t_pending);
      t_pending.reset();
      res.headers.clear();
      send(std::move(pending), res);
      return httplib::Server::HandlerResponse::Handled;
    }
    if (t_answered) return httplib::Server::HandlerResponse::Unhandled;  // a response of ours
    ApiResponse response = [&]() -> ApiResponse {
      try {
        switch (res.status) {
          case 413: return problem(problems::kPayloadTooLarge, "the request body is too large");
          case 414: return problem(problems::kUriTooLong, "the request URI is too long");
          default:
            if (res.status >= 500) return internalProblem();
            return problem({res.status, problems::kBadRequest.slug, problems::kBadRequest.title},
                           "the request could not be understood (" + req.method.substr(0, 16) + ")");
        }
      } catch (...) {
        return internalProblem();
      }
    }();
    response.close = true;
    send(std::move(response), res);
    return httplib::Server::HandlerResponse::Handled;
  }

  void setUp() {
    server.set_payload_max_length(options.max_body_bytes);
    // httplib's default sets SO_REUSEPORT (instead of SO_REUSEADDR, where the system has it),
    // which lets a second server bind the same port and take half of its connections:
    // SO_REUSEADDR only (a restart may bind over connections in TIME_WAIT), so that a port in
    // use is refused.
    server.set_socket_options([](socket_t sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    // Socket timeouts httplib sets on accepted sockets (our stream applies its own too).
    server.set_read_timeout(std::max(1, options.read_timeout_ms / 1000), 0);
    server.set_write_timeout(std::max(1, options.write_timeout_ms / 1000), 0);
    // Only for the Keep-Alive header httplib writes (the pool applies the limits).
    server.set_keep_alive_timeout(std::max(1, options.keep_alive_ms / 1000));
    server.set_keep_alive_max_count(static_cast<std::size_t>(std::max(1, options.keep_alive_requests)));
    server.set_logger([](const httplib::Request&, const httplib::Response& res) {
      if (res.get_header_value("Connection") == "close") t_close_after = true;
    });
    // "Expect: 100-continue": the same admission before the client sends the body.
    server.set_expect_100_continue_handler([this](const httplib::Request& req, httplib::Response& res) {
      auto refused = handlers.admit(toApiRequest(req));
      if (!refused) return 100;
      refused->close = true;
      res.status = refused->status;
      t_pending = std::move(*refused);
      return res.status;
    });
    server.set_pre_routing_handler(
        [this](const httplib::Request& req, httplib::Response& res) { return preRoute(req, res); });
    server.set_error_handler(httplib::Server::HandlerWithResponse(&Impl::errorBody));
    server.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
      res.headers.clear();
      send(internalProblem(), res);
    });
    for (const char* pattern : {"/jobs", "/sweeps"})
      server.Post(pattern, [this](const httplib::Request& req, httplib::Response& res,
                                  const httplib::ContentReader& reader) { postJson(req, res, reader); });
  }
};

HttpApi::HttpApi(JobStore& store, JobRunner& runner, ServerOptions options)
    : impl_(std::make_unique<Impl>(store, runner, std::move(options))) {
  impl_->setUp();
}

HttpApi::~HttpApi() { stop(); }

bool HttpApi::run(const std::function<void(int)>& on_bound) {
  Impl& impl = *impl_;
  impl.run_thread = std::this_thread::get_id();
  impl.in_run = true;
  struct Leave {
    Impl& impl;
    ~Leave() {
      impl.pool.stop();
      impl.in_run = false;
    }
  } leave{impl};
  if (impl.stop_requested) return true;
  int port = impl.options.port;
  if (port == 0) {
    port = impl.server.bind_to_any_port(impl.options.host);
    if (port < 0) return false;
  } else if (!impl.server.bind_to_port(impl.options.host, port)) {
    return false;
  }
  impl.handlers.setBoundPort(port);
  impl.pool.start();
  if (impl.stop_requested) return true;
  if (on_bound) on_bound(port);
  return impl.server.listen_after_bind();
}

void HttpApi::stop() {
  Impl& impl = *impl_;
  impl.stop_requested = true;
  // run() checks stop_requested before it listens; once it listens, server.stop() ends it.
  // In between, wait until it listens so that this stop is not lost (unless stop() comes
  // from on_bound, on run()'s own thread).
  // (run_thread is read only after in_run was seen true, which run() sets after it.)
  while (impl.in_run && std::this_thread::get_id() != impl.run_thread && !impl.server.is_running())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  impl.server.stop();
}

}  // namespace sandpile
