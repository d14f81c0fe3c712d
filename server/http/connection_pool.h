// The HTTP server's connections (docs/reliability.md "How a request is served"), owned here so
// that cpp-httplib's own loop, which keeps a pool thread for the whole life of a keep-alive
// connection (issue 13, finding 8), never holds one: an accepted socket goes to a watcher
// (epoll) and reaches a worker only once its request line and headers have arrived complete
// (peeked, not read), within max_header_bytes (else 431, answered by the watcher); after the
// response it goes back to the watcher. Idle and slow-header clients hold no worker. A complete
// request that finds every worker busy waits in a bounded queue; when the queue is full, or
// max_connections are open, it is answered 503 with Retry-After. Downloads of outputs (series,
// spectra, plots, tables) are served by at most 3/4 of the workers, at a lower CPU priority,
// so that a status poll never waits behind them.
//
// No HTTP library here: a worker hands the connection to the serve function it was given
// (http_api.cpp, which serves one request with cpp-httplib over the connection's socket).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "http_api.h"  // ServerOptions

namespace sandpile {

// One connection's socket, non-blocking, read through a buffer of its own: the reads of one
// request share one deadline (beginRequest), each write waits at most write_timeout_ms.
class ConnectionSocket {
 public:
  using Clock = std::chrono::steady_clock;

  ConnectionSocket(int fd, int write_timeout_ms) : fd_(fd), write_timeout_ms_(write_timeout_ms) {}

  void beginRequest(Clock::time_point read_deadline) { read_deadline_ = read_deadline; }
  std::size_t buffered() const { return end_ - begin_; }

  // Bytes buffered, or some arrive before the read deadline.
  bool readable() const;
  // The socket takes bytes within the write timeout.
  bool writable() const;
  // As recv and send, waiting within the deadline or the timeout; -1 past it or on an error, 0
  // at the end of the stream.
  ssize_t read(char* ptr, std::size_t size);
  ssize_t write(const char* ptr, std::size_t size);
  // The local or the remote address and port (left as they are when unknown).
  void address(bool local, std::string& ip, int& port) const;
  int fd() const { return fd_; }

 private:
  int remainingReadMs() const;
  bool waitFor(short events, int timeout_ms) const;

  int fd_;
  int write_timeout_ms_;
  Clock::time_point read_deadline_ = Clock::now();
  char buffer_[4096];
  std::size_t begin_ = 0, end_ = 0;
};

// An open connection; closes its socket when destroyed.
struct Connection {
  Connection(int f, int write_timeout_ms) : fd(f), socket(f, write_timeout_ms) {}
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  int fd;
  ConnectionSocket socket;
  ConnectionSocket::Clock::time_point deadline;  // while watched: closed if no complete request by then
  int requests = 0;
};

// A watcher for the connections waiting, workers for the ones served.
class ConnectionPool {
 public:
  using Clock = ConnectionSocket::Clock;

  // serve: one request on the connection; true when the connection may be kept. options must
  // outlive the pool.
  ConnectionPool(const ServerOptions& options, std::function<bool(Connection&)> serve);
  ~ConnectionPool();
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  // Starts the watcher and the workers (once).
  void start();
  // Stops them: idle connections are closed, requests still arriving end now, responses being
  // written finish (each write bounded by the write timeout).
  void stop();
  // From the accepting thread: a new connection, watched until its first request arrives (or
  // answered 503 and closed when max_connections are open).
  void add(int fd);

 private:
  void watchLocked(std::unique_ptr<Connection> connection, Clock::time_point deadline);
  void closeLocked(std::map<int, std::unique_ptr<Connection>>::iterator it);
  void watch();
  void work(bool bulk_worker);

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

}  // namespace sandpile
