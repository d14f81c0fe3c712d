// GuardedServer (server/http/guarded_server.h) against the cpp-httplib it is built with: what the
// server's connection handling relies on below the library's public API. A failure here means
// the library changed under it (read guarded_server.h before upgrading cpp-httplib); the
// signatures themselves are checked when guarded_server.cpp compiles.
#include "guarded_server.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace sandpile {
namespace {

// An httplib::Stream over a string: what the server reads from it, and what it writes.
class StringStream final : public httplib::Stream {
 public:
  explicit StringStream(std::string input) : input_(std::move(input)) {}

  bool is_readable() const override { return read_ < input_.size(); }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, std::size_t size) override {
    const std::size_t n = std::min(size, input_.size() - read_);
    std::memcpy(ptr, input_.data() + read_, n);
    read_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, std::size_t size) override {
    output_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 40000;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 8080;
  }
  socket_t socket() const override { return INVALID_SOCKET; }

  std::size_t consumed() const { return read_; }
  const std::string& output() const { return output_; }

 private:
  std::string input_;
  std::size_t read_ = 0;
  std::string output_;
};

httplib::Server::HandlerResponse answer(httplib::Response& res, const std::string& body) {
  res.set_content(body, "text/plain");
  return httplib::Server::HandlerResponse::Handled;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// What the workers rely on: one call reads one request and no more (no body that the pre-routing
// handler did not ask for, not the next pipelined request), runs setup_request (which drops the
// byte ranges) before the handlers, and writes the whole response to the stream it was given.
TEST(GuardedServer, ServesExactlyOneRequestAndReadsNoBodyThePreRoutingHandlerDidNotAskFor) {
  GuardedServer server([](socket_t) { ADD_FAILURE() << "nothing is accepted here"; });
  std::vector<std::string> paths;
  std::vector<std::size_t> ranges;
  server.set_pre_routing_handler([&](const httplib::Request& req, httplib::Response& res) {
    paths.push_back(req.path);
    ranges.push_back(req.ranges.size());
    return answer(res, "0123456789");
  });

  const std::string headers =
      "GET /ranged HTTP/1.1\r\nHost: a\r\nRange: bytes=0-1,4-5\r\nContent-Length: 5\r\n\r\n";
  StringStream ranged(headers + "hello");
  bool closed = false;
  EXPECT_TRUE(server.serveRequest(ranged, false, closed));
  EXPECT_FALSE(closed);
  ASSERT_EQ(paths, std::vector<std::string>{"/ranged"});
  EXPECT_EQ(ranges[0], 0u) << "setup_request no longer runs between parsing and the handlers";
  EXPECT_EQ(ranged.consumed(), headers.size()) << "httplib read a body nobody asked for";
  const std::string& out = ranged.output();
  EXPECT_EQ(out.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << out;  // 200, not 206: no ranges left
  EXPECT_TRUE(contains(out, "Content-Length: 10\r\n")) << out;
  EXPECT_TRUE(contains(out, "\r\n\r\n0123456789")) << out;
  EXPECT_FALSE(contains(out, "Content-Range")) << out;
  EXPECT_FALSE(contains(out, "Connection: close")) << out;

  // Two pipelined requests: one per call, the second call taking up where the first stopped.
  const std::string first = "GET /first HTTP/1.1\r\nHost: a\r\n\r\n";
  const std::string second = "GET /second HTTP/1.1\r\nHost: a\r\n\r\n";
  StringStream pipelined(first + second);
  EXPECT_TRUE(server.serveRequest(pipelined, false, closed));
  EXPECT_EQ(paths.back(), "/first");
  EXPECT_EQ(pipelined.consumed(), first.size()) << "httplib read into the next request";
  EXPECT_TRUE(server.serveRequest(pipelined, false, closed));
  EXPECT_EQ(paths.back(), "/second");
  EXPECT_EQ(pipelined.consumed(), first.size() + second.size());
  EXPECT_EQ(paths.size(), 3u);
}

// What the adapter relies on to close a connection: close_connection writes "Connection: close",
// a client's own "Connection: close" sets connection_closed, and the logger sees every response
// written (http_api.cpp learns from it that a response closes the connection).
TEST(GuardedServer, CloseIsWrittenAndReportedAndTheLoggerSeesEveryResponse) {
  GuardedServer server([](socket_t) {});
  std::vector<std::string> logged;
  server.set_logger([&](const httplib::Request&, const httplib::Response& res) {
    logged.push_back(res.get_header_value("Connection"));
  });
  server.set_pre_routing_handler([](const httplib::Request&, httplib::Response& res) { return answer(res, "x"); });

  struct Served {
    bool ok = false, closed = false;
    std::string output;
  };
  const auto serve = [&](const std::string& input, bool close_connection) {
    StringStream stream(input);
    Served served;
    served.ok = server.serveRequest(stream, close_connection, served.closed);
    served.output = stream.output();
    return served;
  };
  const std::string get = "GET / HTTP/1.1\r\nHost: a\r\n";

  const Served last = serve(get + "\r\n", true);  // the connection's last request
  EXPECT_TRUE(last.ok);
  EXPECT_TRUE(contains(last.output, "Connection: close\r\n")) << last.output;
  const Served asks = serve(get + "Connection: close\r\n\r\n", false);  // the client closes
  EXPECT_TRUE(asks.ok);
  EXPECT_TRUE(asks.closed);
  const Served kept = serve(get + "\r\n", false);
  EXPECT_TRUE(kept.ok);
  EXPECT_FALSE(kept.closed);
  EXPECT_FALSE(contains(kept.output, "Connection: close")) << kept.output;
  EXPECT_EQ(logged, (std::vector<std::string>{"close", "close", ""}));

  // Nothing to read (the client closed): false, nothing written or logged.
  const Served gone = serve("", false);
  EXPECT_FALSE(gone.ok);
  EXPECT_TRUE(gone.output.empty());
  EXPECT_EQ(logged.size(), 3u);
}

int connectTo(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0) << std::strerror(errno);
  timeval timeout{60, 0};  // a guard against a hang, not a wait: every read below has its data
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  return fd;
}

int portOf(int fd, bool local) {
  sockaddr_in address{};
  socklen_t length = sizeof address;
  const int got = local ? getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length)
                        : getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length);
  return got == 0 ? ntohs(address.sin_port) : -1;
}

