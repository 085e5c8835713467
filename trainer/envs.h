// Copyright 2026 The Lunar Lander Service Authors.
//
// Where the trainer's envs come from. An EnvFactory makes a VectorEnv of N landers in
// SAME_STEP autoreset mode (the final observation of a truncated episode is what PPO
// bootstraps from): in-process (LocalVectorEnv on a WorkerPool), or remote on lander-server,
// with the N envs spread over several Session streams and, when several servers are given (a
// list of addresses, or a dns:/// name that resolves to several replicas with round-robin),
// over those servers.
//
// Thread-safety: a factory is used by one thread; the envs it makes follow VectorEnv's rules.

#ifndef LANDER_TRAINER_ENVS_H_
#define LANDER_TRAINER_ENVS_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "client/channel.h"
#include "server/sim/status.h"
#include "server/sim/vector_env.h"

namespace lander::trainer {

// What the remote envs' rebuilds have done so far (client/remote_vector_env.h, resume).
struct EnvRecovery {
  int64_t rebuilds = 0;        // vectors rebuilt on a new session, moves included
  int64_t moves = 0;           // rebuilds that left a draining server
  int64_t replayed_steps = 0;  // actions those rebuilds replayed
  int64_t failures = 0;        // faults a rebuild could not cure (the trainer re-made its envs)
  double rebuild_seconds = 0;  // time from the faults to their rebuilt vectors, summed
};

class EnvFactory {
 public:
  virtual ~EnvFactory() = default;
  // Makes (does not reset) num_envs envs with `options`, autoreset SAME_STEP.
  virtual Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) = 0;
  // For logs: "in-process (2 threads)", "127.0.0.1:50051 (4 streams)".
  virtual std::string Describe() const = 0;
  // Totals over every env this factory has made; zero for in-process envs.
  virtual EnvRecovery Recovery() const { return {}; }
};

// `threads` <= 0: one per core.
std::unique_ptr<EnvFactory> MakeLocalEnvFactory(int threads);

struct RemoteEnvConfig {
  // gRPC targets ("host:port", "dns:///name:port", ...). Each gets its own channel.
  std::vector<std::string> servers = {"127.0.0.1:50051"};
  // Session streams to spread the envs over; 0 = one per server. Stream k uses server
  // k mod servers.size().
  int streams = 0;
  // Spread each channel's streams over every address its target resolves to.
  bool round_robin = false;
  // x-lander-client-id; empty = DefaultClientId().
  std::string client_id;
  // TLS and token of every channel (client/security.h loads it from the flags).
  ChannelSecurity security;
  // Journal the envs and rebuild them on a fault (on the same server or the next one of
  // `servers` / of the addresses a name resolves to), so that a fault a rebuild can cure
  // never reaches the training loop. Off: today's re-make of all envs on a fault.
  bool resume = true;
  // Bound on one rebuild, retries included; past it the fault reaches the training loop.
  double resume_timeout_seconds = 30;
  // Bound on the wait for each reply of a stream (a frozen host or a black-holed link); past
  // it the stream counts as broken. 0 = no bound.
  double reply_timeout_seconds = 60;
};

std::unique_ptr<EnvFactory> MakeRemoteEnvFactory(const RemoteEnvConfig& config);

// Retry policy of the training loop: true for the errors a restart or a network blip causes
// (the server went away, the stream broke, the server forgot the vector), false for errors
// that retrying cannot fix (bad arguments, permissions).
bool IsRetryable(const Status& status);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_ENVS_H_
