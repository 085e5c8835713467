// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/envs.h"

#include <algorithm>
#include <chrono>

#include "client/channel.h"
#include "client/remote_vector_env.h"
#include "server/sim/local_vector_env.h"
#include "server/sim/worker_pool.h"

namespace lander::trainer {
namespace {

// The config's timeouts are seconds (flags); ResumeOptions takes whole milliseconds.
std::chrono::milliseconds ToMillis(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
}

VectorEnvSpec SameStepSpec(const EnvOptions& options, int num_envs) {
  VectorEnvSpec spec;
  spec.options = options;
  spec.num_envs = num_envs;
  spec.autoreset = AutoresetMode::kSameStep;
  return spec;
}

class LocalEnvFactory final : public EnvFactory {
 public:
  explicit LocalEnvFactory(int threads) : pool_(threads) {}
  Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) override {
    std::unique_ptr<LocalVectorEnv> env;
    LANDER_RETURN_IF_ERROR(LocalVectorEnv::Create(SameStepSpec(options, num_envs), &pool_, &env));
    *out = std::move(env);
    return Status::Ok();
  }
  std::string Describe() const override {
    return "in-process (" + std::to_string(pool_.num_threads()) + " threads)";
  }

 private:
  WorkerPool pool_;
};

// One VectorEnv over several RemoteVectorEnvs ("shards", one Session stream each): env i of
// the whole lives in the shard whose range holds i. A step sends every shard's request before
// reading any reply, so the shards' round trips and physics overlap.
class ShardedRemoteEnv final : public VectorEnv {
 public:
  ShardedRemoteEnv(const VectorEnvSpec& spec, std::vector<std::unique_ptr<RemoteVectorEnv>> shards)
      : spec_(spec), shards_(std::move(shards)), replies_(shards_.size()) {
    int offset = 0;
    for (const auto& shard : shards_) {
      offsets_.push_back(offset);
      offset += shard->num_envs();
    }
  }

  const VectorEnvSpec& spec() const override { return spec_; }

  Status Reset(const ResetArgs& args, VectorStep* out) override {
    for (size_t k = 0; k < shards_.size(); ++k) {
      const int begin = offsets_[k], n = shards_[k]->num_envs();
      ResetArgs part;
      if (args.seed) part.seed = *args.seed + static_cast<uint64_t>(begin);
      if (!args.seeds.empty()) {
        part.seeds.assign(args.seeds.begin() + begin, args.seeds.begin() + begin + n);
      }
      if (!args.mask.empty()) {
        part.mask.assign(args.mask.begin() + begin, args.mask.begin() + begin + n);
      }
      LANDER_RETURN_IF_ERROR(shards_[k]->SendReset(part));
    }
    return ReceiveAll(out);
  }

  Status StepDiscrete(std::span<const int32_t> actions, VectorStep* out) override {
    if (static_cast<int>(actions.size()) != num_envs()) {
      return Status::InvalidArgument("expected " + std::to_string(num_envs()) +
                                     " discrete actions, got " + std::to_string(actions.size()));
    }
    for (size_t k = 0; k < shards_.size(); ++k) {
      LANDER_RETURN_IF_ERROR(
          shards_[k]->SendStepDiscrete(actions.subspan(offsets_[k], shards_[k]->num_envs())));
    }
    return ReceiveAll(out);
  }

  Status StepContinuous(std::span<const float> actions, VectorStep* out) override {
    const int width = kContinuousActionSize;
    if (static_cast<int>(actions.size()) != num_envs() * width) {
      return Status::InvalidArgument("expected " + std::to_string(num_envs() * width) +
                                     " continuous action values, got " +
                                     std::to_string(actions.size()));
    }
    for (size_t k = 0; k < shards_.size(); ++k) {
      LANDER_RETURN_IF_ERROR(shards_[k]->SendStepContinuous(
          actions.subspan(offsets_[k] * width, shards_[k]->num_envs() * width)));
    }
    return ReceiveAll(out);
  }

 private:
  // Reads every shard's reply (even after an error, so no shard is left with one pending) and
  // concatenates them.
  Status ReceiveAll(VectorStep* out) {
    Status first_error;
    for (size_t k = 0; k < shards_.size(); ++k) {
      const Status s = shards_[k]->Receive(&replies_[k]);
      if (!s.ok() && first_error.ok()) first_error = s;
    }
    if (!first_error.ok()) return first_error;
    if (out->num_envs() != num_envs()) out->Resize(num_envs());
    for (size_t k = 0; k < shards_.size(); ++k) {
      const VectorStep& r = replies_[k];
      const int begin = offsets_[k], n = shards_[k]->num_envs();
      std::copy(r.observations.begin(), r.observations.end(),
                out->observations.begin() + begin * kObservationSize);
      std::copy(r.rewards.begin(), r.rewards.end(), out->rewards.begin() + begin);
      std::copy(r.terminated.begin(), r.terminated.end(), out->terminated.begin() + begin);
      std::copy(r.truncated.begin(), r.truncated.end(), out->truncated.begin() + begin);
      if (r.has_final.size() == static_cast<size_t>(n)) {
        std::copy(r.has_final.begin(), r.has_final.end(), out->has_final.begin() + begin);
        std::copy(r.final_observations.begin(), r.final_observations.end(),
                  out->final_observations.begin() + begin * kObservationSize);
      } else {
        std::fill_n(out->has_final.begin() + begin, n, 0);
      }
    }
    return Status::Ok();
  }

