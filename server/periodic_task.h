// Copyright 2026 The Lunar Lander Service Authors.
//
// PeriodicTask runs a task on a thread of its own every `period` until stopped: the server's
// housekeeping (the lease reaper, the memory trimmer). Stop wakes the thread and joins it at
// once, however long the period, so shutdown never waits out a period.
//
// Thread-safety: Start and Stop from one thread (or with outside synchronisation); the task
// runs on the task's own thread, never concurrently with itself.

#ifndef LANDER_SERVER_PERIODIC_TASK_H_
#define LANDER_SERVER_PERIODIC_TASK_H_

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace lander::server {

class PeriodicTask {
 public:
  PeriodicTask() = default;
  ~PeriodicTask() { Stop(); }

  PeriodicTask(const PeriodicTask&) = delete;
  PeriodicTask& operator=(const PeriodicTask&) = delete;

  // Runs `task` every `period` (the first time one period from now). No-op if already running.
  void Start(std::chrono::duration<double> period, std::function<void()> task) {
    if (thread_.joinable()) return;
    stop_ = false;
    thread_ = std::thread([this, period, task = std::move(task)] {
      std::unique_lock lock(mu_);
      while (!cv_.wait_for(lock, period, [this] { return stop_; })) {
        lock.unlock();
        task();
        lock.lock();
      }
    });
  }

  // Stops and joins the thread (after the task's current run, if any). Idempotent.
  void Stop() {
    {
      std::lock_guard lock(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;  // guarded by mu_
  std::thread thread_;
};

}  // namespace lander::server

#endif  // LANDER_SERVER_PERIODIC_TASK_H_
