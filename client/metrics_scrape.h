// Copyright 2026 The Lunar Lander Service Authors.
//
// Reading a Prometheus endpoint: a plain HTTP/1.0 GET (numeric host), and a lookup of one
// sample in the text exposition format. Used by the tests and by `lander-client load`.
//
// Thread-safety: free functions without shared state.

#ifndef LANDER_CLIENT_METRICS_SCRAPE_H_
#define LANDER_CLIENT_METRICS_SCRAPE_H_

#include <optional>
#include <string>
#include <string_view>

#include "server/sim/status.h"

namespace lander {
// GETs http://<address><path> ("host:port", numeric IPv4 host) and stores the body. UNAVAILABLE
// if the connection fails, INTERNAL on a non-200 answer.
Status HttpGet(const std::string& address, const std::string& path, std::string* body);

// HttpGet(address, "/metrics").
Status ScrapeMetrics(const std::string& address, std::string* body);

// The value of the sample whose series is spelled exactly `series` in the exposition text,
// e.g. "lander_envs_live" or "lander_episodes_total{outcome=\"landed\"}" (prometheus-cpp
// prints labels sorted by name). nullopt if no such line.
std::optional<double> FindSample(std::string_view exposition, std::string_view series);

}  // namespace lander

#endif  // LANDER_CLIENT_METRICS_SCRAPE_H_
