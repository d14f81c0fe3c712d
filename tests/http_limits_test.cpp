// What a client can make the real sandpile-server do (issue 13): regression tests for the
// findings against the HTTP layer, over raw sockets to 127.0.0.1 on a free port. Every loop is
// bounded in count and time; no test asserts a duration (the load figures are in
// scripts/load-bench.sh); the generous waits only tell "answered" from "held".
//   finding 5: many ranges -> the document once (200), one range -> 206;
//   finding 6: a body on a route that takes none is refused unread and the connection closed;
//   finding 8: idle keep-alive connections do not hold the workers;
//   431 for over-long headers, 503 + Retry-After when the queue is full, and exposure: no
//   token on a non-loopback address is refused, the token from $SANDPILE_TOKEN or a file,
//   Host checked against the bound name (DNS rebinding).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "http_curl.h"
#include "server_harness.h"

namespace {

using namespace sandpile::test::http;
using sandpile::test::ServerProcess;
using sandpile::test::TempDir;
using sandpile::test::kServer;

// ---- A raw connection ---------------------------------------------------------------------

class Socket {
 public:
  explicit Socket(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  }
  ~Socket() { ::close(fd_); }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  bool connected() const { return connected_; }
  // This end's port (the remote port of the server's end).
  int localPort() const {
    sockaddr_in address{};
    socklen_t length = sizeof address;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) return -1;
    return ntohs(address.sin_port);
  }
  // Sends all of text unless the peer closes or it stalls for timeout; the bytes sent.
  std::size_t send(const std::string& text, std::chrono::milliseconds timeout = 5s) {
    std::size_t sent = 0;
    while (sent < text.size()) {
      pollfd p{fd_, POLLOUT, 0};
      if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0 || (p.revents & (POLLERR | POLLHUP))) break;
      const ssize_t n = ::send(fd_, text.data() + sent, text.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n <= 0) break;
      sent += static_cast<std::size_t>(n);
    }
    return sent;
  }
  // One response: reads until the headers and Content-Length bytes of body are in, the peer
  // closes, or timeout.
  HttpResult response(std::chrono::milliseconds timeout = 10s) {
    std::string raw;
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      const std::size_t end = raw.find("\r\n\r\n");
      if (end != std::string::npos) {
        const HttpResult parsed = parseResponse(raw);
        const std::string length = parsed.header("content-length");
        if (!length.empty() && raw.size() >= end + 4 + std::stoul(length)) break;
      }
      pollfd p{fd_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (::poll(&p, 1, static_cast<int>(std::max<long long>(1, left.count()))) <= 0) break;
      char buffer[65536];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) {
        closed_ = true;
        break;
      }
      raw.append(buffer, static_cast<std::size_t>(n));
    }
    return parseResponse(raw);
  }
  // Whether the peer has closed the connection (waits up to timeout for it).
  bool closedByPeer(std::chrono::milliseconds timeout = 5s) {
    if (closed_) return true;
    const auto deadline = Clock::now() + timeout;
    char buffer[65536];
    while (Clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) return true;
    }
    return false;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
};

int portOf(const ServerProcess& server) {
  return std::stoi(server.url().substr(server.url().rfind(':') + 1));
}

// ---- Where the server has a connection, as /proc shows it ------------------------------------
// The server's connection pool (server/http: a watcher epoll for the connections whose request
// is still arriving or that are idle, a queue, the workers): a test waits for a connection to
// be where it needs it instead of sleeping.

// The server's end of a connection, from /proc/net/tcp: the bytes it has not read and its
// socket's inode (0 until the server accepts it).
struct ServerEnd {
  bool found = false;
  unsigned long unread = 0;
  unsigned long inode = 0;
};
ServerEnd serverEnd(int server_port, int client_port) {
  ServerEnd end;
  std::ifstream in("/proc/net/tcp");
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string sl, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
    if (!(f >> sl >> local >> remote >> state >> queues >> timer >> retransmits >> uid >> timeout >> inode)) continue;
    const auto port = [](const std::string& address) {
      return std::stoi(address.substr(address.find(':') + 1), nullptr, 16);
    };
    if (state != "01" || port(local) != server_port || port(remote) != client_port) continue;  // 01: established
    end.found = true;
    end.unread = std::stoul(queues.substr(queues.find(':') + 1), nullptr, 16);  // tx_queue:rx_queue
    end.inode = std::stoul(inode);
  }
  return end;
}

