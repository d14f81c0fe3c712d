// The cpp-httplib adapter (http_api.h): the only file that includes httplib.h. The handlers
// are in api_handlers.cpp; this file turns the library's request into an ApiRequest and an
// ApiResponse back, and owns the connections so that what cpp-httplib 0.11.4 mishandles never
// reaches its code:
//
// - Connections. httplib's own loop keeps a pool thread for the whole life of a keep-alive
//   connection, so a few idle clients hold every thread (issue 13, finding 8). Here an
//   accepted socket goes to a watcher (epoll) and reaches a worker only once its request line
//   and headers have arrived complete (peeked, not read), within max_header_bytes (else 431,
//   answered by the watcher); after the response it goes back to the watcher. Idle and
//   slow-header clients hold no worker. A complete request that finds every worker busy waits
//   in a bounded queue; when the queue is full it is answered 503 with Retry-After. Downloads
//   of outputs (series, spectra, plots, tables) are served by at most 3/4 of the workers, at
//   a lower CPU priority, so that a status poll never waits behind them.
//   A worker serves one request with httplib's process_request over a stream of ours, whose
//   reads share one deadline per request (read_timeout_ms) and whose writes each wait at most
//   write_timeout_ms.
// - Bodies. Every request is answered in the pre-routing handler, before httplib reads any
//   body, except POST /jobs and POST /sweeps whose bodies are read by us with the size limit
//   (chunked too). A body on any other request is refused unread and the connection closed
//   (finding 6).
// - Ranges. httplib's range code (one copy of the body per range: finding 5) never runs: the
//   parsed ranges are dropped before routing and applyRange() serves one range or none.
#include "http_api.h"

#include <httplib.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "api_handlers.h"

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

using Clock = std::chrono::steady_clock;

// Set by the logger (which sees every response httplib writes) when the response closes the
// connection; read by the worker that served it.
thread_local bool t_close_after = false;
// A refusal decided in the Expect: 100-continue handler, written by the error handler.
thread_local std::optional<ApiResponse> t_pending;

// ---- One connection's socket as an httplib::Stream ----------------------------------------

class ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(int fd, int write_timeout_ms) : fd_(fd), write_timeout_ms_(write_timeout_ms) {}

  void beginRequest(Clock::time_point read_deadline) { read_deadline_ = read_deadline; }
  std::size_t buffered() const { return end_ - begin_; }

  bool is_readable() const override { return buffered() > 0 || waitFor(POLLIN, remainingReadMs()); }
  bool is_writable() const override { return waitFor(POLLOUT, write_timeout_ms_); }

  ssize_t read(char* ptr, std::size_t size) override {
    if (buffered() == 0) {
      begin_ = end_ = 0;
      while (true) {
        const ssize_t n = ::recv(fd_, buffer_, sizeof buffer_, 0);
        if (n >= 0) {
          end_ = static_cast<std::size_t>(n);
          if (n == 0) return 0;
          break;
        }
        if (errno == EINTR) continue;
        if ((errno != EAGAIN && errno != EWOULDBLOCK) || !waitFor(POLLIN, remainingReadMs())) return -1;
      }
    }
    const std::size_t n = std::min(size, buffered());
    std::memcpy(ptr, buffer_ + begin_, n);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, std::size_t size) override {
    while (true) {
      const ssize_t n = ::send(fd_, ptr, size, MSG_NOSIGNAL);
      if (n >= 0) return n;
      if (errno == EINTR) continue;
      if ((errno != EAGAIN && errno != EWOULDBLOCK) || !waitFor(POLLOUT, write_timeout_ms_)) return -1;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { address(false, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address(true, ip, port); }
  socket_t socket() const override { return fd_; }

 private:
  int remainingReadMs() const {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(read_deadline_ - Clock::now());
    return static_cast<int>(std::max<long long>(0, left.count()));
  }
  bool waitFor(short events, int timeout_ms) const {
    pollfd p{fd_, events, 0};
    while (true) {
      const int n = ::poll(&p, 1, timeout_ms);
      if (n < 0 && errno == EINTR) continue;
      return n > 0 && (p.revents & (events | POLLHUP | POLLERR));
    }
  }
  void address(bool local, std::string& ip, int& port) const {
    sockaddr_storage storage{};
    socklen_t length = sizeof storage;
    auto* sa = reinterpret_cast<sockaddr*>(&storage);
    if ((local ? getsockname(fd_, sa, &length) : getpeername(fd_, sa, &length)) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (storage.ss_family == AF_INET) {
      const auto* in = reinterpret_cast<sockaddr_in*>(&storage);
      inet_ntop(AF_INET, &in->sin_addr, text, sizeof text);
      port = ntohs(in->sin_port);
    } else if (storage.ss_family == AF_INET6) {
      const auto* in6 = reinterpret_cast<sockaddr_in6*>(&storage);
      inet_ntop(AF_INET6, &in6->sin6_addr, text, sizeof text);
      port = ntohs(in6->sin6_port);
    }
    ip = text;
  }

  int fd_;
  int write_timeout_ms_;
  Clock::time_point read_deadline_ = Clock::now();
  char buffer_[4096];
  std::size_t begin_ = 0, end_ = 0;
};

struct Connection {
  Connection(int f, int write_timeout_ms) : fd(f), stream(f, write_timeout_ms) {}
  ~Connection() {
    ::shutdown(fd, SHUT_RDWR);
    ::close(fd);
  }
  int fd;
  ConnectionStream stream;
  Clock::time_point deadline;  // while watched: closed if no complete request by then
  int requests = 0;
};

// Answers a connection the HTTP library never sees (503, 431): what the client sent so far
// is read and dropped first, so that closing does not reset the connection under the answer.
void refuseRaw(int fd, const ApiResponse& response) {
  char sink[16384];
  for (int i = 0; i < 64 && ::recv(fd, sink, sizeof sink, MSG_DONTWAIT) > 0; ++i) {
  }
  const std::string text = rawHttpResponse(response);
  [[maybe_unused]] const ssize_t sent = ::send(fd, text.data(), text.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  ::shutdown(fd, SHUT_WR);
}

// A request for a job's or a sweep's outputs ("/jobs/{id}/..." or "/sweeps/{id}/..."), from
// its request line: these are the long ones (a series can be megabytes of CSV).
bool isBulk(const char* data, std::size_t size) {
  const std::string_view text(data, size);
  const std::size_t space = text.find(' ');
  if (space == std::string_view::npos) return false;
  std::string_view target = text.substr(space + 1, text.find_first_of(" ?\r", space + 1) - space - 1);
  if (target.rfind("/jobs/", 0) != 0 && target.rfind("/sweeps/", 0) != 0) return false;
  return std::count(target.begin(), target.end(), '/') >= 3;
}

// Where the end of the request line and headers ("\r\n\r\n") is within the first bytes.
bool headersComplete(const char* data, std::size_t size) {
  return std::string_view(data, size).find("\r\n\r\n") != std::string_view::npos;
}

// ---- The connections: a watcher for the ones waiting, workers for the ones served ---------

class ConnectionPool {
 public:
  // serve: one request on the connection; true when the connection may be kept.
  ConnectionPool(const ServerOptions& options, std::function<bool(Connection&)> serve)
      : options_(options), serve_(std::move(serve)) {
    epoll_ = epoll_create1(EPOLL_CLOEXEC);
    wake_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    epoll_event event{};
    event.events = EPOLLIN;
    event.data.fd = wake_;
    epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &event);
  }
  ~ConnectionPool() {
    stop();
    ::close(wake_);
    ::close(epoll_);
  }

  void start() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (started_) return;
    started_ = true;
    watcher_ = std::thread([this] { watch(); });
    const int n = std::max(1, options_.http_threads);
    const int light_only = n == 1 ? 0 : std::max(1, n / 4);
    for (int i = 0; i < n; ++i) workers_.emplace_back([this, bulk = i >= light_only] { work(bulk); });
  }

  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      stopping_ = true;
      // Requests still arriving on a worker end now (their reads see the end of the stream);
      // responses being written finish, each write bounded by the write timeout.
      for (const int fd : serving_) ::shutdown(fd, SHUT_RD);
    }
    ready_cv_.notify_all();
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_, &one, sizeof one);
    if (watcher_.joinable()) watcher_.join();
    for (std::thread& t : workers_) t.join();
    workers_.clear();
    std::lock_guard<std::mutex> lock(mutex_);
    watched_.clear();
    light_.clear();
    bulk_.clear();
  }

  // From the accepting thread: a new connection, watched until its first request arrives.
  void add(int fd) {
    const int flags = fcntl(fd, F_GETFL, 0);
    fcntl(fd, F_SETFL, flags | O_NONBLOCK);
    const int on = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    auto connection = std::make_unique<Connection>(fd, options_.write_timeout_ms);
    std::unique_lock<std::mutex> lock(mutex_);
    if (stopping_) return;
    if (open_ >= static_cast<std::size_t>(std::max(1, options_.max_connections))) {
      lock.unlock();
      refuseRaw(fd, overloadedProblem(options_.retry_after_seconds));
      return;
    }
    ++open_;
    watchLocked(std::move(connection), Clock::now() + std::chrono::milliseconds(options_.read_timeout_ms));
  }

 private:
  void watchLocked(std::unique_ptr<Connection> connection, Clock::time_point deadline) {
    connection->deadline = deadline;
    const int fd = connection->fd;
    watched_[fd] = std::move(connection);
    epoll_event event{};
    event.events = EPOLLIN | EPOLLRDHUP | EPOLLET;
    event.data.fd = fd;
    epoll_ctl(epoll_, EPOLL_CTL_ADD, fd, &event);  // an event comes at once if data is there
  }

  void closeLocked(std::map<int, std::unique_ptr<Connection>>::iterator it) {
    epoll_ctl(epoll_, EPOLL_CTL_DEL, it->first, nullptr);
    watched_.erase(it);
    --open_;
  }

  void watch() {
    std::vector<epoll_event> events(128);
    std::vector<char> peek(options_.max_header_bytes + 4);
    while (true) {
      const int n = epoll_wait(epoll_, events.data(), static_cast<int>(events.size()), 100);
      std::unique_lock<std::mutex> lock(mutex_);
      if (stopping_) return;
      for (int i = 0; i < n; ++i) {
        const int fd = events[static_cast<std::size_t>(i)].data.fd;
        if (fd == wake_) continue;
        const auto it = watched_.find(fd);
        if (it == watched_.end()) continue;
        const ssize_t got = ::recv(fd, peek.data(), peek.size(), MSG_PEEK | MSG_DONTWAIT);
        if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
        if (got <= 0) {  // closed by the client, or failed
          closeLocked(it);
          continue;
        }
        const auto size = static_cast<std::size_t>(got);
        if (headersComplete(peek.data(), std::min(size, options_.max_header_bytes + 4))) {
          if (light_.size() + bulk_.size() >=
              idle_workers_ + static_cast<std::size_t>(std::max(0, options_.http_queue))) {
            refuseRaw(fd, overloadedProblem(options_.retry_after_seconds));
            closeLocked(it);
            continue;
          }
          epoll_ctl(epoll_, EPOLL_CTL_DEL, fd, nullptr);
          (isBulk(peek.data(), size) ? bulk_ : light_).push_back(std::move(it->second));
          watched_.erase(it);
          ready_cv_.notify_all();
        } else if (size > options_.max_header_bytes) {
          ApiResponse response = problem(problems::kHeadersTooLarge,
                                         "the request line and headers are longer than " +
                                             std::to_string(options_.max_header_bytes) + " bytes",
                                         {{"limit", options_.max_header_bytes}});
          refuseRaw(fd, response);
          closeLocked(it);
        }
        // else: the headers are still arriving; edge-triggered, so the next bytes wake us.
      }
      // Connections idle past their keep-alive time, or whose request did not arrive in time.
      const auto now = Clock::now();
      for (auto it = watched_.begin(); it != watched_.end();) {
        const auto next = std::next(it);
        if (it->second->deadline <= now) closeLocked(it);
        it = next;
      }
    }
  }

  // bulk_worker: takes downloads first, other requests when none wait, at a lower CPU
  // priority (nice + 5) than the workers that take only the light requests.
  void work(bool bulk_worker) {
    if (bulk_worker) setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 5);
    while (true) {
      std::unique_ptr<Connection> connection;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        ++idle_workers_;
        ready_cv_.wait(lock, [&] { return stopping_ || !light_.empty() || (bulk_worker && !bulk_.empty()); });
        --idle_workers_;
        if (stopping_) return;
        auto& from = bulk_worker && !bulk_.empty() ? bulk_ : light_;
        connection = std::move(from.front());
        from.pop_front();
        serving_.insert(connection->fd);
      }
      connection->stream.beginRequest(Clock::now() + std::chrono::milliseconds(options_.read_timeout_ms));
      ++connection->requests;
      const bool keep = serve_(*connection) && connection->stream.buffered() == 0;
      std::lock_guard<std::mutex> lock(mutex_);
      serving_.erase(connection->fd);
      if (keep && !stopping_)
        watchLocked(std::move(connection), Clock::now() + std::chrono::milliseconds(options_.keep_alive_ms));
      else
        --open_;  // (connection closes as it goes out of scope)
    }
  }

  const ServerOptions& options_;
  std::function<bool(Connection&)> serve_;
  int epoll_ = -1, wake_ = -1;
  std::mutex mutex_;
  std::condition_variable ready_cv_;
  std::map<int, std::unique_ptr<Connection>> watched_;
  // Connections with a complete request, waiting for a worker: light requests (status, lists,
  // submissions) and bulk ones (a job's or sweep's outputs: series, spectra, plots, tables).
  // A quarter of the workers (at least one, unless there is only one) take only light ones,
  // so downloads never hold every worker and a status poll does not wait behind them.
  std::deque<std::unique_ptr<Connection>> light_, bulk_;
  std::set<int> serving_;  // sockets a worker is serving now
  std::size_t open_ = 0;
  std::size_t idle_workers_ = 0;  // workers waiting for a connection
  bool started_ = false, stopping_ = false;
  std::thread watcher_;
  std::vector<std::thread> workers_;
};

