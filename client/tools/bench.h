// Copyright 2026 The Lunar Lander Service Authors.
//
// `lander-client bench`: what the wire costs. Against a running lander-server it measures
// (a) the single-env step round trip over unary calls and over the session stream, (b) env
// steps per second for batches of envs on 1 and more sessions, and (c) the same workload
// in-process (LocalVectorEnv on a WorkerPool with as many threads as the server's physics
// pool), side by side, with the ratio remote / in-process. Prints a table; optionally JSON.
//
// The server and this program share the machine's cores, as they do when a trainer and the
// server run on one host, so the ratio includes the client's own cost.

#ifndef LANDER_CLIENT_TOOLS_BENCH_H_
#define LANDER_CLIENT_TOOLS_BENCH_H_

#include <grpcpp/channel.h>

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "client/channel.h"
#include "server/sim/status.h"

namespace lander {

struct BenchOptions {
  ChannelConfig channel;        // sessions get their own connections (connection_index)
  double seconds = 1.0;         // measured time per column of a table cell
  int rounds = 4;               // the columns of a cell take turns in this many slices
  double warmup_seconds = 0.2;  // unmeasured time before each cell
  int workers = 0;              // in-process physics threads; 0 = one per core
  std::vector<int> batches = {1, 8, 64, 256};
  std::vector<int> sessions = {1, 4};
  // Requests kept in flight per session in the pipelined column (0 or 1 = no such column).
  int pipeline = 2;
  bool continuous = false;
  // Instead of the tables: env steps/s with the journal (resume) on vs off, per batch, with
  // the session RPC floor beside.
  bool journal_overhead = false;
  std::string json_path;  // also write the figures here, if set
};

Status RunBench(const BenchOptions& options, std::ostream& out);

}  // namespace lander

#endif  // LANDER_CLIENT_TOOLS_BENCH_H_
