// Copyright 2026 The Lunar Lander Service Authors.
//
// RecordedCompletion: a Completion that records how often it was called and the last status,
// for tests and fuzz targets that drive RequestRunner without a network and must check that
// every request completes exactly once. Header-only.
//
// Thread-safety: OnComplete may run on any thread; the other methods may be called
// concurrently with it.

#ifndef LANDER_TESTS_SUPPORT_RECORDED_COMPLETION_H_
#define LANDER_TESTS_SUPPORT_RECORDED_COMPLETION_H_

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "server/completion.h"
#include "server/sim/status.h"

namespace lander::testing {

class RecordedCompletion final : public server::Completion {
 public:
  void OnComplete(const Status& status) override {
    std::lock_guard lock(mu_);
    ++calls_;
    status_ = status;
    cv_.notify_all();
  }
  // Waits up to `timeout` for the first call; false if none came.
  bool WaitFor(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, timeout, [this] { return calls_ > 0; });
  }
  int calls() const {
    std::lock_guard lock(mu_);
    return calls_;
  }
  Status status() const {
    std::lock_guard lock(mu_);
    return status_;
  }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int calls_ = 0;
  Status status_;
};

}  // namespace lander::testing

#endif  // LANDER_TESTS_SUPPORT_RECORDED_COMPLETION_H_
