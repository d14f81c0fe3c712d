// Helpers shared by the test suites.
#pragma once

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sandpile/byte_stream.h"
#include "sandpile/rng.h"

namespace sandpile::test {

// A Gaussian random walk of n steps from the engine's portable generator (the same numbers on
// every platform): S(f) ~ f^-2.
inline std::vector<double> randomWalk(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> x(n);
  double s = 0.0;
  for (double& v : x) v = (s += rng.normal());
  return x;
}

// Runs f and expects std::invalid_argument whose message names every word in `words`.
template <class F>
void expectInvalid(F f, std::initializer_list<const char*> words) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const char* w : words)
      EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what() << " lacks " << w;
  }
}

// Whether a program is on PATH.
inline bool onPath(const std::string& program) {
  return std::system(("command -v " + program + " > /dev/null 2>&1").c_str()) == 0;
}

// Runs a shell command; its exit status and its output (stdout, and stderr unless the command
// redirects it itself: with_stderr = false).
inline int runCommand(const std::string& command, std::string* output, bool with_stderr = true) {
  FILE* pipe = popen((with_stderr ? command + " 2>&1" : command).c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output->append(buffer.data(), n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A fresh temporary folder, removed with everything in it at the end of the scope.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    path = std::filesystem::temp_directory_path() /
           ("sandpile_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

// A file in format 2 around `payload`, with a correct length and checksum: a forgery the
// envelope cannot tell from a good file.
inline std::vector<std::uint8_t> sealedPileFile(std::uint64_t key, const std::vector<std::uint8_t>& payload) {
  ByteWriter w;
  w.put<std::uint32_t>(0x324c4950);  // "PIL2", engine/src/pile_cache.cpp
  w.put(key);
  w.put<std::uint64_t>(payload.size());
  w.put<std::uint64_t>(fnv1a(payload.data(), payload.size()));
  std::vector<std::uint8_t> out = std::move(w.bytes());
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

// ---- Waiting on conditions, not on time --------------------------------------------------

// Polls pred every `every` until it holds. The deadline only bounds a hang: a test waits for
// what it needs, however slow the machine, so make it generous (a minute or two). Use as
// ASSERT_TRUE(waitUntil(pred, 60s, "the job to run")): the failure names what did not come.
inline ::testing::AssertionResult waitUntil(const std::function<bool()>& pred, std::chrono::milliseconds deadline,
                                            const std::string& what,
                                            std::chrono::milliseconds every = std::chrono::milliseconds(5)) {
  const auto end = std::chrono::steady_clock::now() + deadline;
  while (true) {
    if (pred()) return ::testing::AssertionSuccess();
    if (std::chrono::steady_clock::now() > end)
      return ::testing::AssertionFailure() << "waited " << std::chrono::duration<double>(deadline).count()
                                           << " s for " << what << "; it did not come";
    std::this_thread::sleep_for(every);
  }
}

// CPU seconds (user + system) that process pid has used, from /proc/PID/stat; -1 when it
// cannot be read. Work done, where wall time on a loaded machine says little: "the worker is
// 1 CPU-second into the pile build" holds on any machine, "1.5 s after it started" does not.
inline double processCpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t close = stat.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {  // fields 14 and 15: utime, stime
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// This process's stderr (fd 2) written to a file while it lives, for tests that wait for a log
// line of in-process code; text() is what was written so far. At the end the text is echoed
// to the real stderr, so that nothing logged is lost.
class CapturedStderr {
 public:
  CapturedStderr() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("sandpile_stderr_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".txt");
    std::fflush(stderr);
    saved_ = dup(STDERR_FILENO);
    const int fd = open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  ~CapturedStderr() {
    std::fflush(stderr);
    dup2(saved_, STDERR_FILENO);
    close(saved_);
    const std::string captured = text();
    std::fwrite(captured.data(), 1, captured.size(), stderr);
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  CapturedStderr(const CapturedStderr&) = delete;
  CapturedStderr& operator=(const CapturedStderr&) = delete;

  std::string text() const {
    std::ifstream in(path_, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

 private:
  std::filesystem::path path_;
  int saved_ = -1;
};

}  // namespace sandpile::test
