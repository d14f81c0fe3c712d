// A real browser for the browser view's tests (tests/ui_browser_test.cpp): Debian's
// chromium-headless-shell as a child process, driven over its DevTools protocol through a
// small WebSocket client (RFC 6455: masked text frames out, text/continuation/ping/close in).
// Every event the page sends is kept (script exceptions, console and log entries, network
// requests and responses) so that a test can assert what the browser saw.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "server_harness.h"
#include "test_support.h"

namespace sandpile::test {

// The browser's binary: /usr/bin/chromium-headless-shell or what the package installed
// (dpkg -L); empty when there is none.
inline std::string findHeadlessShell() {
  namespace fs = std::filesystem;
  for (const char* path : {"/usr/bin/chromium-headless-shell", "/usr/lib/chromium/headless_shell",
                           "/usr/lib/chromium-headless-shell/headless_shell"})
    if (fs::exists(path)) return path;
  std::string listing;
  if (runCommand("dpkg -L chromium-headless-shell", &listing) != 0) return "";
  std::istringstream lines(listing);
  for (std::string line; std::getline(lines, line);) {
    const std::string name = fs::path(line).filename().string();
    if ((name == "headless_shell" || name == "chromium-headless-shell") && fs::is_regular_file(line) &&
        access(line.c_str(), X_OK) == 0)
      return line;
  }
  return "";
}

// One WebSocket to a DevTools endpoint (ws://127.0.0.1:PORT/PATH).
class DevToolsSocket {
 public:
  using json = nlohmann::json;

  explicit DevToolsSocket(const std::string& ws_url) {
    const std::string prefix = "ws://127.0.0.1:";
    if (ws_url.rfind(prefix, 0) != 0) throw std::runtime_error("not a local ws:// URL: " + ws_url);
    const std::size_t slash = ws_url.find('/', prefix.size());
    const int port = std::stoi(ws_url.substr(prefix.size(), slash - prefix.size()));
    const std::string path = ws_url.substr(slash);
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
      throw std::runtime_error("cannot connect to " + ws_url);
    sendAll("GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
            "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: c2FuZHBpbGUtdWktdGVzdA==\r\n"
            "Sec-WebSocket-Version: 13\r\n\r\n");
    std::string head;
    while (head.find("\r\n\r\n") == std::string::npos) head += readSome(std::chrono::seconds(10));
    if (head.find(" 101 ") == std::string::npos) throw std::runtime_error("no WebSocket upgrade: " + head);
    buffer_ = head.substr(head.find("\r\n\r\n") + 4);
  }
  ~DevToolsSocket() {
    if (fd_ >= 0) close(fd_);
  }
  DevToolsSocket(const DevToolsSocket&) = delete;
  DevToolsSocket& operator=(const DevToolsSocket&) = delete;

