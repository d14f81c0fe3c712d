// Storage episodes (storage_health.h): counted, logged once at their start and once at their end.
#include "storage_health.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "job_store.h"  // utcNow

namespace sandpile {

const char* toString(StoragePlace place) {
  switch (place) {
    case StoragePlace::Store: return "store";
    case StoragePlace::PileCache: return "pile_cache";
  }
  return "?";
}

StorageHealth::StorageHealth(std::function<void(const std::string&)> log, double quiet_seconds)
    : log_(std::move(log)), quiet_seconds_(quiet_seconds) {
  if (!log_)
    log_ = [](const std::string& line) {
      std::fprintf(stderr, "sandpile-server: %s\n", line.c_str());
      std::fflush(stderr);
    };
}

void StorageHealth::failed(StoragePlace place, const std::string& why) {
  std::string line;
  {
    std::lock_guard lock(mutex_);
    State& s = at(place);
    const auto now = Clock::now();
    s.last_failure = now;
    ++s.errors_total;
    ++s.episode_errors;
    if (s.active) return;
    s.active = true;
    s.began = now;
    s.since = utcNow();
    s.reason = why;
    s.episode_errors = 1;
    ++s.episodes_total;
    line = std::string("storage: the ") + (place == StoragePlace::Store ? "store" : "pile cache") +
           " cannot write: " + why +
           (place == StoragePlace::Store
                ? "; jobs keep their state and retry, POST /jobs and /sweeps answer 507 until it writes again"
                : "; jobs go on and build their piles without caching them");
  }
  log_(line);
}

void StorageHealth::succeeded(StoragePlace place) {
  std::string line;
  {
    std::lock_guard lock(mutex_);
    State& s = at(place);
    if (!s.active) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - s.last_failure).count() < quiet_seconds_) return;
    s.active = false;
    char text[160];
    std::snprintf(text, sizeof text, "storage: the %s writes again after %.1f s (%llu failed writes)",
                  place == StoragePlace::Store ? "store" : "pile cache",
                  std::chrono::duration<double>(now - s.began).count(),
                  static_cast<unsigned long long>(s.episode_errors));
    line = text;
  }
  log_(line);
}

std::optional<StorageHealth::Episode> StorageHealth::episode(StoragePlace place) const {
  std::lock_guard lock(mutex_);
  const State& s = at(place);
  if (!s.active) return std::nullopt;
  return Episode{s.reason, s.since, std::chrono::duration<double>(Clock::now() - s.began).count(),
                 s.episode_errors};
}

std::uint64_t StorageHealth::errorsTotal(StoragePlace place) const {
  std::lock_guard lock(mutex_);
  return at(place).errors_total;
}

std::uint64_t StorageHealth::episodesTotal(StoragePlace place) const {
  std::lock_guard lock(mutex_);
  return at(place).episodes_total;
}

std::optional<std::string> probeFolderWrite(const std::string& folder) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) return "cannot create the folder " + folder + ": " + ec.message();
  const std::string path = folder + "/.write-probe-" + std::to_string(::getpid());
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return "cannot create a file in " + folder + ": " + std::strerror(errno);
  const std::vector<char> block(4096, 0);
  std::optional<std::string> why;
  const ssize_t wrote = ::write(fd, block.data(), block.size());
  if (wrote != static_cast<ssize_t>(block.size()))
    why = "cannot write to a file in " + folder + ": " +
          (wrote < 0 ? std::strerror(errno) : "short write, the disk is full");
  else if (::fsync(fd) != 0)
    why = "cannot sync a file in " + folder + ": " + std::strerror(errno);
  ::close(fd);
  ::unlink(path.c_str());
  return why;
}

}  // namespace sandpile
