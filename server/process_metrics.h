// Copyright 2026 The Lunar Lander Service Authors.
//
// ProcessMetrics: the server process's own resource use, read from /proc at every scrape
// (so the values are current, not as of the last request):
//   process_resident_memory_bytes   resident set size (/proc/self/statm)
//   process_open_fds                open file descriptors (entries of /proc/self/fd)
//   process_threads                 threads of the process (/proc/self/task)
// The names are those of Prometheus's client libraries, so dashboards written for them apply.
// Values that cannot be read (no /proc) are left out of the scrape.
//
// Thread-safety: Collect may run on any thread, concurrently with itself.

#ifndef LANDER_SERVER_PROCESS_METRICS_H_
#define LANDER_SERVER_PROCESS_METRICS_H_

#include <prometheus/collectable.h>
#include <prometheus/metric_family.h>

#include <vector>

namespace lander::server {

class ProcessMetrics final : public prometheus::Collectable {
 public:
  std::vector<prometheus::MetricFamily> Collect() const override;
};

}  // namespace lander::server

#endif  // LANDER_SERVER_PROCESS_METRICS_H_
