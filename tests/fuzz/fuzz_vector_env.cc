// Copyright 2026 The Lunar Lander Service Authors.
//
// Fuzzes the simulator through the vector env: arbitrary options (NaN, infinities, any double),
// seeds, reset masks and action sequences, in every autoreset mode, on the calling thread or
// a worker pool. Checks, after every call:
//   - options that ValidateOptions accepts make an env, others are refused with a message;
//   - observations and rewards are finite (every accepted input is finite);
//   - flags follow the mode: truncated exactly when the step count reaches max_episode_steps;
//     NEXT_STEP's step after an end only resets (reward 0, no flags); SAME_STEP reports a final
//     observation exactly for the envs that ended; DISABLED refuses to step a finished env;
//     rows a masked reset leaves alone keep their last observation;
//   - errors change nothing: a twin env that only ever sees the calls that succeeded gives
//     bit-identical results (every episode is seeded, so both are deterministic).

#include <fuzzer/FuzzedDataProvider.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "server/sim/local_vector_env.h"
#include "server/sim/worker_pool.h"
#include "tests/fuzz/fuzz_util.h"

namespace lander {
namespace {

constexpr int kMaxEnvs = 6;
constexpr int kMaxCalls = 64;

WorkerPool& Pool() {
  static WorkerPool pool(2);
  return pool;
}

// What the flags of each env must be, from the calls that succeeded so far.
struct EnvModel {
  bool has_reset = false;
  bool needs_reset = false;  // ended, not yet reset (NEXT_STEP and DISABLED)
  int steps = 0;             // since the episode began
};

VectorEnvSpec PickSpec(FuzzedDataProvider& in) {
  VectorEnvSpec spec;
  EnvOptions& o = spec.options;
  o.continuous = in.ConsumeBool();
  o.enable_wind = in.ConsumeBool();
  o.render = in.ConsumeIntegralInRange(0, 7) == 0;
  if (in.ConsumeBool())
    o.gravity = fuzz::PickDouble(in, in.ConsumeFloatingPointInRange(-12.0, 0.0));
  if (in.ConsumeBool())
    o.wind_power = fuzz::PickDouble(in, in.ConsumeFloatingPointInRange(0.0, 20.0));
  if (in.ConsumeBool()) {
    o.turbulence_power = fuzz::PickDouble(in, in.ConsumeFloatingPointInRange(0.0, 2.0));
  }
  o.max_episode_steps =
      in.ConsumeBool() ? in.ConsumeIntegralInRange(-1, 40) : in.ConsumeIntegral<int>();
  spec.num_envs = in.ConsumeIntegralInRange(-1, kMaxEnvs);
  spec.autoreset = static_cast<AutoresetMode>(in.ConsumeIntegralInRange(0, 2));
  spec.seed = in.ConsumeIntegral<uint64_t>();  // so that every episode is deterministic
  return spec;
}

ResetArgs PickReset(FuzzedDataProvider& in, int n) {
  ResetArgs args;
  if (in.ConsumeBool()) args.seed = in.ConsumeIntegral<uint64_t>();
  if (in.ConsumeIntegralInRange(0, 3) == 0) {
    const int count = in.ConsumeBool() ? n : in.ConsumeIntegralInRange(0, n + 1);
    for (int i = 0; i < count; ++i) args.seeds.push_back(in.ConsumeIntegral<uint64_t>());
  }
  if (in.ConsumeBool()) {
    const int count =
        in.ConsumeIntegralInRange(0, 3) != 0 ? n : in.ConsumeIntegralInRange(0, n + 1);
    for (int i = 0; i < count; ++i) args.mask.push_back(in.ConsumeIntegralInRange<uint8_t>(0, 2));
  }
  return args;
}

bool SameResults(const VectorStep& a, const VectorStep& b) {
  auto same = [](const char* what, const auto& x, const auto& y) {
    const bool equal = x.size() == y.size() &&
                       (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
    if (!equal) std::fprintf(stderr, "%s differ\n", what);
    return equal;
  };
  // Every field is compared (not short-circuited), so each difference is reported.
  const bool results[] = {
      same("observations", a.observations, b.observations), same("rewards", a.rewards, b.rewards),
      same("terminated", a.terminated, b.terminated), same("truncated", a.truncated, b.truncated),
      same("has_final", a.has_final, b.has_final)};
  return std::all_of(std::begin(results), std::end(results), [](bool r) { return r; });
}

class Harness {
 public:
  Harness(FuzzedDataProvider* in, const VectorEnvSpec& spec, std::unique_ptr<LocalVectorEnv> env,
          std::unique_ptr<LocalVectorEnv> twin)
      : in_(*in),
        spec_(spec),
        env_(std::move(env)),
        twin_(std::move(twin)),
        model_(spec.num_envs) {}

  void Run() {
    for (int call = 0; call < kMaxCalls && in_.remaining_bytes() > 0; ++call) {
      if (in_.ConsumeIntegralInRange(0, 9) == 0) {
        Reset();
      } else {
        Step();
      }
    }
  }

 private:
  void Reset();
  void Step();
  void CheckFinite() const {
    FUZZ_CHECK(fuzz::AllFinite(out_.observations), "non-finite observation");
    FUZZ_CHECK(fuzz::AllFinite(out_.rewards), "non-finite reward");
  }
  void CheckStepFlags(const std::vector<EnvModel>& before);

  FuzzedDataProvider& in_;
  const VectorEnvSpec spec_;
  std::unique_ptr<LocalVectorEnv> env_, twin_;
  std::vector<EnvModel> model_;
  VectorStep out_, twin_out_;
};

void Harness::Reset() {
  const ResetArgs args = PickReset(in_, spec_.num_envs);
  const std::vector<float> previous = twin_out_.observations;  // changed by successes only
  const Status status = env_->Reset(args, &out_);
  if (!status.ok()) {
    FUZZ_CHECK(status.code() == StatusCode::kInvalidArgument && !status.message().empty(),
               "reset failed with %d: %s", static_cast<int>(status.code()),
               status.message().c_str());
    return;
  }
  FUZZ_CHECK(twin_->Reset(args, &twin_out_).ok(), "the twin refused a reset that succeeded");
  FUZZ_CHECK(SameResults(out_, twin_out_), "an earlier error changed the env");
  CheckFinite();
  for (int i = 0; i < spec_.num_envs; ++i) {
    const bool selected = args.mask.empty() || args.mask[i] != 0;
    FUZZ_CHECK(out_.rewards[i] == 0 && !out_.terminated[i] && !out_.truncated[i],
               "env %d: reset reports a reward or flags", i);
    if (selected) {
      model_[i] = EnvModel{.has_reset = true};
    } else if (model_[i].has_reset) {
      FUZZ_CHECK(
          std::memcmp(&out_.observations[i * kObservationSize], &previous[i * kObservationSize],
                      kObservationSize * sizeof(float)) == 0,
          "env %d: left out of the reset but its observation changed", i);
    }
  }
}

void Harness::Step() {
  const int n = spec_.num_envs;
  const bool continuous =
      in_.ConsumeIntegralInRange(0, 15) == 0 ? !spec_.options.continuous : spec_.options.continuous;
  const int off_by = in_.ConsumeIntegralInRange(0, 15) == 0 ? in_.ConsumeIntegralInRange(-1, 1) : 0;
  const int count = std::max(0, (continuous ? 2 * n : n) + off_by);
  std::vector<int32_t> discrete;
  std::vector<float> floats;
  for (int i = 0; i < count; ++i) {
    if (continuous) {
      const double usual = in_.ConsumeFloatingPointInRange(-1.5, 1.5);
      floats.push_back(static_cast<float>(
          in_.ConsumeIntegralInRange(0, 31) == 0 ? fuzz::PickDouble(in_, usual) : usual));
    } else {
      discrete.push_back(in_.ConsumeIntegralInRange(0, 31) == 0 ? in_.ConsumeIntegral<int32_t>()
                                                                : in_.ConsumeIntegralInRange(0, 3));
    }
  }
  const std::vector<EnvModel> before = model_;
  const Status status =
      continuous ? env_->StepContinuous(floats, &out_) : env_->StepDiscrete(discrete, &out_);
  if (!status.ok()) {
    FUZZ_CHECK((status.code() == StatusCode::kInvalidArgument ||
                status.code() == StatusCode::kFailedPrecondition) &&
                   !status.message().empty(),
               "step failed with %d: %s", static_cast<int>(status.code()),
               status.message().c_str());
    return;
  }
  const Status twin = continuous ? twin_->StepContinuous(floats, &twin_out_)
                                 : twin_->StepDiscrete(discrete, &twin_out_);
  FUZZ_CHECK(twin.ok(), "the twin refused a step that succeeded: %s", twin.message().c_str());
  FUZZ_CHECK(SameResults(out_, twin_out_), "an earlier error changed the env");
  CheckFinite();
  CheckStepFlags(before);
}

void Harness::CheckStepFlags(const std::vector<EnvModel>& before) {
  const int max_steps = spec_.options.max_episode_steps;
  for (int i = 0; i < spec_.num_envs; ++i) {
    FUZZ_CHECK(before[i].has_reset, "env %d stepped before its first reset", i);
    EnvModel& m = model_[i];
    const bool ended = out_.terminated[i] || out_.truncated[i];
    if (spec_.autoreset == AutoresetMode::kNextStep && before[i].needs_reset) {
      FUZZ_CHECK(out_.rewards[i] == 0 && !ended, "env %d: NEXT_STEP reset step has reward/flags",
                 i);
      m = EnvModel{.has_reset = true};
      continue;
    }
    FUZZ_CHECK(spec_.autoreset != AutoresetMode::kDisabled || !before[i].needs_reset,
               "env %d stepped after its end with autoreset DISABLED", i);
    ++m.steps;
    FUZZ_CHECK(static_cast<bool>(out_.truncated[i]) == (m.steps >= max_steps),
               "env %d: truncated=%d after %d of %d steps", i, out_.truncated[i], m.steps,
               max_steps);
    const bool final = spec_.autoreset == AutoresetMode::kSameStep && ended;
    FUZZ_CHECK(static_cast<bool>(out_.has_final[i]) == final, "env %d: has_final=%d, ended=%d", i,
               out_.has_final[i], ended);
    if (final) {
      FUZZ_CHECK(fuzz::AllFinite(std::span<const float>(
                     &out_.final_observations[i * kObservationSize], kObservationSize)),
                 "env %d: non-finite final observation", i);
      m.steps = 0;
    } else if (ended) {
      m.needs_reset = true;
    }
  }
}

}  // namespace
}  // namespace lander

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lander;
  FuzzedDataProvider in(data, size);
  const VectorEnvSpec spec = PickSpec(in);
  const bool valid = ValidateOptions(spec.options).ok() && spec.num_envs >= 1;
  WorkerPool* pool = in.ConsumeBool() ? &Pool() : nullptr;
  std::unique_ptr<LocalVectorEnv> env, twin;
  const Status made = LocalVectorEnv::Create(spec, pool, &env);
  FUZZ_CHECK(made.ok() == valid, "Create gave '%s' for options ValidateOptions %s",
             made.message().c_str(), valid ? "accepts" : "refuses");
  if (!made.ok()) {
    FUZZ_CHECK(made.code() == StatusCode::kInvalidArgument && !made.message().empty(),
               "bad options refused with %d", static_cast<int>(made.code()));
    return 0;
  }
  FUZZ_CHECK(LocalVectorEnv::Create(spec, nullptr, &twin).ok(), "the twin could not be made");
  Harness harness(&in, spec, std::move(env), std::move(twin));
  harness.Run();
  return 0;
}
