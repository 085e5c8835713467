// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/worker_pool.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <future>
#include <mutex>
#include <string>
#include <vector>

namespace lander {
namespace {

TEST(WorkerPoolTest, ParallelForCoversEveryIndexOnceThenCallsDoneOnce) {
  WorkerPool pool(3);
  for (int n : {0, 1, 5, 64, 257}) {
    std::vector<std::atomic<int>> hits(n);
    std::atomic<int> done_calls{0};
    std::promise<void> finished;
    pool.ParallelFor(
        n, 4,
        [&](int begin, int end) {
          for (int i = begin; i < end; ++i) hits[i].fetch_add(1);
        },
        [&] {
          done_calls.fetch_add(1);
          finished.set_value();
        });
    finished.get_future().wait();
    EXPECT_EQ(done_calls.load(), 1) << n;
    for (int i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << "n " << n << " i " << i;
  }
}

TEST(WorkerPoolTest, RunParallelWaitsForAllChunks) {
  WorkerPool pool(2);
  std::vector<int> values(1000, 0);
  pool.RunParallel(1000, 1, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) values[i] = i * 2;
  });
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(values[i], i * 2);
}

TEST(WorkerPoolTest, DestructorRunsQueuedTasks) {
  std::atomic<int> ran{0};
  {
    WorkerPool pool(1);
    for (int i = 0; i < 100; ++i) pool.Submit([&] { ran.fetch_add(1); });
  }
  EXPECT_EQ(ran.load(), 100);
}

// Holds a pool's only worker inside a task until Open, so that what is submitted meanwhile
// queues up and the order the pool picks is deterministic. Declare it before the pool: the
// worker uses it until the pool's destructor has joined the worker.
class Gate {
 public:
  void Hold(WorkerPool* pool) {
    pool->Submit([this] {
      started_.set_value();
      opened_.wait();
    });
    started_.get_future().wait();
  }
  void Open() { open_.set_value(); }

 private:
  std::promise<void> started_;
  std::promise<void> open_;
  std::shared_future<void> opened_ = open_.get_future().share();
};

// What ran, in order; appended to from the pool's worker.
class Trace {
 public:
  std::function<void()> Record(std::string label) {
    return [this, label = std::move(label)] { Append(label); };
  }
  void Append(const std::string& label) {
    std::lock_guard<std::mutex> lock(mu_);
    order_.push_back(label);
  }
  std::vector<std::string> order() {
    std::lock_guard<std::mutex> lock(mu_);
    return order_;
  }

 private:
  std::mutex mu_;
  std::vector<std::string> order_;
};

TEST(WorkerPoolFairnessTest, LoneTaskRunsAfterAtMostOneTaskOfABusyQueue) {
  Trace trace;
  {
    Gate gate;
    WorkerPool pool(1);
    gate.Hold(&pool);
    for (int i = 0; i < 10; ++i) pool.Submit(/*key=*/1, trace.Record("greedy"));
    pool.Submit(/*key=*/2, trace.Record("lone"));
    gate.Open();
  }
  const std::vector<std::string> order = trace.order();
  ASSERT_EQ(order.size(), 11u);
  const auto lone = std::find(order.begin(), order.end(), "lone");
  ASSERT_NE(lone, order.end());
  EXPECT_LE(lone - order.begin(), 1) << "the lone task waited for more than one greedy task";
}

TEST(WorkerPoolFairnessTest, QueuesTakeTurnsAndEachKeepsItsOrder) {
  Trace trace;
  {
    Gate gate;
    WorkerPool pool(1);
    gate.Hold(&pool);
    for (const char* key : {"a", "b", "c"}) {
      for (int i = 0; i < 3; ++i) {
        pool.Submit(static_cast<WorkerPool::QueueKey>(key[0]),
                    trace.Record(std::string(key) + std::to_string(i)));
      }
    }
    gate.Open();
  }
  EXPECT_EQ(trace.order(),
            (std::vector<std::string>{"a0", "b0", "c0", "a1", "b1", "c1", "a2", "b2", "c2"}));
}

TEST(WorkerPoolFairnessTest, BoundedChunksOfALargeBatchInterleaveWithAnotherClientsTask) {
  Trace trace;
  std::vector<int> chunk_sizes;  // appended only by the single worker
  int done_calls = 0;
  {
    Gate gate;
    WorkerPool pool(1);
    gate.Hold(&pool);
    pool.ParallelFor(
        /*key=*/1, 1024, /*min_chunk=*/4, /*max_chunk=*/32,
        [&](int begin, int end) {
          chunk_sizes.push_back(end - begin);
          trace.Append("chunk");
        },
        [&] {
          ++done_calls;
          trace.Append("done");
        });
    pool.Submit(/*key=*/2, trace.Record("small"));
    gate.Open();
  }
  const std::vector<std::string> order = trace.order();
  ASSERT_EQ(chunk_sizes.size(), 32u);
  for (int size : chunk_sizes) EXPECT_EQ(size, 32);
  EXPECT_EQ(done_calls, 1);
  ASSERT_EQ(order.size(), 34u);
  EXPECT_EQ(order[1], "small") << "the small task should run right after the first chunk";
  EXPECT_EQ(order.back(), "done") << "done must follow every chunk";
}

TEST(WorkerPoolFairnessTest, ChunksNeverExceedTheBoundAndCoverTheRange) {
  WorkerPool pool(2);
  for (int n : {1, 31, 33, 100, 1000}) {
    std::vector<std::atomic<int>> hits(n);
    std::atomic<int> largest{0};
    std::promise<void> finished;
    pool.ParallelFor(
        /*key=*/7, n, 4, 16,
        [&](int begin, int end) {
          int seen = largest.load();
          while (end - begin > seen && !largest.compare_exchange_weak(seen, end - begin)) {
          }
          for (int i = begin; i < end; ++i) hits[i].fetch_add(1);
        },
        [&] { finished.set_value(); });
    finished.get_future().wait();
    EXPECT_LE(largest.load(), 16) << n;
    for (int i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << "n " << n << " i " << i;
  }
}

TEST(WorkerPoolFairnessTest, WithoutABoundThereIsAtMostOneChunkPerWorker) {
  WorkerPool pool(3);
  std::atomic<int> chunks{0};
  std::promise<void> finished;
  pool.ParallelFor(
      257, 4, [&](int, int) { chunks.fetch_add(1); }, [&] { finished.set_value(); });
  finished.get_future().wait();
  EXPECT_EQ(chunks.load(), 3);
}

TEST(WorkerPoolFairnessTest, DestructorDrainsEveryQueue) {
  std::atomic<int> ran{0};
  {
    WorkerPool pool(2);
    for (int i = 0; i < 300; ++i) {
      pool.Submit(static_cast<WorkerPool::QueueKey>(i % 3), [&] { ran.fetch_add(1); });
    }
  }
  EXPECT_EQ(ran.load(), 300);
}

TEST(WorkerPoolFairnessTest, NiceIncrementLowersTheWorkersPriorityOnly) {
  errno = 0;
  const int own = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  ASSERT_EQ(errno, 0);
  int worker = 0;
  {
    WorkerPool pool(1, /*nice_increment=*/3);
    std::promise<void> read;
    pool.Submit([&] {
      worker = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
      read.set_value();
    });
    read.get_future().wait();
  }
  EXPECT_EQ(worker, std::min(own + 3, 19));
  EXPECT_EQ(getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))), own);
}

}  // namespace
}  // namespace lander
