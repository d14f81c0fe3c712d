// Helpers shared by the test suites.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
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

}  // namespace sandpile::test