// What the connection pool relies on: httplib's accept loop calls the override once for every
// accepted socket, on the accepting thread, reads nothing from it first, and neither closes
// it nor touches it afterwards.
TEST(GuardedServer, HandsEachAcceptedSocketOverOnTheAcceptingThreadUnreadAndOpen) {
  std::mutex mutex;
  std::condition_variable handed;
  std::vector<std::pair<socket_t, std::thread::id>> accepted;
  GuardedServer server([&](socket_t sock) {
    std::lock_guard lock(mutex);
    accepted.emplace_back(sock, std::this_thread::get_id());
    handed.notify_all();
  });
  const int port = server.bind_to_any_port("127.0.0.1");
  ASSERT_GT(port, 0);
  std::thread listening([&] { server.listen_after_bind(); });
  struct StopOnExit {  // also when an assertion ends the test early
    GuardedServer& server;
    std::thread& listening;
    ~StopOnExit() {
      server.stop();
      listening.join();
    }
  } stop_on_exit{server, listening};
  const auto waitForHandOvers = [&](std::size_t n) {
    std::unique_lock lock(mutex);
    return handed.wait_for(lock, std::chrono::seconds(60), [&] { return accepted.size() >= n; });
  };

  std::map<int, int> client_by_port;  // the client's own port -> its socket
  for (int i = 0; i < 3; ++i) {
    const int client = connectTo(port);
    ASSERT_EQ(::send(client, "ping", 4, MSG_NOSIGNAL), 4);
    client_by_port[portOf(client, true)] = client;
  }
  ASSERT_TRUE(waitForHandOvers(3)) << "the override was not called for every accepted connection";
  // Once a fourth is handed over, the accepting thread is done with the first three.
  const int fourth = connectTo(port);
  ASSERT_TRUE(waitForHandOvers(4));

  for (std::size_t i = 0; i < 3; ++i) {
    const auto [sock, thread] = accepted[i];
    EXPECT_EQ(thread, listening.get_id()) << "the hand-off no longer runs on the accepting thread";
    const auto client = client_by_port.find(portOf(sock, false));
    if (client == client_by_port.end()) {
      ADD_FAILURE() << "socket " << sock << " handed over is not an open accepted connection";
      continue;
    }
    char text[8] = {};
    EXPECT_EQ(::recv(sock, text, 4, MSG_WAITALL), 4) << "httplib read from the socket first";
    EXPECT_EQ(std::string(text, 4), "ping");
    EXPECT_EQ(::send(sock, "pong", 4, MSG_NOSIGNAL), 4);
    EXPECT_EQ(::recv(client->second, text, 4, MSG_WAITALL), 4);
    EXPECT_EQ(std::string(text, 4), "pong");
    EXPECT_EQ(::recv(client->second, text, 1, MSG_DONTWAIT), -1) << "httplib closed the socket";
    EXPECT_TRUE(errno == EAGAIN || errno == EWOULDBLOCK) << std::strerror(errno);
  }

  for (const auto& [sock, thread] : accepted) ::close(sock);
  for (const auto& [client_port, client] : client_by_port) ::close(client);
  ::close(fourth);
}

}  // namespace
}  // namespace sandpile
