// Stopping a long engine stage from another thread: the pile build and its settle, the step
// loop, the calibration and the analysis poll a CancelToken and throw Cancelled when it is
// set. Two kinds of stop: Dismiss (the job is dropped, nothing is kept) and Suspend (the
// service shuts down; the job pipeline writes a final checkpoint first, job_pipeline.h).
// Polling is one relaxed atomic load, cheap enough to do every step.
#pragma once

#include <atomic>
#include <exception>

namespace sandpile {

enum class StopKind : int { None = 0, Dismiss = 1, Suspend = 2 };

class CancelToken {
 public:
  // The first request wins: a dismissal during a shutdown stays a dismissal.
  void request(StopKind kind) {
    int expected = static_cast<int>(StopKind::None);
    kind_.compare_exchange_strong(expected, static_cast<int>(kind), std::memory_order_relaxed);
  }
  bool requested() const { return kind_.load(std::memory_order_relaxed) != 0; }
  StopKind kind() const { return static_cast<StopKind>(kind_.load(std::memory_order_relaxed)); }

 private:
  std::atomic<int> kind_{0};
};

// Thrown by an engine stage that saw its token set; carries the kind of stop.
class Cancelled : public std::exception {
 public:
  explicit Cancelled(StopKind kind) : kind_(kind) {}
  StopKind kind() const { return kind_; }
  const char* what() const noexcept override { return "cancelled"; }

 private:
  StopKind kind_;
};

// Throws Cancelled when the token (may be null: never cancelled) is set.
inline void throwIfCancelled(const CancelToken* token) {
  if (token != nullptr && token->requested()) throw Cancelled(token->kind());
}

}  // namespace sandpile
