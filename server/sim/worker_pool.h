// Copyright 2026 The Lunar Lander Service Authors.
//
// A fixed set of threads behind one FIFO task queue, EnvPool-style: physics runs here, never on
// gRPC's threads. ParallelFor splits an index range into contiguous chunks, runs them on the
// workers and calls `done` on the worker that finishes last, so an RPC can complete from
// there without any thread waiting; RunParallel is the blocking form for in-process callers.
//
// Thread-safety: all methods may be called from any thread. The destructor drains the queue
// and joins the workers; no task may be submitted after destruction has begun.

#ifndef LANDER_SIM_WORKER_POOL_H_
#define LANDER_SIM_WORKER_POOL_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace lander {

class WorkerPool {
 public:
  // num_threads <= 0 means one per core.
  explicit WorkerPool(int num_threads);
  ~WorkerPool();

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int num_threads() const { return static_cast<int>(threads_.size()); }

  void Submit(std::function<void()> task);

  // Calls body(begin, end) over chunks covering [0, n) of at least `min_chunk` indices each
  // (at most one chunk per worker), then done() once, on whichever worker finished last.
  // n == 0 calls done() inline.
  void ParallelFor(int n, int min_chunk, std::function<void(int, int)> body,
                   std::function<void()> done);

  // ParallelFor that waits. Runs the first chunk on the calling thread.
  void RunParallel(int n, int min_chunk, const std::function<void(int, int)>& body);

 private:
  void WorkerLoop();

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;  // guarded by mu_
  bool stopping_ = false;                    // guarded by mu_
  std::vector<std::thread> threads_;
};

}  // namespace lander

#endif  // LANDER_SIM_WORKER_POOL_H_
