// Copyright 2026 The Lunar Lander Service Authors.
//
// Prometheus's own linter for a scrape, for the tests of both metrics endpoints.

#ifndef LANDER_TESTS_SUPPORT_PROMTOOL_H_
#define LANDER_TESTS_SUPPORT_PROMTOOL_H_

#include <string>

namespace lander::testing {

struct PromtoolVerdict {
  int exit_code = -1;  // promtool's; -1 if it could not be run
  std::string output;  // what it printed, stdout and stderr
};

// Runs `promtool check metrics` (Debian's prometheus package) on `exposition`, a scrape in
// the text format. Thread-compatible; writes a temporary file, removed before it returns.
PromtoolVerdict PromtoolCheckMetrics(const std::string& exposition);

}  // namespace lander::testing

#endif  // LANDER_TESTS_SUPPORT_PROMTOOL_H_
