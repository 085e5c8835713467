// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/worker_pool.h"

#include <algorithm>
#include <atomic>
#include <latch>
#include <memory>

namespace lander {
namespace {

// Chunks for n indices: at most one per worker, each at least min_chunk long.
int ChunkCount(int n, int min_chunk, int workers) {
  return std::clamp(n / std::max(min_chunk, 1), 1, std::max(workers, 1));
}

int ChunkBegin(int n, int chunks, int c) {
  return static_cast<int>(static_cast<int64_t>(n) * c / chunks);
}

}  // namespace

WorkerPool::WorkerPool(int num_threads) {
  if (num_threads <= 0) num_threads = static_cast<int>(std::thread::hardware_concurrency());
  num_threads = std::max(num_threads, 1);
  threads_.reserve(num_threads);
  for (int i = 0; i < num_threads; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkerPool::Submit(std::function<void()> task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(std::move(task));
  }
  cv_.notify_one();
}

void WorkerPool::WorkerLoop() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything queued has run
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    task();
  }
}

void WorkerPool::ParallelFor(int n, int min_chunk, std::function<void(int, int)> body,
                             std::function<void()> done) {
  if (n <= 0) {
    done();
    return;
  }
  const int chunks = ChunkCount(n, min_chunk, num_threads());
  if (chunks == 1) {
    Submit([n, body = std::move(body), done = std::move(done)] {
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
  for (int c = 0; c < chunks; ++c) {
    const int begin = ChunkBegin(n, chunks, c);
    const int end = ChunkBegin(n, chunks, c + 1);
    Submit([shared, begin, end] {
      shared->body(begin, end);
      if (shared->remaining.fetch_sub(1, std::memory_order_acq_rel) == 1) shared->done();
    });
  }
}

void WorkerPool::RunParallel(int n, int min_chunk, const std::function<void(int, int)>& body) {
  if (n <= 0) return;
  const int chunks = ChunkCount(n, min_chunk, num_threads());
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
