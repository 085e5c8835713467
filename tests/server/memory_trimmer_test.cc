// Copyright 2026 The Lunar Lander Service Authors.
//
// MemoryTrimmer: freed heap in the middle of an arena (which free() alone never returns) goes
// back to the OS, so the process's RSS falls.

#include "server/memory_trimmer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <memory>
#include <vector>

namespace lander::server {
namespace {

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define LANDER_SANITIZER_ALLOCATOR 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define LANDER_SANITIZER_ALLOCATOR 1
#endif

// Unused where the sanitizers' allocator skips the test.
[[maybe_unused]] double ResidentMiB() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  statm >> pages_total >> pages_resident;
  return static_cast<double>(pages_resident) * sysconf(_SC_PAGESIZE) / (1024.0 * 1024.0);
}

TEST(MemoryTrimmerTest, FreedHeapBelowALiveBlockGoesBackToTheOs) {
#if defined(LANDER_SANITIZER_ALLOCATOR) || !defined(__GLIBC__)
  GTEST_SKIP() << "needs glibc's allocator (the sanitizers replace it; the Release stage runs "
                  "this test)";
#else
  // 64 KiB blocks stay below glibc's mmap threshold, so they come from the heap; the last one
  // stays allocated and pins the top of the heap, as a live env's world does in the server.
  constexpr size_t kBlock = 64 * 1024;
  constexpr int kBlocks = 2048;  // 128 MiB
  std::vector<std::unique_ptr<char[]> > blocks;
  for (int i = 0; i < kBlocks; ++i) {
    blocks.push_back(std::make_unique<char[]>(kBlock));
    std::memset(blocks.back().get(), 1, kBlock);
  }
  const double touched = ResidentMiB();
  for (int i = 0; i + 1 < kBlocks; ++i) blocks[i].reset();
  const double freed = ResidentMiB();
  EXPECT_GT(freed, touched - 32) << "free() returned the blocks by itself; the test shows nothing";
  EXPECT_TRUE(MemoryTrimmer::TrimNow());
  const double trimmed = ResidentMiB();
  EXPECT_LT(trimmed, freed - 96) << "RSS " << touched << " MiB touched, " << freed
                                 << " MiB after free, " << trimmed << " MiB after the trim";
#endif
}

TEST(MemoryTrimmerTest, StopsPromptlyWhateverItsPeriod) {
  { const MemoryTrimmer off(std::chrono::seconds(0)); }
  const auto start = std::chrono::steady_clock::now();
  { const MemoryTrimmer hourly(std::chrono::hours(1)); }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

}  // namespace
}  // namespace lander::server