  VectorEnvSpec spec_;
  std::vector<std::unique_ptr<RemoteVectorEnv>> shards_;
  std::vector<int> offsets_;
  std::vector<VectorStep> replies_;
};

class RemoteEnvFactory final : public EnvFactory {
 public:
  explicit RemoteEnvFactory(const RemoteEnvConfig& config) : config_(config) {
    if (config_.servers.empty()) config_.servers.push_back(kDefaultServerAddress);
    if (config_.client_id.empty()) config_.client_id = DefaultClientId();
  }

  Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) override {
    const int streams =
        std::clamp(config_.streams > 0 ? config_.streams : static_cast<int>(config_.servers.size()),
                   1, num_envs);
    // Fresh channels each time: after a server restart the old ones may sit in backoff.
    const std::vector<ChannelConfig> slots =
        SlotConfigs(std::max(streams, static_cast<int>(config_.servers.size())));
    std::vector<std::unique_ptr<RemoteVectorEnv>> shards;
    for (int k = 0; k < streams; ++k) {
      const int n = num_envs / streams + (k < num_envs % streams ? 1 : 0);
      ResumeOptions resume;
      resume.enabled = config_.resume;
      resume.timeout = ToMillis(config_.resume_timeout_seconds);
      resume.reply_timeout = ToMillis(config_.reply_timeout_seconds);
      resume.counters = counters_;
      // A rebuild's attempt a goes to slot k + a: the same server first (it may be back, or
      // a list with failover), then the next ones, so a dead replica costs one attempt.
      resume.reconnect = [slots, k](int attempt) {
        ChannelConfig c = slots[static_cast<size_t>(k + attempt) % slots.size()];
        c.connection_index = k;
        return CreateLanderChannel(c);
      };
      std::unique_ptr<RemoteVectorEnv> shard;
      LANDER_RETURN_IF_ERROR(
          RemoteVectorEnv::Create(resume.reconnect(0), SameStepSpec(options, n), resume, &shard));
      shards.push_back(std::move(shard));
    }
    *out = std::make_unique<ShardedRemoteEnv>(SameStepSpec(options, num_envs), std::move(shards));
    return Status::Ok();
  }

  EnvRecovery Recovery() const override {
    EnvRecovery r;
    r.rebuilds = counters_->rebuilds.load();
    r.moves = counters_->moves.load();
    r.replayed_steps = counters_->replayed_steps.load();
    r.failures = counters_->failures.load();
    r.rebuild_seconds = static_cast<double>(counters_->rebuild_micros.load()) / 1e6;
    return r;
  }

  std::string Describe() const override {
    std::string servers;
    for (const std::string& s : config_.servers) servers += (servers.empty() ? "" : ",") + s;
    const int streams =
        config_.streams > 0 ? config_.streams : static_cast<int>(config_.servers.size());
    return servers + " (" + std::to_string(streams) + " session stream" +
           (streams == 1 ? "" : "s") + (config_.round_robin ? ", round-robin" : "") + ")";
  }

 private:
  // The channel of each of `count` slots: slot k goes to server k mod S; with
  // --round-robin, the slots of one server name are spread over its replicas by
  // SpreadTargets (resolved anew on each Make, so a replica that went away is left out).
  std::vector<ChannelConfig> SlotConfigs(int count) const {
    const int servers = static_cast<int>(config_.servers.size());
    std::vector<std::vector<std::string>> targets(servers);
    for (int i = 0; i < servers; ++i) {
      const int here = std::max(count / servers + (i < count % servers ? 1 : 0), 1);
      targets[i] = config_.round_robin ? SpreadTargets(config_.servers[i], here)
                                       : std::vector<std::string>(here, config_.servers[i]);
    }
    std::vector<ChannelConfig> slots;
    for (int k = 0; k < count; ++k) {
      ChannelConfig c;
      c.target = targets[k % servers][k / servers];
      // A target SpreadTargets left as it was (an address list, a unix socket) still gets
      // gRPC's round-robin when asked for; a rotated list wants pick_first.
      const std::string& server = config_.servers[k % servers];
      c.round_robin = config_.round_robin && c.target == server;
      // A spread address list verifies TLS against the name it was resolved from.
      if (c.target != server) c.tls_server_name = TargetHostName(server);
      c.client_id = config_.client_id;
      c.security = config_.security;
      c.connection_index = k;
      slots.push_back(std::move(c));
    }
    return slots;
  }

  RemoteEnvConfig config_;
  std::shared_ptr<RecoveryCounters> counters_ = std::make_shared<RecoveryCounters>();
};

}  // namespace

std::unique_ptr<EnvFactory> MakeLocalEnvFactory(int threads) {
  return std::make_unique<LocalEnvFactory>(threads);
}

std::unique_ptr<EnvFactory> MakeRemoteEnvFactory(const RemoteEnvConfig& config) {
  return std::make_unique<RemoteEnvFactory>(config);
}

bool IsRetryable(const Status& status) {
  switch (status.code()) {
    case StatusCode::kUnavailable:
    case StatusCode::kDeadlineExceeded:
    case StatusCode::kAborted:
    case StatusCode::kCancelled:
    case StatusCode::kNotFound:
    case StatusCode::kResourceExhausted:
    case StatusCode::kUnknown:
    case StatusCode::kInternal:
      return true;
    default:
      return false;
  }
}

}  // namespace lander::trainer