  // Calls a DevTools method and returns its result; events that arrive meanwhile are kept.
  json call(const std::string& method, const json& params = json::object(),
            std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    const int id = ++next_id_;
    sendFrame(json{{"id", id}, {"method", method}, {"params", params}}.dump());
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) throw std::runtime_error("no answer to " + method);
      const auto message = readMessage(left);
      if (!message) continue;
      if (message->value("id", 0) == id) {
        if (message->contains("error")) throw std::runtime_error(method + ": " + (*message)["error"].dump());
        return message->value("result", json::object());
      }
      if (message->contains("method")) events.push_back(*message);
    }
  }

  // Reads the events that have arrived (within `wait`).
  void drain(std::chrono::milliseconds wait = std::chrono::milliseconds(0)) {
    while (auto message = readMessage(wait)) {
      if (message->contains("method")) events.push_back(*message);
      wait = std::chrono::milliseconds(0);
    }
  }

  std::vector<json> events;

 private:
  using Clock = std::chrono::steady_clock;

  void sendAll(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("the DevTools socket is closed");
      sent += static_cast<std::size_t>(n);
    }
  }

  // A masked frame (clients must mask, RFC 6455 section 5.3).
  void sendFrame(const std::string& payload, std::uint8_t opcode = 1) {
    std::string frame(1, static_cast<char>(0x80 | opcode));
    const std::uint64_t n = payload.size();
    if (n < 126) {
      frame += static_cast<char>(0x80 | n);
    } else if (n < 65536) {
      frame += static_cast<char>(0x80 | 126);
      for (int shift : {8, 0}) frame += static_cast<char>((n >> shift) & 0xff);
    } else {
      frame += static_cast<char>(0x80 | 127);
      for (int shift = 56; shift >= 0; shift -= 8) frame += static_cast<char>((n >> shift) & 0xff);
    }
    std::uint8_t mask[4];
    for (auto& byte : mask) byte = static_cast<std::uint8_t>(rng_());
    frame.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < payload.size(); ++i) frame += static_cast<char>(payload[i] ^ mask[i % 4]);
    sendAll(frame);
  }

  std::string readSome(std::chrono::milliseconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return "";
    char chunk[65536];
    const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
    if (n <= 0) throw std::runtime_error("the DevTools socket is closed");
    return std::string(chunk, static_cast<std::size_t>(n));
  }

  // Ensures `count` bytes are buffered, or false when they did not come by deadline.
  bool need(std::size_t count, Clock::time_point deadline) {
    while (buffer_.size() < count) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return false;
      buffer_ += readSome(left);
    }
    return true;
  }

  // One whole message (fragments joined), or nullopt when none came within timeout. A frame
  // once begun is read to its end (up to 30 s more).
  std::optional<json> readMessage(std::chrono::milliseconds timeout) {
    std::string message;
    auto deadline = Clock::now() + timeout;
    while (true) {
      if (!need(2, deadline)) {
        if (message.empty()) return std::nullopt;
        throw std::runtime_error("a DevTools message was cut off");
      }
      deadline = Clock::now() + std::chrono::seconds(30);
      const auto b0 = static_cast<std::uint8_t>(buffer_[0]), b1 = static_cast<std::uint8_t>(buffer_[1]);
      std::uint64_t length = b1 & 0x7f;
      std::size_t header = 2;
      if (length == 126) header = 4;
      if (length == 127) header = 10;
      if (!need(header, deadline)) throw std::runtime_error("a DevTools frame header was cut off");
      if (header > 2) {
        length = 0;
        for (std::size_t i = 2; i < header; ++i) length = (length << 8) | static_cast<std::uint8_t>(buffer_[i]);
      }
      if (!need(header + length, deadline)) throw std::runtime_error("a DevTools frame was cut off");
      const std::string payload = buffer_.substr(header, length);
      buffer_.erase(0, header + length);
      const int opcode = b0 & 0x0f;
      if (opcode == 8) throw std::runtime_error("the browser closed the DevTools socket");
      if (opcode == 9) {
        sendFrame(payload, 10);
        continue;
      }
      if (opcode == 10) continue;
      message += payload;
      if (b0 & 0x80) return json::parse(message);
    }
  }

  int fd_ = -1;
  int next_id_ = 0;
  std::string buffer_;
  std::mt19937 rng_{20261225};
};

// chromium-headless-shell as a child process with a fresh profile, and one page to drive.
class HeadlessBrowser {
 public:
  using json = nlohmann::json;

