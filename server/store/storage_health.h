// Whether the places the server writes can take writes (docs/reliability.md "Storage faults"):
// the store (the SQLite file, its write-ahead log and so the jobs' checkpoints, which are rows
// of it) and the pile cache folder. Whoever writes reports each failed and each successful
// write here; a run of failures is an *episode*, logged once when it begins and once when it
// ends, and counted. /health answers degraded with the episode's reason and length while one
// lasts, /metrics shows the gauges and counters, and POST /jobs and POST /sweeps answer 507
// while the store's episode lasts. Safe to use from any thread.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

namespace sandpile {

enum class StoragePlace : int { Store = 0, PileCache = 1 };
inline constexpr std::array<StoragePlace, 2> kStoragePlaces = {StoragePlace::Store, StoragePlace::PileCache};
const char* toString(StoragePlace place);  // "store", "pile_cache"

class StorageHealth {
 public:
  using Clock = std::chrono::steady_clock;
  // log: one line per episode's start and end (default: stderr, "sandpile-server: ...").
  // quiet: an episode ends with a successful write only when no write of that place has failed
  // for this long, so that a small write getting through (the WAL reuses its space) while the
  // workers' larger ones still fail every second does not end and begin episodes by turns [s].
  explicit StorageHealth(std::function<void(const std::string&)> log = {}, double quiet_seconds = 2.0);

  // A write to place failed, why: counted; the first of an episode logs it.
  void failed(StoragePlace place, const std::string& why);
  // A write to place succeeded: ends its episode once quiet (logs how long it lasted).
  void succeeded(StoragePlace place);

  struct Episode {
    std::string reason;       // the first failure's text
    std::string since;        // RFC 3339 UTC
    double seconds = 0;       // how long it has lasted
    std::uint64_t errors = 0; // failed writes in it
  };
  // The episode of place going on now, or nothing.
  std::optional<Episode> episode(StoragePlace place) const;
  // Failed writes of place since the process started.
  std::uint64_t errorsTotal(StoragePlace place) const;
  // Episodes of place since the process started.
  std::uint64_t episodesTotal(StoragePlace place) const;

 private:
  struct State {
    bool active = false;
    Clock::time_point began, last_failure;
    std::string reason, since;
    std::uint64_t episode_errors = 0, errors_total = 0, episodes_total = 0;
  };
  State& at(StoragePlace place) { return states_[static_cast<int>(place)]; }
  const State& at(StoragePlace place) const { return states_[static_cast<int>(place)]; }

  std::function<void(const std::string&)> log_;
  double quiet_seconds_;
  mutable std::mutex mutex_;
  std::array<State, kStoragePlaces.size()> states_{};
};

// Whether a folder can take a new file now: creates a probe file in it (creating the folder
// first), writes 4 KiB, syncs and removes it. Nothing when it can, else why not (the
// operating system's reason: ENOSPC, EACCES, EROFS, ...).
std::optional<std::string> probeFolderWrite(const std::string& folder);

}  // namespace sandpile
