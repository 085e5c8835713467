// Copyright 2026 The Lunar Lander Service Authors.
//
// Scripted VectorEnvs for trainer tests: small, exactly known dynamics, SAME_STEP autoreset,
// and failure injection, so PPO's bookkeeping (truncation bootstraps, episode accounting,
// fault recovery) can be checked against hand-computed values.

#ifndef LANDER_TESTS_TRAINER_FAKE_ENV_H_
#define LANDER_TESTS_TRAINER_FAKE_ENV_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "server/sim/vector_env.h"
#include "trainer/envs.h"

namespace lander::trainer::testing {

// Env e at step t of its episode observes [t / 10, e, 1, 0, 0, 0, 0, 0]. Episodes last
// `episode_length` steps and end by termination, or by truncation if `truncate`. Reward: the
// `reward` function of the action (discrete) or of the first action component (continuous).
struct ScriptedEnvConfig {
  int num_envs = 2;
  int episode_length = 5;
  bool truncate = false;
  bool continuous = false;
  std::function<double(double action)> reward = [](double) { return 1.0; };
  // Step calls after which every further step fails with UNAVAILABLE (< 0: never).
  int fail_after_steps = -1;
};

class ScriptedEnv final : public VectorEnv {
 public:
  explicit ScriptedEnv(const ScriptedEnvConfig& config) : config_(config) {
    spec_.options.continuous = config.continuous;
    spec_.num_envs = config.num_envs;
    spec_.autoreset = AutoresetMode::kSameStep;
    t_.assign(config.num_envs, 0);
  }

  const VectorEnvSpec& spec() const override { return spec_; }

  Status Reset(const ResetArgs&, VectorStep* out) override {
    out->Resize(num_envs());
    for (int e = 0; e < num_envs(); ++e) {
      t_[e] = 0;
      Observe(e, &out->observations[e * kObservationSize]);
    }
    return Status::Ok();
  }

  Status StepDiscrete(std::span<const int32_t> actions, VectorStep* out) override {
    std::vector<double> a(actions.begin(), actions.end());
    return Step(a, out);
  }

  Status StepContinuous(std::span<const float> actions, VectorStep* out) override {
    last_continuous_actions_.assign(actions.begin(), actions.end());
    std::vector<double> a;
    for (int e = 0; e < num_envs(); ++e) a.push_back(actions[e * kContinuousActionSize]);
    return Step(a, out);
  }

  int steps_taken() const { return steps_; }
  // The actions of the last StepContinuous, as sent (num_envs x 2, env order).
  const std::vector<float>& last_continuous_actions() const { return last_continuous_actions_; }

  // The observation env e sees at step t of an episode.
  static std::vector<float> ObservationAt(int t, int e) {
    return {static_cast<float>(t) / 10.0f, static_cast<float>(e), 1, 0, 0, 0, 0, 0};
  }

 private:
  void Observe(int e, float* row) const {
    const std::vector<float> obs = ObservationAt(t_[e], e);
    std::copy(obs.begin(), obs.end(), row);
  }

  Status Step(const std::vector<double>& actions, VectorStep* out) {
    if (config_.fail_after_steps >= 0 && steps_ >= config_.fail_after_steps) {
      return Status::Unavailable("scripted server went away");
    }
    ++steps_;
    out->Resize(num_envs());
    for (int e = 0; e < num_envs(); ++e) {
      ++t_[e];
      out->rewards[e] = config_.reward(actions[e]);
      const bool ended = t_[e] >= config_.episode_length;
      out->terminated[e] = ended && !config_.truncate;
      out->truncated[e] = ended && config_.truncate;
      out->has_final[e] = ended;
      if (ended) {
        Observe(e, &out->final_observations[e * kObservationSize]);
        t_[e] = 0;
      }
      Observe(e, &out->observations[e * kObservationSize]);
    }
    return Status::Ok();
  }

  ScriptedEnvConfig config_;
  VectorEnvSpec spec_;
  std::vector<int> t_;
  int steps_ = 0;
  std::vector<float> last_continuous_actions_;
};

// Wraps another factory: the envs of the `fail_generation`-th Make (0-based) break after
// `fail_after_steps` steps, and the `refuse_makes` Makes after that fail with UNAVAILABLE, as
// a server that died and takes a moment to come back.
class FlakyEnvFactory final : public EnvFactory {
 public:
  FlakyEnvFactory(EnvFactory* inner, int fail_generation, int fail_after_steps, int refuse_makes)
      : inner_(inner),
        fail_generation_(fail_generation),
        fail_after_steps_(fail_after_steps),
        refuse_makes_(refuse_makes) {}

  Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) override {
    ++makes_;
    if (failed_ && refused_ < refuse_makes_) {
      ++refused_;
      return Status::Unavailable("connection refused (scripted)");
    }
    std::unique_ptr<VectorEnv> env;
    LANDER_RETURN_IF_ERROR(inner_->Make(options, num_envs, &env));
    if (successes_++ == fail_generation_) {
      *out = std::make_unique<FailingEnv>(std::move(env), fail_after_steps_, &failed_);
    } else {
      *out = std::move(env);
    }
    return Status::Ok();
  }
  std::string Describe() const override { return "flaky(" + inner_->Describe() + ")"; }
  int makes() const { return makes_; }