// The server's file descriptors: the one of the socket with this inode (-1 if none), and
// those its epoll instances watch (the pool's watcher is the server's only epoll).
struct ServerFds {
  int socket = -1;
  std::set<int> watched;
};
ServerFds serverFds(pid_t pid, unsigned long inode) {
  namespace fs = std::filesystem;
  ServerFds fds;
  const fs::path proc = "/proc/" + std::to_string(pid);
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(proc / "fd", ec)) {
    const std::string target = fs::read_symlink(entry.path(), ec).string();
    const int fd = std::atoi(entry.path().filename().c_str());
    if (target == "socket:[" + std::to_string(inode) + "]") fds.socket = fd;
    if (target != "anon_inode:[eventpoll]") continue;
    std::ifstream info(proc / "fdinfo" / entry.path().filename());
    std::string line;
    while (std::getline(info, line))
      if (line.rfind("tfd:", 0) == 0) fds.watched.insert(std::atoi(line.c_str() + 4));
  }
  return fds;
}

enum class Where { Elsewhere, Watched, Queued, OnAWorker };
// Where the server has the connection: not accepted or closed (Elsewhere); watched for its
// request; its request complete and waiting for a worker (out of the watcher, unread: it was
// only peeked); on a worker (out of the watcher, read).
Where whereIs(const ServerProcess& server, int server_port, const Socket& connection) {
  const ServerEnd end = serverEnd(server_port, connection.localPort());
  if (!end.found || end.inode == 0) return Where::Elsewhere;
  const ServerFds fds = serverFds(server.pid(), end.inode);
  if (fds.socket < 0) return Where::Elsewhere;
  if (fds.watched.count(fds.socket)) return Where::Watched;
  return end.unread > 0 ? Where::Queued : Where::OnAWorker;
}

::testing::AssertionResult waitUntilWhere(const ServerProcess& server, int server_port, const Socket& connection,
                                          Where where, const std::string& what) {
  return sandpile::test::waitUntil([&] { return whereIs(server, server_port, connection) == where; }, 60s, what);
}

std::string getRequest(const std::string& target, const std::string& extra = "") {
  return "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra + "\r\n";
}

json quickSpec() {
  return {{"scene", {{"table_width", 20}, {"feed", {{"interval", 5}}}}},
          {"run", {{"duration", 30}, {"transient", 5}, {"sample_interval", 0.1}, {"seed", 1}}},
          {"analysis", {{"spectrum", {{"segment_length", 10}}}, {"fit", {{"f_lo", 0.15}, {"f_hi", 2}}}}}};
}

// ---- Findings 5 and 6: ranges and bodies ----------------------------------------------------

TEST(HttpLimits, ManyRangesGiveTheDocumentOnceAndABodyWhereNoneIsTakenIsNotRead) {
  TempDir dir;
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const HttpResult created = postText(server.url(), dir.path, quickSpec().dump());
  ASSERT_EQ(created.status, 201) << created.raw;
  const std::string id = created.document().value("jobID", "");
  const json done = pollJob(server.url(), id, [](const json& d) {
    return hasStatus(d, "successful") || hasStatus(d, "failed") || hasStatus(d, "dismissed");
  }, 120s);
  ASSERT_TRUE(hasStatus(done, "successful")) << done.dump();

  const HttpResult whole = get(server.url() + "/jobs/" + id + "/results");
  ASSERT_EQ(whole.status, 200);
  const std::size_t size = whole.body.size();
  // 2000 ranges "0-" (finding 5: each was a copy of the body): the document once.
  std::string ranges = "bytes=0-";
  for (int i = 0; i < 1999; ++i) ranges += ",0-";
  Socket many(portOf(server));
  ASSERT_TRUE(many.connected());
  many.send(getRequest("/jobs/" + id + "/results", "Range: " + ranges + "\r\n"));
  const HttpResult r = many.response();
  EXPECT_EQ(r.status, 200) << r.raw.substr(0, 500);
  EXPECT_EQ(r.body.size(), size);
  EXPECT_EQ(r.body, whole.body);
  const HttpResult one = get(server.url() + "/jobs/" + id + "/results", {"-H", "Range: bytes=10-19"});
  EXPECT_EQ(one.status, 206);
  EXPECT_EQ(one.body, whole.body.substr(10, 10));
  EXPECT_EQ(one.header("content-range"), "bytes 10-19/" + std::to_string(size));
  expectProblem(get(server.url() + "/jobs/" + id + "/results", {"-H", "Range: bytes=" + std::to_string(size) + "-"}),
                416, "range-not-satisfiable", "a range past the end");

  // Finding 6: a chunked PUT /health of 64 MiB. The server answers 405 from the headers and
  // closes; the client cannot push more than the kernel's buffers before it is cut off.
  Socket put(portOf(server));
  ASSERT_TRUE(put.connected());
  put.send("PUT /health HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n");
  const HttpResult refused = put.response();
  expectProblem(refused, 405, "method-not-allowed", "chunked PUT /health");
  EXPECT_EQ(refused.header("connection"), "close");
  const std::string chunk = "10000\r\n" + std::string(0x10000, 'x') + "\r\n";
  std::size_t pushed = 0;
  for (int i = 0; i < 1024; ++i) {  // 64 MiB at most
    const std::size_t n = put.send(chunk, 2s);
    pushed += n;
    if (n < chunk.size()) break;
  }
  EXPECT_LT(pushed, std::size_t(16) << 20) << "the server kept reading the body";
  EXPECT_TRUE(put.closedByPeer());
  // A GET announcing a body of a terabyte: refused at once, unread.
  Socket huge(portOf(server));
  huge.send(getRequest("/jobs", "Content-Length: 1000000000000\r\n"));
  const HttpResult body = huge.response();
  expectProblem(body, 400, "body-not-allowed", "GET with a body");
  EXPECT_TRUE(huge.closedByPeer());
  // And the server still answers.
  EXPECT_EQ(get(server.url() + "/health").status, 200);
}

