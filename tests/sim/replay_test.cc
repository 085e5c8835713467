// Copyright 2026 The Lunar Lander Service Authors.
//
// Rebuilding envs from their episode start (issue 17): an EnvBatch driven with random actions
// keeps, per env, what a journaling client keeps (the RNG state where its episode began and
// the actions since); at checkpoints a second batch is rebuilt from that by ReplayEnv, and
// from then on both batches are stepped side by side and must agree bit for bit: the
// observation reached, and every later reward, flag and autoreset. This checks the position
// a replay leaves an env in (NEXT_STEP's and DISABLED's "finished, waiting for a reset", the
// TimeLimit's elapsed-step count) in every mode, discrete and continuous, wind and render on.

#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "server/sim/env_batch.h"
#include "server/sim/numpy_random.h"

namespace lander {
namespace {

// What a client journals for one env.
struct Journal {
  Pcg64State start;
  std::vector<int32_t> discrete;
  std::vector<float> continuous;
};

std::unique_ptr<EnvBatch> MakeBatch(const VectorEnvSpec& spec) {
  std::unique_ptr<EnvBatch> batch;
  EXPECT_TRUE(EnvBatch::Create(spec, &batch).ok());
  return batch;
}

bool BitEqual(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

bool SameStep(const VectorStep& a, const VectorStep& b) {
  return BitEqual(a.observations, b.observations) && a.rewards == b.rewards &&
         a.terminated == b.terminated && a.truncated == b.truncated;
}

class Driver {
 public:
  Driver(const VectorEnvSpec& spec, uint64_t seed)
      : spec_(spec), rng_(seed), batch_(MakeBatch(spec)), journals_(spec.num_envs) {
    out_.Resize(spec.num_envs);
    ResetArgs args;
    args.seed = seed;
    EXPECT_TRUE(batch_->PrepareReset(args).ok());
    batch_->ResetRange(0, spec.num_envs, &out_);
    Record(nullptr);
  }

  // One step with random actions (a reset of finished envs first in DISABLED mode);
  // `twin`, if given, gets the same requests and must give the same results.
  void Step(EnvBatch* twin) {
    if (spec_.autoreset == AutoresetMode::kDisabled) ResetFinished(twin);
    const int n = spec_.num_envs;
    std::vector<int32_t> discrete(n);
    std::vector<float> continuous(2 * n);
    for (int32_t& a : discrete) a = static_cast<int32_t>(rng_() % 4);
    for (float& a : continuous) a = std::uniform_real_distribution<float>(-1.2f, 1.2f)(rng_);
    if (spec_.options.continuous) {
      ASSERT_TRUE(batch_->PrepareStepContinuous(continuous).ok());
    } else {
      ASSERT_TRUE(batch_->PrepareStepDiscrete(discrete).ok());
    }
    batch_->StepRange(0, n, &out_, nullptr);
    if (twin != nullptr) {
      VectorStep twin_out;
      twin_out.Resize(n);
      if (spec_.options.continuous) {
        ASSERT_TRUE(twin->PrepareStepContinuous(continuous).ok());
      } else {
        ASSERT_TRUE(twin->PrepareStepDiscrete(discrete).ok());
      }
      twin->StepRange(0, n, &twin_out, nullptr);
      ASSERT_TRUE(SameStep(out_, twin_out));
    }
    for (int i = 0; i < n; ++i) {
      if (batch_->episode_began(i)) continue;  // the NEXT_STEP reset step is not journaled
      journals_[i].discrete.push_back(discrete[i]);
      journals_[i].continuous.push_back(continuous[2 * i]);
      journals_[i].continuous.push_back(continuous[2 * i + 1]);
    }
    Record(twin);
  }

  // A batch rebuilt from the journals; checks each env reached the observation seen last.
  std::unique_ptr<EnvBatch> Rebuild() {
    auto rebuilt = MakeBatch(spec_);
    for (int i = 0; i < spec_.num_envs; ++i) {
      const Journal& j = journals_[i];
      const EnvBatch::ReplayLog log{spec_.options.continuous ? std::span<const int32_t>()
                                                             : std::span<const int32_t>(j.discrete),
                                    spec_.options.continuous ? std::span<const float>(j.continuous)
                                                             : std::span<const float>()};
      Observation reached;
      const Status status = rebuilt->ReplayEnv(i, j.start, log, &reached);
      EXPECT_TRUE(status.ok()) << status.ToString();
      std::vector<float> expected(&out_.observations[i * kObservationSize],
                                  &out_.observations[(i + 1) * kObservationSize]);
      EXPECT_TRUE(BitEqual(std::vector<float>(reached.begin(), reached.end()), expected))
          << "env " << i;
    }
    return rebuilt;
  }

  const std::vector<Journal>& journals() const { return journals_; }

 private:
  void Record(EnvBatch* twin) {
    for (int i = 0; i < spec_.num_envs; ++i) {
      if (!batch_->episode_began(i)) continue;
      journals_[i] = Journal{batch_->episode_start(i), {}, {}};
      if (twin != nullptr) {
        EXPECT_TRUE(twin->episode_began(i));
        EXPECT_EQ(twin->episode_start(i), batch_->episode_start(i));
      }
    }
  }

  void ResetFinished(EnvBatch* twin) {
    ResetArgs args;
    args.mask.assign(spec_.num_envs, 0);
    bool any = false;
    for (int i = 0; i < spec_.num_envs; ++i) {
      if (out_.terminated[i] || out_.truncated[i]) args.mask[i] = any = true;
    }
    if (!any) return;
    ASSERT_TRUE(batch_->PrepareReset(args).ok());
    batch_->ResetRange(0, spec_.num_envs, &out_);
    if (twin != nullptr) {
      VectorStep twin_out;
      twin_out.Resize(spec_.num_envs);
      ASSERT_TRUE(twin->PrepareReset(args).ok());
      twin->ResetRange(0, spec_.num_envs, &twin_out);
      ASSERT_TRUE(BitEqual(out_.observations, twin_out.observations));
    }
    Record(twin);
  }

  VectorEnvSpec spec_;
  std::mt19937_64 rng_;
  std::unique_ptr<EnvBatch> batch_;
  VectorStep out_;
  std::vector<Journal> journals_;
};

struct Case {
  AutoresetMode mode;
  bool continuous;
  bool wind;
  bool render;
};

std::string Name(const Case& c) {
  const char* modes[] = {"NextStep", "SameStep", "Disabled"};
  return std::string(modes[static_cast<int>(c.mode)]) + (c.continuous ? "Continuous" : "Discrete") +
         (c.wind ? "Wind" : "") + (c.render ? "Render" : "");
}

class ReplayTest : public ::testing::TestWithParam<Case> {};

// Short episodes (a 40-step TimeLimit) so checkpoints fall mid-episode, on a final step
// waiting for its reset, and right after autoresets, over many seeds.
TEST_P(ReplayTest, RebuiltEnvsMatchBitForBitFromThenOn) {
  const Case c = GetParam();
  VectorEnvSpec spec;
  spec.num_envs = 4;
  spec.autoreset = c.mode;
  spec.options.continuous = c.continuous;
  spec.options.enable_wind = c.wind;
  spec.options.render = c.render;
  spec.options.max_episode_steps = 40;
  for (uint64_t seed = 0; seed < 4; ++seed) {
    Driver driver(spec, 1000 + seed);
    std::unique_ptr<EnvBatch> twin;
    for (int t = 0; t < 150; ++t) {
      driver.Step(twin.get());
      if (t % 23 == 7 || t == 39 || t == 40) twin = driver.Rebuild();
      if (testing::Test::HasFailure()) return;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, ReplayTest,
                         ::testing::Values(Case{AutoresetMode::kNextStep, false, false, false},
                                           Case{AutoresetMode::kSameStep, false, false, false},
                                           Case{AutoresetMode::kDisabled, false, false, false},
                                           Case{AutoresetMode::kNextStep, true, true, false},
                                           Case{AutoresetMode::kSameStep, true, true, true},
                                           Case{AutoresetMode::kDisabled, true, false, true}),
                         [](const testing::TestParamInfo<Case>& info) { return Name(info.param); });

// An episode at its time limit: rebuilt from all max_episode_steps actions it is finished
// (truncated) and waiting for its reset, so the next NEXT_STEP step only resets it.
TEST(ReplayTest, EpisodeAtItsTimeLimitWaitsForItsReset) {
  VectorEnvSpec spec;
  spec.options.max_episode_steps = 5;
  auto batch = MakeBatch(spec);
  LunarLander probe(spec.options);
  probe.Reset(42);
  const std::vector<int32_t> actions(5, 0);
  Observation reached;
  ASSERT_TRUE(batch->ReplayEnv(0, probe.episode_start(), {actions, {}}, &reached).ok());
  const std::vector<int32_t> main_engine = {2};
  ASSERT_TRUE(batch->PrepareStepDiscrete(main_engine).ok());
  VectorStep out;
  out.Resize(1);
  batch->StepRange(0, 1, &out, nullptr);
  EXPECT_TRUE(batch->episode_began(0)) << "the step after the time limit must be the reset";
  EXPECT_EQ(out.rewards[0], 0.0);
}

// A log that runs past its episode's end is not this episode's: refused, in every mode.
TEST(ReplayTest, ALogPastTheEpisodeEndIsRefused) {
  for (AutoresetMode mode :
       {AutoresetMode::kNextStep, AutoresetMode::kSameStep, AutoresetMode::kDisabled}) {
    VectorEnvSpec spec;
    spec.autoreset = mode;
    spec.options.max_episode_steps = 5;
    auto batch = MakeBatch(spec);
    LunarLander probe(spec.options);
    probe.Reset(7);
    Observation reached;
    const std::vector<int32_t> six(6, 0);
    EXPECT_EQ(batch->ReplayEnv(0, probe.episode_start(), {six, {}}, &reached).code(),
              StatusCode::kFailedPrecondition);
    const std::vector<int32_t> five(5, 0);
    const Status at_end = batch->ReplayEnv(0, probe.episode_start(), {five, {}}, &reached);
    EXPECT_EQ(at_end.ok(), mode != AutoresetMode::kSameStep) << at_end.ToString();
  }
}

// The state an episode began from is the one after seeding, and a generator rebuilt from a
// state draws exactly what the original drew from there, buffered 32-bit half included.
TEST(ReplayTest, Pcg64StateRoundTripsMidStream) {
  NumpyGenerator g(12345);
  (void)g.Integers(-9999, 9999);  // leaves a buffered 32-bit half
  NumpyGenerator copy(g.state());
  for (int k = 0; k < 100; ++k) {
    ASSERT_EQ(g.Integers(-9999, 9999), copy.Integers(-9999, 9999));
    ASSERT_EQ(std::bit_cast<uint64_t>(g.Random()), std::bit_cast<uint64_t>(copy.Random()));
  }
  LunarLander a(EnvOptions{}), b(EnvOptions{});
  const Observation first = a.Reset(99);
  EXPECT_EQ(b.ResetFrom(a.episode_start()), first);
  EXPECT_EQ(a.episode_start(), NumpyGenerator(99).state());
}

}  // namespace
}  // namespace lander
