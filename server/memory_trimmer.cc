// Copyright 2026 The Lunar Lander Service Authors.

#include "server/memory_trimmer.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace lander::server {

MemoryTrimmer::MemoryTrimmer(std::chrono::duration<double> period) {
  if (period.count() > 0) thread_ = std::thread([this, period] { Loop(period); });
}

MemoryTrimmer::~MemoryTrimmer() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool MemoryTrimmer::TrimNow() {
#if defined(__GLIBC__)
  return malloc_trim(0) != 0;
#else
  return false;  // other allocators return memory on their own terms
#endif
}

void MemoryTrimmer::Loop(std::chrono::duration<double> period) {
  std::unique_lock lock(mu_);
  while (!cv_.wait_for(lock, period, [this] { return stop_; })) {
    lock.unlock();
    TrimNow();
    lock.lock();
  }
}

}  // namespace lander::server
