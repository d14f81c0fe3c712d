// The HTTP server's connections (connection_pool.h): the watcher, the workers and the sockets
// they read and write, with the limits of ServerOptions.
#include "connection_pool.h"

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
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <string_view>
#include <utility>

#include "api_handlers.h"

namespace sandpile {
namespace {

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

}  // namespace

// ---- One connection's socket ------------------------------------------------------------

bool ConnectionSocket::readable() const { return buffered() > 0 || waitFor(POLLIN, remainingReadMs()); }

bool ConnectionSocket::writable() const { return waitFor(POLLOUT, write_timeout_ms_); }

ssize_t ConnectionSocket::read(char* ptr, std::size_t size) {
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

ssize_t ConnectionSocket::write(const char* ptr, std::size_t size) {
  while (true) {
    const ssize_t n = ::send(fd_, ptr, size, MSG_NOSIGNAL);
    if (n >= 0) return n;
    if (errno == EINTR) continue;
    if ((errno != EAGAIN && errno != EWOULDBLOCK) || !waitFor(POLLOUT, write_timeout_ms_)) return -1;
  }
}

int ConnectionSocket::remainingReadMs() const {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(read_deadline_ - Clock::now());
  return static_cast<int>(std::max<long long>(0, left.count()));
}

bool ConnectionSocket::waitFor(short events, int timeout_ms) const {
  pollfd p{fd_, events, 0};
  while (true) {
    const int n = ::poll(&p, 1, timeout_ms);
    if (n < 0 && errno == EINTR) continue;
    return n > 0 && (p.revents & (events | POLLHUP | POLLERR));
  }
}

void ConnectionSocket::address(bool local, std::string& ip, int& port) const {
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

Connection::~Connection() {
  ::shutdown(fd, SHUT_RDWR);
  ::close(fd);
}

// ---- The connections: a watcher for the ones waiting, workers for the ones served ---------

ConnectionPool::ConnectionPool(const ServerOptions& options, std::function<bool(Connection&)> serve)
    : options_(options), serve_(std::move(serve)) {
  epoll_ = epoll_create1(EPOLL_CLOEXEC);
  wake_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.fd = wake_;
  epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &event);
}

ConnectionPool::~ConnectionPool() {
  stop();
  ::close(wake_);
  ::close(epoll_);
}

void ConnectionPool::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (started_) return;
  started_ = true;
  watcher_ = std::thread([this] { watch(); });
  const int n = std::max(1, options_.http_threads);
  const int light_only = n == 1 ? 0 : std::max(1, n / 4);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this, bulk = i >= light_only] { work(bulk); });
}

void ConnectionPool::stop() {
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

void ConnectionPool::add(int fd) {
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

void ConnectionPool::watchLocked(std::unique_ptr<Connection> connection, Clock::time_point deadline) {
  connection->deadline = deadline;
  const int fd = connection->fd;
  watched_[fd] = std::move(connection);
  epoll_event event{};
  event.events = EPOLLIN | EPOLLRDHUP | EPOLLET;
  event.data.fd = fd;
  epoll_ctl(epoll_, EPOLL_CTL_ADD, fd, &event);  // an event comes at once if data is there
}

void ConnectionPool::closeLocked(std::map<int, std::unique_ptr<Connection>>::iterator it) {
  epoll_ctl(epoll_, EPOLL_CTL_DEL, it->first, nullptr);
  watched_.erase(it);
  --open_;
}

void ConnectionPool::watch() {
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
void ConnectionPool::work(bool bulk_worker) {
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
    connection->socket.beginRequest(Clock::now() + std::chrono::milliseconds(options_.read_timeout_ms));
    ++connection->requests;
    const bool keep = serve_(*connection) && connection->socket.buffered() == 0;
    std::lock_guard<std::mutex> lock(mutex_);
    serving_.erase(connection->fd);
    if (keep && !stopping_)
      watchLocked(std::move(connection), Clock::now() + std::chrono::milliseconds(options_.keep_alive_ms));
    else
      --open_;  // (connection closes as it goes out of scope)
  }
}

}  // namespace sandpile
