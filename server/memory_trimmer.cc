// Copyright 2026 The Lunar Lander Service Authors.

#include "server/memory_trimmer.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace lander::server {

MemoryTrimmer::MemoryTrimmer(std::chrono::duration<double> period) {
  if (period.count() > 0) task_.Start(period, [] { TrimNow(); });
}

bool MemoryTrimmer::TrimNow() {
#if defined(__GLIBC__)
  return malloc_trim(0) != 0;
#else
  return false;  // other allocators return memory on their own terms
#endif
}

}  // namespace lander::server