// httplib's accepting loop hands each socket to its task queue; this one runs the hand-off
// at once on the accepting thread, and the hand-off (process_and_close_socket, overridden)
// gives the socket to the connection pool. The pool's threads, not httplib's, serve it.
class InlineQueue final : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};


class HttpServer final : public httplib::Server {
 public:
  explicit HttpServer(ConnectionPool* pool) : pool_(pool) {}
  void setPool(ConnectionPool* pool) { pool_ = pool; }

  // One request on a connection; true when the connection may be kept.
  bool serveOne(Connection& connection, bool last) {
    t_close_after = false;
    t_pending.reset();
    bool connection_closed = false;
    const bool ok = process_request(connection.stream, last, connection_closed,
                                    [](httplib::Request& req) { req.ranges.clear(); });
    return ok && !connection_closed && !t_close_after && !last;
  }

 private:
  bool process_and_close_socket(socket_t sock) override {
    pool_->add(sock);
    return true;
  }
  ConnectionPool* pool_;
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
        server(nullptr),
        pool(options, [this](Connection& c) {
          return server.serveOne(c, c.requests >= std::max(1, options.keep_alive_requests));
        }) {
    server.setPool(&pool);
  }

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
  HttpServer server;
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

  static void send(ApiResponse&& response, httplib::Response& res) {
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
    if (!res.body.empty() || res.is_chunked_content_provider_ || res.content_length_ > 0)
      return httplib::Server::HandlerResponse::Unhandled;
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
    server.new_task_queue = [] { return new InlineQueue; };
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
