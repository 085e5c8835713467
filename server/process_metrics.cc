// Copyright 2026 The Lunar Lander Service Authors.

#include "server/process_metrics.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <system_error>

namespace lander::server {
namespace {

std::optional<double> ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0;
  long pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return std::nullopt;
  return static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

// Entries of a /proc directory, or nullopt if it cannot be listed.
std::optional<double> CountEntries(const char* path) {
  std::error_code error;
  std::filesystem::directory_iterator it(path, error);
  if (error) return std::nullopt;
  double count = 0;
  for (const auto& entry : it) {
    (void)entry;
    ++count;
  }
  return count;
}

void AddGauge(const char* name, const char* help, std::optional<double> value,
              std::vector<prometheus::MetricFamily>* out) {
  if (!value.has_value()) return;
  prometheus::MetricFamily family;
  family.name = name;
  family.help = help;
  family.type = prometheus::MetricType::Gauge;
  family.metric.emplace_back();
  family.metric.back().gauge.value = *value;
  out->push_back(std::move(family));
}

}  // namespace

std::vector<prometheus::MetricFamily> ProcessMetrics::Collect() const {
  std::vector<prometheus::MetricFamily> families;
  AddGauge("process_resident_memory_bytes", "Resident memory size in bytes", ResidentBytes(),
           &families);
  // The directory iterator's own descriptor is one of the entries; it is not counted.
  std::optional<double> fds = CountEntries("/proc/self/fd");
  if (fds.has_value()) *fds -= 1;
  AddGauge("process_open_fds", "Number of open file descriptors", fds, &families);
  AddGauge("process_threads", "Number of threads of the process", CountEntries("/proc/self/task"),
           &families);
  return families;
}

}  // namespace lander::server