// ---- Finding 8, header limits and the full queue ---------------------------------------------

TEST(HttpLimits, IdleKeepAliveConnectionsDoNotHoldTheWorkers) {
  TempDir dir;
  // Two HTTP workers, idle connections kept a minute: with a thread held per connection (the
  // old design) the poll below would wait for a minute, past its 20 s limit.
  ServerProcess server(dir.path, {"--http-threads", "2", "--keep-alive-ms", "60000"});
  ASSERT_TRUE(server.started()) << server.log();
  std::vector<std::unique_ptr<Socket>> idle;
  for (int i = 0; i < 20; ++i) {
    idle.push_back(std::make_unique<Socket>(portOf(server)));
    ASSERT_TRUE(idle.back()->connected());
    idle.back()->send(getRequest("/health"));
    ASSERT_EQ(idle.back()->response().status, 200) << "connection " << i;
  }
  // Twenty connections idle, open, each waiting for its next request; two more clients that
  // send only half their headers (a slow client).
  Socket slow1(portOf(server)), slow2(portOf(server));
  slow1.send("GET /health HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  slow2.send("GET /jobs HTTP/1.1\r\n");
  for (const Socket* slow : {&slow1, &slow2})  // watched, on no worker
    ASSERT_TRUE(waitUntilWhere(server, portOf(server), *slow, Where::Watched, "a slow client in the watcher"));
  for (int i = 0; i < 5; ++i) {
    const HttpResult poll = get(server.url() + "/jobs?limit=1", {"--max-time", "20"});
    EXPECT_EQ(poll.status, 200) << "poll " << i << ": " << poll.raw.substr(0, 300);
  }
  // The idle connections were kept all along, and serve their next request.
  for (std::size_t i = 0; i < idle.size(); ++i) {
    idle[i]->send(getRequest("/health"));
    EXPECT_EQ(idle[i]->response().status, 200) << "connection " << i;
  }
  // The slow client finishes its headers and is answered.
  slow1.send("\r\n");
  EXPECT_EQ(slow1.response().status, 200);
}

TEST(HttpLimits, OverLongHeadersAre431AndAFullQueueIs503WithRetryAfter) {
  TempDir dir;
  ServerProcess server(dir.path, {"--http-threads", "1", "--http-queue", "1", "--read-timeout-ms", "3000",
                                  "--max-header-bytes", "2048", "--retry-after", "2"});
  ASSERT_TRUE(server.started()) << server.log();
  const int port = portOf(server);
  {
    Socket big(port);
    big.send(getRequest("/health", "X-Padding: " + std::string(3000, 'a') + "\r\n"));
    const HttpResult r = big.response();
    expectProblem(r, 431, "headers-too-large", "3000-byte header over a 2048-byte limit");
    EXPECT_TRUE(big.closedByPeer());
    // Many small headers add up the same way.
    Socket many(port);
    std::string headers;
    for (int i = 0; i < 200; ++i) headers += "X-H" + std::to_string(i) + ": 0123456789\r\n";
    many.send(getRequest("/health", headers));
    expectProblem(many.response(), 431, "headers-too-large", "200 headers");
  }
  // The one worker: held by a POST whose body does not come (until the 3 s read timeout).
  Socket holder(port);
  holder.send("POST /jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
              "Content-Length: 100\r\n\r\n{\"scene\"");
  ASSERT_TRUE(waitUntilWhere(server, port, holder, Where::OnAWorker, "the POST on the worker"));
  Socket queued(port);  // the queue's one place
  queued.send(getRequest("/health"));
  ASSERT_TRUE(waitUntilWhere(server, port, queued, Where::Queued, "the GET in the queue"));
  Socket refused(port);
  refused.send(getRequest("/health"));
  const HttpResult busy = refused.response();
  expectProblem(busy, 503, "overloaded", "worker busy, queue full");
  EXPECT_EQ(busy.header("retry-after"), "2");
  EXPECT_TRUE(refused.closedByPeer());
  // The holder's request times out; the queued one is then served.
  const HttpResult later = queued.response(15s);
  EXPECT_EQ(later.status, 200) << later.raw;
  EXPECT_EQ(get(server.url() + "/health").status, 200);
}

TEST(HttpLimits, StoppingDoesNotWaitForIdleConnectionsOrRequestsStillArriving) {
  TempDir dir;
  // A minute for a request to arrive and for idle connections: a stop that waited for either
  // would take that long.
  ServerProcess server(dir.path, {"--read-timeout-ms", "60000", "--keep-alive-ms", "60000"});
  ASSERT_TRUE(server.started()) << server.log();
  std::vector<std::unique_ptr<Socket>> idle;
  for (int i = 0; i < 10; ++i) {
    idle.push_back(std::make_unique<Socket>(portOf(server)));
    idle.back()->send(getRequest("/health"));
    ASSERT_EQ(idle.back()->response().status, 200);
  }
  Socket holder(portOf(server));  // a worker reading a body that does not come
  holder.send("POST /jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
              "Content-Length: 100\r\n\r\n{");
  ASSERT_TRUE(waitUntilWhere(server, portOf(server), holder, Where::OnAWorker, "the POST on a worker"));
  // The bound is the promise (docs/reliability.md: stopping does not wait for them; they are
  // allowed a minute here): the exit takes milliseconds, so a loaded machine keeps 10 s.
  EXPECT_TRUE(server.stopWithin(10s)) << server.log();
}

// ---- Exposure ---------------------------------------------------------------------------------

TEST(HttpExposure, NoTokenOnANonLoopbackAddressIsRefusedAndTheTokenComesFromEnvOrFile) {
  TempDir dir;
  // Refused before it binds anything (exit 2, the reason on stderr).
  std::string out;
  const std::string db = (dir.path / "x.db").string();
  EXPECT_EQ(sandpile::test::runCommand(kServer + " --host 0.0.0.0 --port 0 --db " + db, &out), 2) << out;
  EXPECT_NE(out.find("--insecure"), std::string::npos) << out;
  // Each HTTP limit option is checked, naming the option, the value and the range.
  out.clear();
  EXPECT_EQ(sandpile::test::runCommand(kServer + " --port 0 --db " + db + " --http-threads 0", &out), 2) << out;
  EXPECT_NE(out.find("--http-threads: value '0'; allowed an integer in [1, 256]"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(sandpile::test::runCommand(kServer + " --port 0 --db " + db + " --max-header-bytes 100k", &out), 2) << out;
  EXPECT_NE(out.find("--max-header-bytes: value '100k'"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(sandpile::test::runCommand(kServer + " --port 0 --db " + db + " --token-file " +
                                           (dir.path / "missing").string(), &out), 2) << out;

  // The token from a file: every route but /health needs it; Host is not checked then.
  const fs::path token_file = dir.path / "token";
  std::ofstream(token_file) << "file-token-123\n";
  {
    ServerProcess server(dir.path, {"--token-file", token_file.string()});
    ASSERT_TRUE(server.started()) << server.log();
    expectProblem(get(server.url() + "/jobs"), 401, "unauthorized", "no token");
    EXPECT_EQ(get(server.url() + "/jobs", {"-H", "Authorization: Bearer file-token-123"}).status, 200);
    EXPECT_EQ(get(server.url() + "/jobs", {"-H", "Authorization: Bearer file-token-123", "-H",
                                           "Host: sandpile.lan:1"}).status, 200);
  }
  // From $SANDPILE_TOKEN (the child inherits the environment).
  ::setenv("SANDPILE_TOKEN", "env-token-456", 1);
  {
    ServerProcess server(dir.path);
    ::unsetenv("SANDPILE_TOKEN");
    ASSERT_TRUE(server.started()) << server.log();
    expectProblem(get(server.url() + "/jobs"), 401, "unauthorized", "no token");
    EXPECT_EQ(get(server.url() + "/jobs", {"-H", "Authorization: Bearer env-token-456"}).status, 200);
  }
  ::unsetenv("SANDPILE_TOKEN");
  // No token: Host must name the loopback address it is bound to (DNS rebinding).
  ServerProcess open(dir.path);
  ASSERT_TRUE(open.started()) << open.log();
  EXPECT_EQ(get(open.url() + "/jobs").status, 200);
  EXPECT_EQ(get(open.url() + "/jobs", {"-H", "Host: localhost:" + std::to_string(portOf(open))}).status, 200);
  expectProblem(get(open.url() + "/jobs", {"-H", "Host: attacker.example:" + std::to_string(portOf(open))}),
                421, "misdirected-request", "rebound DNS name");
  expectProblem(get(open.url() + "/health", {"-H", "Host: attacker.example"}), 421, "misdirected-request",
                "rebound DNS name on /health");
}

}  // namespace