  HeadlessBrowser(const std::string& binary, const std::filesystem::path& dir) {
    struct Stop {  // a constructor that throws runs no destructor: end the browser here then
      HeadlessBrowser& browser;
      bool armed = true;
      ~Stop() {
        if (armed && browser.pid_ > 0) {
          ::kill(-browser.pid_, SIGKILL);
          waitpid(browser.pid_, nullptr, 0);
        }
      }
    } stop{*this};
    const std::filesystem::path profile = dir / "browser-profile";
    std::filesystem::create_directories(profile);
    log_ = dir / "browser.log";
    std::vector<std::string> args = {binary, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                                     "--no-first-run", "--disable-background-networking",
                                     "--disable-component-update", "--disable-sync",
                                     "--remote-debugging-port=0", "--user-data-dir=" + profile.string(),
                                     "about:blank"};
    pid_ = fork();
    if (pid_ == 0) {
      // A process group of its own: Debian's /usr/bin/chromium-headless-shell is a shell script
      // that starts the browser as its child, and the browser starts more; the destructor ends
      // them all at once.
      setpgid(0, 0);
      const int out = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      dup2(out, STDERR_FILENO);
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    setpgid(pid_, pid_);  // also here, so that the group exists whichever of the two runs first
    // "DevTools listening on ws://127.0.0.1:PORT/devtools/browser/ID"
    std::string browser_url;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (browser_url.empty() && std::chrono::steady_clock::now() < deadline) {
      const std::string text = slurp(log_);
      const std::size_t at = text.find("DevTools listening on ");
      const std::size_t end = at == std::string::npos ? at : text.find('\n', at);
      if (end != std::string::npos) browser_url = text.substr(at + 22, end - at - 22);
      else std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (browser_url.empty()) throw std::runtime_error("the browser did not start: " + slurp(log_));
    browser_ = std::make_unique<DevToolsSocket>(browser_url);
    const std::string target = browser_->call("Target.createTarget", {{"url", "about:blank"}})["targetId"];
    const std::string origin = browser_url.substr(0, browser_url.find("/devtools/"));
    page_ = std::make_unique<DevToolsSocket>(origin + "/devtools/page/" + target);
    for (const char* domain : {"Page.enable", "Runtime.enable", "Log.enable", "Network.enable"}) page_->call(domain);
    stop.armed = false;
  }
  ~HeadlessBrowser() {
    page_.reset();
    browser_.reset();
    if (pid_ > 0) {
      ::kill(-pid_, SIGKILL);  // the group (see the constructor)
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  HeadlessBrowser(const HeadlessBrowser&) = delete;
  HeadlessBrowser& operator=(const HeadlessBrowser&) = delete;

  DevToolsSocket& page() { return *page_; }
  std::string log() const { return slurp(log_); }

  void navigate(const std::string& url) {
    page_->call("Page.navigate", {{"url", url}});
    const bool loaded = waitUntil([&] { return evaluate("document.readyState === 'complete'") == true; },
                                  std::chrono::seconds(30), "the page to load", std::chrono::milliseconds(20));
    if (!loaded) throw std::runtime_error("the page did not load: " + url);
  }

  // The value of a JavaScript expression in the page (promises awaited); throws on an exception.
  json evaluate(const std::string& expression) {
    const json result = page_->call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true},
                                                        {"awaitPromise", true}});
    if (result.contains("exceptionDetails"))
      throw std::runtime_error("evaluating " + expression + ": " + result["exceptionDetails"].dump());
    return result["result"].value("value", json());
  }

  // Polls a JavaScript condition until it is true (or the deadline passes).
  ::testing::AssertionResult waitFor(const std::string& condition, const std::string& what,
                                     std::chrono::milliseconds deadline = std::chrono::seconds(60)) {
    // An exception (the page between two documents, an element not there yet) is a false.
    return waitUntil(
        [&] {
          try {
            return evaluate("Boolean(" + condition + ")") == true;
          } catch (const std::runtime_error&) {
            return false;
          }
        },
        deadline, what, std::chrono::milliseconds(50));
  }

  // The events of the page so far whose method is `method`.
  std::vector<json> eventsOf(const std::string& method) {
    page_->drain();
    std::vector<json> out;
    for (const json& e : page_->events)
      if (e.value("method", "") == method) out.push_back(e.value("params", json::object()));
    return out;
  }

 private:
  std::filesystem::path log_;
  pid_t pid_ = -1;
  std::unique_ptr<DevToolsSocket> browser_;
  std::unique_ptr<DevToolsSocket> page_;
};

}  // namespace sandpile::test
