// Copyright 2026 The Lunar Lander Service Authors.
//
// ActiveCalls counts the calls whose reactors are still alive. gRPC 1.51 may run a reactor's
// OnDone after Server::Shutdown and Server::Wait have returned, so the server waits on this
// count before tearing down what reactors use (the runner, the registry, the worker pool).
//
// Thread-safety: all methods may be called from any thread.

#ifndef LANDER_SERVER_ACTIVE_CALLS_H_
#define LANDER_SERVER_ACTIVE_CALLS_H_

#include <condition_variable>
#include <mutex>

namespace lander::server {

class ActiveCalls {
 public:
  void Begin() {
    std::lock_guard<std::mutex> lock(mu_);
    ++count_;
  }
  // The caller must touch nothing owned by the server after End returns.
  void End() {
    // Notifying under the lock keeps a waiter from returning (and destroying this object)
    // before this thread has let go of it.
    std::lock_guard<std::mutex> lock(mu_);
    if (--count_ == 0) cv_.notify_all();
  }
  int count() {
    std::lock_guard<std::mutex> lock(mu_);
    return count_;
  }
  void WaitForNone() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [this] { return count_ == 0; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int count_ = 0;  // guarded by mu_
};

}  // namespace lander::server

#endif  // LANDER_SERVER_ACTIVE_CALLS_H_
