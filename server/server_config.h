// Copyright 2026 The Lunar Lander Service Authors.
//
// The limits a lander-server enforces, as set by its flags and reported by GetSpec.

#ifndef LANDER_SERVER_SERVER_CONFIG_H_
#define LANDER_SERVER_SERVER_CONFIG_H_

#include <string_view>

namespace lander::server {

inline constexpr std::string_view kServerVersion = "0.1.0";

struct ServerLimits {
  int max_envs_total = 4096;       // envs on the server, all clients together
  int max_envs_per_client = 1024;  // 0 = no per-client quota
  int max_envs_per_vector = 1024;  // num_envs of one Make (the batch)
  // Vectors made by unary Make that no request touched for this long are reclaimed.
  // <= 0 disables the lease.
  double lease_timeout_seconds = 300.0;
};

// How Reset and Step share the worker pool between clients (docs/fair-sharing.md). Not
// limits: GetSpec does not report them.
struct Scheduling {
  // A batch is split into pool tasks of at most this many envs, which other clients' tasks
  // interleave with (the pool serves clients round robin, one task per turn). <= 0: one task
  // per worker, however large the batch.
  int max_envs_per_task = 32;
  // Batches of at most this many envs run on the gRPC thread that received the request,
  // without the hand-off to a worker (which costs more than a few envs' physics). 0: every
  // batch goes to the pool.
  int inline_max_envs = 4;
};

}  // namespace lander::server

#endif  // LANDER_SERVER_SERVER_CONFIG_H_
