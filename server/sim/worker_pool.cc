// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/worker_pool.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <latch>
#include <memory>

namespace lander {
namespace {

// Chunks for n indices: at most one per worker, each at least min_chunk long; then more if
// max_chunk > 0 and a chunk would exceed it.
int ChunkCount(int n, int min_chunk, int max_chunk, int workers) {
  const int per_worker = std::clamp(n / std::max(min_chunk, 1), 1, std::max(workers, 1));
  if (max_chunk <= 0) return per_worker;
  return std::max(per_worker, (n + max_chunk - 1) / max_chunk);
}

int ChunkBegin(int n, int chunks, int c) {
  return static_cast<int>(static_cast<int64_t>(n) * c / chunks);
}

}  // namespace

WorkerPool::WorkerPool(int num_threads, int nice_increment) {
  if (num_threads <= 0) num_threads = static_cast<int>(std::thread::hardware_concurrency());
  num_threads = std::max(num_threads, 1);
  threads_.reserve(num_threads);
  for (int i = 0; i < num_threads; ++i)
    threads_.emplace_back([this, nice_increment] { WorkerLoop(nice_increment); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerPool::Submit(QueueKey key, std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    PushLocked(key, std::move(task));
  }
  cv_.notify_one();
}

void WorkerPool::PushLocked(QueueKey key, std::function<void()> task) {
  std::deque<std::function<void()>>& queue = queues_[key];
  if (queue.empty()) ready_.push_back(key);
  queue.push_back(std::move(task));
}

std::function<void()> WorkerPool::PopLocked() {
  const QueueKey key = ready_.front();
  ready_.pop_front();
  auto it = queues_.find(key);
  std::function<void()> task = std::move(it->second.front());
  it->second.pop_front();
  if (it->second.empty()) {
    queues_.erase(it);
  } else {
    ready_.push_back(key);  // its next task waits for every other queue's turn
  }
  return task;
}

void WorkerPool::WorkerLoop(int nice_increment) {
  if (nice_increment > 0) {
    // Linux gives each thread its own nice value; a failure leaves the priority as it was,
    // which is only slower to preempt, so it is not an error.
    const id_t tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int current = getpriority(PRIO_PROCESS, tid);
    if (errno == 0) (void)setpriority(PRIO_PROCESS, tid, std::min(current + nice_increment, 19));
  }
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !ready_.empty(); });
      if (ready_.empty()) return;  // stopping, and everything queued has run
      task = PopLocked();
    }
    task();
  }
}

void WorkerPool::ParallelFor(QueueKey key, int n, int min_chunk, int max_chunk,
                             std::function<void(int, int)> body, std::function<void()> done) {
  if (n <= 0) {
    done();
    return;
  }
  const int chunks = ChunkCount(n, min_chunk, max_chunk, num_threads());
  if (chunks == 1) {
    Submit(key, [n, body = std::move(body), done = std::move(done)] {
      body(0, n);
      done();
    });
    return;
  }
  struct Shared {
    std::function<void(int, int)> body;
    std::function<void()> done;
    std::atomic<int> remaining;
  };
  auto shared = std::make_shared<Shared>();
  shared->body = std::move(body);
  shared->done = std::move(done);
  shared->remaining.store(chunks, std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lock(mu_);  // one critical section for all the chunks
    for (int c = 0; c < chunks; ++c) {
      const int begin = ChunkBegin(n, chunks, c);
      const int end = ChunkBegin(n, chunks, c + 1);
      PushLocked(key, [shared, begin, end] {
        shared->body(begin, end);
        if (shared->remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) shared->done();
      });
    }
  }
  if (chunks >= num_threads()) {
    cv_.notify_all();
  } else {
    for (int c = 0; c < chunks; ++c) cv_.notify_one();
  }
}

void WorkerPool::RunParallel(int n, int min_chunk, const std::function<void(int, int)>& body) {
  if (n <= 0) return;
  const int chunks = ChunkCount(n, min_chunk, 0, num_threads());
  std::latch finished(chunks - 1);
  for (int c = 1; c < chunks; ++c) {
    const int begin = ChunkBegin(n, chunks, c);
    const int end = ChunkBegin(n, chunks, c + 1);
    Submit([&body, &finished, begin, end] {
      body(begin, end);
      finished.count_down();
    });
  }
  body(0, ChunkBegin(n, chunks, 1));
  finished.wait();
}

}  // namespace lander
