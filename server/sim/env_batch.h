// Copyright 2026 The Lunar Lander Service Authors.
//
// EnvBatch holds the N landers of one vector and applies Gymnasium's autoreset rules. It
// separates checking a request (once, up front, so a bad request changes nothing) from doing
// it (over any split of the env index range, so a worker pool can run disjoint ranges in
// parallel). LocalVectorEnv and the server's vector registry both build on it.
//
// Thread-safety: Validate* and Prepare* must not run concurrently with anything else on the
// batch. After a successful Prepare*, *Range calls on disjoint [begin, end) ranges may run
// concurrently from different threads; the caller joins them before the next request.

#ifndef LANDER_SIM_ENV_BATCH_H_
#define LANDER_SIM_ENV_BATCH_H_

#include <memory>
#include <span>
#include <vector>

#include "server/sim/lunar_lander.h"
#include "server/sim/vector_env.h"

namespace lander {

// Per-env results of the range calls, to feed metrics without a second pass.
struct EpisodeEnd {
  EpisodeOutcome outcome = EpisodeOutcome::kNone;  // kNone: the env did not finish this step
  double episode_return = 0.0;
  int episode_length = 0;
};

class EnvBatch {
 public:
  // INVALID_ARGUMENT for bad options or num_envs < 1.
  static Status Create(const VectorEnvSpec& spec, std::unique_ptr<EnvBatch>* out);
  // REQUIRES: a spec Create() would accept.
  explicit EnvBatch(const VectorEnvSpec& spec);

  const VectorEnvSpec& spec() const { return spec_; }
  int num_envs() const { return spec_.num_envs; }
  // Env `index` (0 <= index < num_envs()), e.g. to draw it. Not while a request runs.
  LunarLander* env(int index) { return envs_[index].get(); }

  // Checks a reset request: seeds count, mask size. Then records it for ResetRange.
  Status PrepareReset(const ResetArgs& args);
  void ResetRange(int begin, int end, VectorStep* out);

  // Checks a step request (count, values, preconditions). Then records it for StepRange.
  // The spans must stay valid until the last StepRange of this request returns.
  Status PrepareStepDiscrete(std::span<const int32_t> actions);
  Status PrepareStepContinuous(std::span<const float> actions);
  // Steps envs [begin, end). `ends` (may be null) receives, per env index, how an episode
  // ended in this step (size num_envs).
  void StepRange(int begin, int end, VectorStep* out, std::vector<EpisodeEnd>* ends);

  // Episode starts, for clients that journal their envs to rebuild them elsewhere. After a
  // ResetRange or StepRange over env i: whether a new episode of env i began in it (a reset,
  // or an autoreset in NEXT_STEP or SAME_STEP mode), and the RNG state it began from.
  bool episode_began(int i) const { return began_[i] != 0; }
  const Pcg64State& episode_start(int i) const { return envs_[i]->episode_start(); }

  // The actions replayed into one env, as the client sent them since its episode began.
  struct ReplayLog {
    std::span<const int32_t> discrete;  // discrete vectors: one per step
    std::span<const float> continuous;  // continuous vectors: [main, lateral] per step
  };
  // Rebuilds env i: starts an episode from `start` and steps it through `log`, leaving the
  // env where the client left it (in NEXT_STEP or DISABLED mode "finished, waiting for a
  // reset" if the last action ended the episode). Returns its observation in *reached.
  // REQUIRES: the log has the vector's action kind, valid values and at most
  // max_episode_steps steps. FAILED_PRECONDITION if the episode ends before the last action
  // (or at it in SAME_STEP mode, which would have begun a new episode): the log is not this
  // episode's. Like ResetRange, calls for distinct envs may run concurrently.
  Status ReplayEnv(int i, const Pcg64State& start, const ReplayLog& log, Observation* reached);

 private:
  // FAILED_PRECONDITION for an env never reset, or finished with autoreset DISABLED.
  Status CheckSteppable() const;
  void StepOne(int i, VectorStep* out, std::vector<EpisodeEnd>* ends);
  // Resets env i's episode bookkeeping after a reset that returned `first`.
  void BeginEpisode(int i, const Observation& first);
  // Step `t` of a replay log into env i; its result in *out.
  void ReplayStep(int i, const ReplayLog& log, size_t t, StepResult* out);
  void WriteObservation(const Observation& obs, float* row) const;

  VectorEnvSpec spec_;
  std::vector<std::unique_ptr<LunarLander>> envs_;
  std::vector<uint8_t> needs_reset_;  // NEXT_STEP: finished last step; DISABLED: finished
  std::vector<double> episode_return_;
  std::vector<int> episode_length_;
  std::vector<Observation> last_obs_;
  std::vector<uint8_t> began_;  // 1 where the last range call began a new episode

  // The request being executed (set by Prepare*).
  ResetArgs reset_args_;
  std::span<const int32_t> discrete_actions_;
  std::span<const float> continuous_actions_;
};

}  // namespace lander

#endif  // LANDER_SIM_ENV_BATCH_H_
