// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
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

}  // namespace
}  // namespace lander
