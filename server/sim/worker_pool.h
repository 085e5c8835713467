// Copyright 2026 The Lunar Lander Service Authors.
//
// A fixed set of threads behind per-client task queues, EnvPool-style: physics runs here,
// never on gRPC's threads. Every task joins the queue of a key (the server uses one key per
// client id); the workers serve the non-empty queues round robin, one task at a time, so a
// client with many tasks queued delays another client's task by at most one task per worker.
// Within one queue tasks run in submission order (FIFO). ParallelFor splits an index range
// into contiguous chunks, bounded in size when asked, so that a large batch is many short
// tasks other clients' tasks interleave with; it calls `done` on the worker that finishes the
// last chunk, so an RPC can complete from there without any thread waiting. RunParallel is
// the blocking form for in-process callers.
//
// Thread-safety: all methods may be called from any thread. The destructor drains every
// queue and joins the workers; no task may be submitted after destruction has begun.

#ifndef LANDER_SIM_WORKER_POOL_H_
#define LANDER_SIM_WORKER_POOL_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <vector>

namespace lander {

class WorkerPool {
 public:
  // Names the queue a task joins. Keys are opaque; equal keys share one queue (and so one
  // turn of the round robin).
  using QueueKey = uint64_t;
  // The queue of callers that do not say (in-process users, housekeeping).
  static constexpr QueueKey kDefaultQueue = 0;

  // num_threads <= 0 means one per core. nice_increment > 0 lowers the workers' scheduling
  // priority by that much (Linux per-thread nice), so that the threads which receive and
  // answer requests preempt physics on a busy machine; 0 leaves it alone.
  explicit WorkerPool(int num_threads, int nice_increment = 0);
  ~WorkerPool();

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int num_threads() const { return static_cast<int>(threads_.size()); }

  void Submit(std::function<void()> task) { Submit(kDefaultQueue, std::move(task)); }
  void Submit(QueueKey key, std::function<void()> task);

  // Calls body(begin, end) over contiguous chunks covering [0, n) and then done() once, on
  // whichever worker finished the last chunk; every chunk is a task of queue `key`. Chunks
  // are at least `min_chunk` long where n allows, one per worker at most, except that with
  // max_chunk > 0 there are as many as it takes for none to exceed max_chunk indices.
  // n == 0 calls done() inline.
  void ParallelFor(QueueKey key, int n, int min_chunk, int max_chunk,
                   std::function<void(int, int)> body, std::function<void()> done);
  void ParallelFor(int n, int min_chunk, std::function<void(int, int)> body,
                   std::function<void()> done) {
    ParallelFor(kDefaultQueue, n, min_chunk, 0, std::move(body), std::move(done));
  }

  // ParallelFor that waits, on the default queue, without a chunk bound. Runs the first
  // chunk on the calling thread.
  void RunParallel(int n, int min_chunk, const std::function<void(int, int)>& body);

 private:
  void WorkerLoop(int nice_increment);
  // REQUIRES: mu_ held.
  void PushLocked(QueueKey key, std::function<void()> task);
  // Takes the next task in round-robin order. REQUIRES: mu_ held, ready_ not empty.
  std::function<void()> PopLocked();

  std::mutex mu_;
  std::condition_variable cv_;
  // Every key with queued tasks has a non-empty queue here and appears once in ready_, the
  // order in which the queues get their next turn. Guarded by mu_.
  std::unordered_map<QueueKey, std::deque<std::function<void()>>> queues_;
  std::deque<QueueKey> ready_;
  bool stopping_ = false;  // guarded by mu_
  std::vector<std::thread> threads_;
};

}  // namespace lander

#endif  // LANDER_SIM_WORKER_POOL_H_
