// Copyright 2026 The Lunar Lander Service Authors.
//
// MemoryTrimmer hands the heap that freed envs leave behind back to the operating system.
// glibc keeps freed memory for reuse, in one arena per allocating thread (up to 8 per core),
// so a server whose clients come and go holds on to the high-water mark of every arena: under
// churn its RSS creeps up while the live heap stays flat (a 10-minute soak: +16 MiB of RSS,
// live heap 156-162 MB throughout, 0.7 MB once the clients left), and after a big client
// leaves it keeps the client's peak (1.1 GiB with 0 envs live after 10,000 were freed).
// Every `period` the trimmer's own thread calls malloc_trim(0), which releases the free pages
// of every arena, so no request waits for it.
//
// Thread-safety: construct and destroy on one thread; TrimNow from any.

#ifndef LANDER_SERVER_MEMORY_TRIMMER_H_
#define LANDER_SERVER_MEMORY_TRIMMER_H_

#include <chrono>

#include "server/periodic_task.h"

namespace lander::server {

class MemoryTrimmer {
 public:
  // A period <= 0 starts nothing (trimming off).
  explicit MemoryTrimmer(std::chrono::duration<double> period);

  // Releases free heap pages now; returns whether any memory went back. Any thread.
  static bool TrimNow();

 private:
  PeriodicTask task_;  // stopped and joined on destruction
};

}  // namespace lander::server

#endif  // LANDER_SERVER_MEMORY_TRIMMER_H_
