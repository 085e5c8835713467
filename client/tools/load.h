// Copyright 2026 The Lunar Lander Service Authors.
//
// `lander-client load`: many concurrent Session streams against one lander-server. Each
// stream makes its own vector (Make, Reset), steps it with random actions until the run's
// time is up, closes it and ends the stream. With churn, every stream life instead lasts a
// random time (uniform in (0, 2 x churn_mean_seconds)), after which the slot reconnects with a
// new stream and a new vector; a `churn` share of the lives end abruptly *with a step request
// in flight* (the call is cancelled, as when a client process dies), the others close cleanly.
//
// All streams are driven by gRPC's callback API from one process (no thread per stream), so
// thousands of streams fit in a few threads; they are spread over `connections` channels.
//
// With rpc_floor the streams send GetSpec where they would step (see LoadOptions).
//
// Prints: env steps per second over the window in which every stream was running, the
// latency of step requests (p50/p99/p999, each request from its write to its reply), errors
// by status code (in-band request errors and stream errors apart from the cancellations churn
// made), and the server's RSS, open fds, live envs and sessions before, during (peak) and
// after the run, read from its metrics endpoint (`metrics` address; empty: not read).

#ifndef LANDER_CLIENT_TOOLS_LOAD_H_
#define LANDER_CLIENT_TOOLS_LOAD_H_

#include <ostream>
#include <string>

#include "client/channel.h"
#include "server/sim/status.h"

namespace lander {

struct LoadOptions {
  ChannelConfig channel;
  int sessions = 100;               // concurrent streams (slots)
  int envs = 1;                     // envs per session's vector
  double seconds = 10.0;            // stepping time, from the start of the run
  int connections = 4;              // channels (TCP connections) the streams are spread over
  double churn = 0.0;               // share of stream lives cut short (0..1)
  double churn_mean_seconds = 2.0;  // mean life of a churned stream (uniform in (0, 2x))
  std::string metrics;              // the server's metrics endpoint host:port; empty: not read
  double sample_every = 1.0;        // seconds between metric samples during the run
  std::string samples_csv;          // also write every sample here (t,rss,fds,envs,sessions)
  double settle_seconds = 10.0;     // after the run, how long the server gets to free every env
  // What each stepping round trip sends. false: a Step of the vector (random actions). true:
  // an in-session GetSpec instead, the same streams and round trips with no physics, so the
  // run measures the RPC floor at this concurrency (its rate is the most any server could
  // step at one request per env, whatever its physics cost).
  bool rpc_floor = false;
};

// Runs the load and prints the report. OK iff no request and no stream failed other than by
// the churn's own cancellations, and (with metrics) the server's live envs and sessions came
// back to their values before the run; otherwise the status says what went wrong (the report
// is printed either way).
Status RunLoad(const LoadOptions& options, std::ostream& out);

}  // namespace lander

#endif  // LANDER_CLIENT_TOOLS_LOAD_H_
