// Copyright 2026 The Lunar Lander Service Authors.
//
// The tests' names for the Prometheus scrape helpers, which live in client/metrics_scrape.h
// (lander-client load reads the server's endpoint with them too).

#ifndef LANDER_TESTS_SUPPORT_METRICS_SCRAPE_H_
#define LANDER_TESTS_SUPPORT_METRICS_SCRAPE_H_

#include "client/metrics_scrape.h"

namespace lander::testing {

using ::lander::FindSample;
using ::lander::HttpGet;
using ::lander::ScrapeMetrics;

}  // namespace lander::testing

#endif  // LANDER_TESTS_SUPPORT_METRICS_SCRAPE_H_
