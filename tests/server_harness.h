// The real sandpile-server as a child process on a free port, for the integration suites
// (server_test, client_test): it is started with --port 0 and prints
// "listening on http://127.0.0.1:PORT", which ServerProcess waits for.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_support.h"

namespace sandpile::test {

namespace harness {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
inline const std::string kServer = std::string(SANDPILE_BIN_DIR) + "/sandpile-server";
}  // namespace harness
using namespace harness;

inline std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}


// ---- The server as a child process --------------------------------------------------------

class ServerProcess {
 public:
  // Starts sandpile-server on a free port with its database and pile cache in dir.
  // niceness > 0 starts it at that nice level (inherited by all its threads), so that a test
  // polling its store under load keeps up with it.
  ServerProcess(const fs::path& dir, std::vector<std::string> extra = {}, int niceness = 0)
      : dir_(dir), niceness_(niceness) {
    std::vector<std::string> args = {kServer, "--port", "0", "--db", (dir / "sandpile.db").string(),
                                     "--workers", "2", "--pile-cache", (dir / "piles").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    start(args);
  }
  ~ServerProcess() { terminate(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  bool started() const { return port_ > 0; }
  // The server's process id (-1 once it has exited): for what /proc shows of its state.
  pid_t pid() const { return pid_; }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  std::string log() const { return slurp(out_) + slurp(err_); }

  void kill9() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

  // Sends sig (and then second, when not 0, right after it) and waits up to timeout for the
  // exit: its wait status (WIFEXITED, WEXITSTATUS) and how long it took, or -1 when it did not
  // exit in time (it is then killed).
  struct Exit {
    int status = -1;
    std::chrono::duration<double> took{0};
  };
  Exit signalAndWait(int sig, std::chrono::milliseconds timeout, int second = 0) {
    Exit out;
    if (pid_ <= 0) return out;
    const auto t0 = Clock::now();
    ::kill(pid_, sig);
    if (second != 0) ::kill(pid_, second);
    while (Clock::now() < t0 + timeout) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        out.status = status;
        out.took = Clock::now() - t0;
        pid_ = -1;
        return out;
      }
      std::this_thread::sleep_for(5ms);
    }
    out.took = Clock::now() - t0;
    kill9();
    return out;
  }

  // SIGTERM, then true if the server exits within limit (else it is killed).
  bool stopWithin(std::chrono::milliseconds limit) {
    return pid_ <= 0 || signalAndWait(SIGTERM, limit).status != -1;
  }

  void terminate() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    const auto deadline = Clock::now() + 10s;
    while (Clock::now() < deadline) {
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(20ms);
    }
    kill9();
  }

 private:
  void start(const std::vector<std::string>& args) {
    static std::atomic<int> counter{0};
    const std::string tag = std::to_string(counter++);
    out_ = dir_ / ("stdout" + tag + ".txt");
    err_ = dir_ / ("stderr" + tag + ".txt");
    pid_ = fork();
    if (pid_ == 0) {
      const int out = open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      dup2(err, STDERR_FILENO);
      if (niceness_ > 0 && setpriority(PRIO_PROCESS, 0, niceness_) != 0) _exit(126);
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
    // Wait for "listening on http://127.0.0.1:PORT".
    const std::string prefix = "listening on http://127.0.0.1:";
    const auto deadline = Clock::now() + 30s;
    while (Clock::now() < deadline && pid_ > 0) {
      const std::string text = slurp(out_);
      const std::size_t at = text.find(prefix);
      if (at != std::string::npos && text.find('\n', at) != std::string::npos) {
        port_ = std::stoi(text.substr(at + prefix.size()));
        return;
      }
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) pid_ = -1;
      std::this_thread::sleep_for(10ms);
    }
  }

  fs::path dir_, out_, err_;
  int niceness_ = 0;
  pid_t pid_ = -1;
  int port_ = 0;
};

}  // namespace sandpile::test
