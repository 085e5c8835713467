// Copyright 2026 The Lunar Lander Service Authors.
//
// ReplayRecorder against in-process vector envs in each autoreset mode: it follows episode
// boundaries, keeps the frames its policy names, and refuses an env whose trajectory is not
// the replay's.

#include "server/render/recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "server/sim/heuristic.h"
#include "server/sim/local_vector_env.h"

namespace lander::render {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("lander_recording_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// Frames a policy keeps for an episode of `length` steps: the reset frame, the steps that are
// multiples of the stride, the last step, and the hold.
int KeptFrames(const RecordingPolicy& p, int length) {
  int kept = 1;
  for (int s = 1; s <= length; ++s) kept += (s % p.frame_stride == 0 || s == length);
  return kept + p.hold_frames;
}

struct Played {
  std::vector<int> lengths;  // of every finished episode
};

// Plays `episodes` heuristic episodes of a 1-env LocalVectorEnv in `mode`, feeding `recorder`.
Status Play(AutoresetMode mode, bool continuous, int episodes, ReplayRecorder* recorder,
            Played* played) {
  VectorEnvSpec spec;
  spec.options.continuous = continuous;
  spec.autoreset = mode;
  std::unique_ptr<LocalVectorEnv> env;
  LANDER_RETURN_IF_ERROR(LocalVectorEnv::Create(spec, nullptr, &env));
  VectorStep step;
  ResetArgs reset;
  reset.seed = 42;
  LANDER_RETURN_IF_ERROR(env->Reset(reset, &step));
  LANDER_RETURN_IF_ERROR(recorder->OnReset(42, step.observations));
  int length = 0;
  bool next_is_reset = false;
  while (static_cast<int>(played->lengths.size()) < episodes) {
    Observation obs;
    std::copy_n(step.observations.begin(), kObservationSize, obs.begin());
    if (continuous) {
      const std::array<double, 2> a = HeuristicContinuousAction(obs);
      const std::vector<float> action = {static_cast<float>(a[0]), static_cast<float>(a[1])};
      LANDER_RETURN_IF_ERROR(env->StepContinuous(action, &step));
      LANDER_RETURN_IF_ERROR(recorder->OnStepContinuous(action, step));
    } else {
      const std::vector<int32_t> action = {HeuristicDiscreteAction(obs)};
      LANDER_RETURN_IF_ERROR(env->StepDiscrete(action, &step));
      LANDER_RETURN_IF_ERROR(recorder->OnStepDiscrete(action[0], step));
    }
    if (next_is_reset) {  // NEXT_STEP's reset step
      next_is_reset = false;
      continue;
    }
    ++length;
    if (!(step.terminated[0] || step.truncated[0])) continue;
    played->lengths.push_back(length);
    length = 0;
    if (mode == AutoresetMode::kNextStep) next_is_reset = true;
    if (mode == AutoresetMode::kDisabled) {
      ResetArgs again;  // no seed: the stream carries on
      LANDER_RETURN_IF_ERROR(env->Reset(again, &step));
      LANDER_RETURN_IF_ERROR(recorder->OnReset(std::nullopt, step.observations));
    }
  }
  return Status::Ok();
}

class RecordingModes : public ::testing::TestWithParam<AutoresetMode> {};

TEST_P(RecordingModes, KeepsThePolicysFramesOfTheFirstEpisodes) {
  RecordingPolicy policy;
  policy.episodes = 2;
  policy.frame_stride = 3;
  policy.hold_frames = 4;
  const std::string path = TempPath("modes.gif");
  std::unique_ptr<ReplayRecorder> recorder;
  ASSERT_TRUE(ReplayRecorder::Open(path, EnvOptions{}, GetParam(), policy, &recorder).ok());
  Played played;
  const Status s = Play(GetParam(), false, 3, recorder.get(), &played);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(recorder->episodes_recorded(), 2);
  EXPECT_EQ(recorder->frames(),
            KeptFrames(policy, played.lengths[0]) + KeptFrames(policy, played.lengths[1]));
  ASSERT_TRUE(recorder->Close().ok());
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Autoreset, RecordingModes,
                         ::testing::Values(AutoresetMode::kSameStep, AutoresetMode::kNextStep,
                                           AutoresetMode::kDisabled));

TEST(ReplayRecorderTest, FollowsContinuousEnvs) {
  EnvOptions options;
  options.continuous = true;
  const std::string path = TempPath("continuous.gif");
  std::unique_ptr<ReplayRecorder> recorder;
  ASSERT_TRUE(
      ReplayRecorder::Open(path, options, AutoresetMode::kSameStep, RecordingPolicy{}, &recorder)
          .ok());
  Played played;
  const Status s = Play(AutoresetMode::kSameStep, true, 1, recorder.get(), &played);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(recorder->episodes_recorded(), 1);
  ASSERT_TRUE(recorder->Close().ok());
  std::filesystem::remove(path);
}

TEST(ReplayRecorderTest, RefusesAnEnvThatIsNotTheReplay) {
  const std::string path = TempPath("mismatch.gif");
  std::unique_ptr<ReplayRecorder> recorder;
  ASSERT_TRUE(ReplayRecorder::Open(path, EnvOptions{}, AutoresetMode::kSameStep, RecordingPolicy{},
                                   &recorder)
                  .ok());
  LunarLander other(EnvOptions{});
  const Observation first = other.Reset(8);
  // Told seed 7, shown the first observation of seed 8.
  EXPECT_EQ(recorder->OnReset(7, first).code(), StatusCode::kDataLoss);

  // Right seed, but a different action than the env took: caught at the next step.
  std::unique_ptr<ReplayRecorder> second;
  ASSERT_TRUE(
      ReplayRecorder::Open(path, EnvOptions{}, AutoresetMode::kSameStep, RecordingPolicy{}, &second)
          .ok());
  ASSERT_TRUE(second->OnReset(8, first).ok());
  StepResult r;
  ASSERT_TRUE(other.StepDiscrete(2, &r).ok());
  VectorStep step;
  step.Resize(1);
  std::copy(r.observation.begin(), r.observation.end(), step.observations.begin());
  EXPECT_EQ(second->OnStepDiscrete(0, step).code(), StatusCode::kDataLoss);
  std::filesystem::remove(path);
}

TEST(ReplayRecorderTest, RejectsBadSetups) {
  std::unique_ptr<ReplayRecorder> recorder;
  RecordingPolicy none;
  none.episodes = 0;
  EXPECT_EQ(ReplayRecorder::Open(TempPath("x.gif"), EnvOptions{}, AutoresetMode::kSameStep, none,
                                 &recorder)
                .code(),
            StatusCode::kInvalidArgument);
  EnvOptions bad;
  bad.gravity = 5;
  EXPECT_EQ(ReplayRecorder::Open(TempPath("x.gif"), bad, AutoresetMode::kSameStep,
                                 RecordingPolicy{}, &recorder)
                .code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace lander::render
