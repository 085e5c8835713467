// Copyright 2026 The Lunar Lander Service Authors.
//
// `lander-client fairness`: how much a greedy client slows a small one down on a shared
// lander-server. A "victim" client steps a small vector (1 env) back to back on a Session
// stream while a "neighbour" client (another client id) steps large vectors (1,024 envs) back
// to back on several sessions. The victim's step latency is measured alone and beside the
// neighbour, in alternating turns, next to the RPC floor (a bare Session GetSpec round trip,
// which needs no env and no physics thread) measured the same way, and the neighbour's
// throughput while it runs. Prints a table; optionally JSON.
//
// The neighbour holds sessions x envs envs under one client id: the server needs
// --max-envs-per-client and --max-envs at least that high (4,096 and 4,097 for the defaults).

#ifndef LANDER_CLIENT_TOOLS_FAIRNESS_H_
#define LANDER_CLIENT_TOOLS_FAIRNESS_H_

#include <ostream>
#include <string>

#include "client/channel.h"
#include "server/sim/status.h"

namespace lander {

struct FairnessOptions {
  // Target and transport; the victim sends client_id + "-victim", the neighbour
  // client_id + "-neighbour". Every session gets its own connection.
  ChannelConfig channel;
  double seconds = 2.0;         // measured time of each of the four figures, over all turns
  int rounds = 4;               // alone and beside the neighbour take turns this many times
  double warmup_seconds = 0.3;  // unmeasured time after the neighbour starts, in each turn
  int victim_envs = 1;
  int neighbour_sessions = 4;
  int neighbour_envs = 1024;
  bool continuous = false;
  std::string json_path;  // also write the figures here, if set
};

Status RunFairness(const FairnessOptions& options, std::ostream& out);

}  // namespace lander

#endif  // LANDER_CLIENT_TOOLS_FAIRNESS_H_