 private:
  class FailingEnv final : public VectorEnv {
   public:
    FailingEnv(std::unique_ptr<VectorEnv> inner, int fail_after, bool* failed)
        : inner_(std::move(inner)), fail_after_(fail_after), failed_(failed) {}
    const VectorEnvSpec& spec() const override { return inner_->spec(); }
    Status Reset(const ResetArgs& args, VectorStep* out) override {
      return inner_->Reset(args, out);
    }
    Status StepDiscrete(std::span<const int32_t> a, VectorStep* out) override {
      LANDER_RETURN_IF_ERROR(Tick());
      return inner_->StepDiscrete(a, out);
    }
    Status StepContinuous(std::span<const float> a, VectorStep* out) override {
      LANDER_RETURN_IF_ERROR(Tick());
      return inner_->StepContinuous(a, out);
    }

   private:
    Status Tick() {
      if (steps_++ >= fail_after_) {
        *failed_ = true;
        return Status::Unavailable("stream broken (scripted)");
      }
      return Status::Ok();
    }
    std::unique_ptr<VectorEnv> inner_;
    int fail_after_;
    bool* failed_;
    int steps_ = 0;
  };

  EnvFactory* inner_;
  int fail_generation_;
  int fail_after_steps_;
  int refuse_makes_;
  int makes_ = 0;
  int successes_ = 0;
  int refused_ = 0;
  bool failed_ = false;
};

// Wraps another factory and calls `on_step(total steps so far)` after every step of its envs,
// e.g. to request a stop at a known point.
class SteppingHookFactory final : public EnvFactory {
 public:
  SteppingHookFactory(EnvFactory* inner, std::function<void(int64_t)> on_step)
      : inner_(inner), on_step_(std::move(on_step)) {}
  Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) override {
    std::unique_ptr<VectorEnv> env;
    LANDER_RETURN_IF_ERROR(inner_->Make(options, num_envs, &env));
    *out = std::make_unique<HookedEnv>(std::move(env), this);
    return Status::Ok();
  }
  std::string Describe() const override { return inner_->Describe(); }

 private:
  class HookedEnv final : public VectorEnv {
   public:
    HookedEnv(std::unique_ptr<VectorEnv> inner, SteppingHookFactory* owner)
        : inner_(std::move(inner)), owner_(owner) {}
    const VectorEnvSpec& spec() const override { return inner_->spec(); }
    Status Reset(const ResetArgs& args, VectorStep* out) override {
      return inner_->Reset(args, out);
    }
    Status StepDiscrete(std::span<const int32_t> a, VectorStep* out) override {
      LANDER_RETURN_IF_ERROR(inner_->StepDiscrete(a, out));
      owner_->on_step_(++owner_->steps_);
      return Status::Ok();
    }
    Status StepContinuous(std::span<const float> a, VectorStep* out) override {
      LANDER_RETURN_IF_ERROR(inner_->StepContinuous(a, out));
      owner_->on_step_(++owner_->steps_);
      return Status::Ok();
    }

   private:
    std::unique_ptr<VectorEnv> inner_;
    SteppingHookFactory* owner_;
  };

  EnvFactory* inner_;
  std::function<void(int64_t)> on_step_;
  int64_t steps_ = 0;
};

// Makes ScriptedEnvs.
class ScriptedEnvFactory final : public EnvFactory {
 public:
  explicit ScriptedEnvFactory(ScriptedEnvConfig config) : config_(std::move(config)) {}
  Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) override {
    ScriptedEnvConfig c = config_;
    c.num_envs = num_envs;
    c.continuous = options.continuous;
    *out = std::make_unique<ScriptedEnv>(c);
    return Status::Ok();
  }
  std::string Describe() const override { return "scripted"; }

 private:
  ScriptedEnvConfig config_;
};

}  // namespace lander::trainer::testing

#endif  // LANDER_TESTS_TRAINER_FAKE_ENV_H_
