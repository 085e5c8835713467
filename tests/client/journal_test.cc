// Copyright 2026 The Lunar Lander Service Authors.
//
// VectorJournal against hand-made replies: what a rebuild is sent (EnvResume) after resets,
// steps, autoresets in both modes, masked resets, and an episode longer than its limit.

#include "client/journal.h"

#include <gtest/gtest.h>

#include <vector>

namespace lander {
namespace {

VectorEnvSpec Spec(int num_envs, int max_steps, bool continuous = false) {
  VectorEnvSpec spec;
  spec.num_envs = num_envs;
  spec.options.max_episode_steps = max_steps;
  spec.options.continuous = continuous;
  return spec;
}

void AddStart(int env, const std::string& state,
              google::protobuf::RepeatedPtrField<v1::EpisodeStart>* starts) {
  v1::EpisodeStart* start = starts->Add();
  start->set_env_index(env);
  start->set_state(state);
}

// Observations whose first float is `tag` + env index, the rest zero.
template <typename Reply>
void FillObservations(int num_envs, float tag, Reply* reply) {
  reply->clear_observations();
  for (int i = 0; i < num_envs; ++i) {
    for (int k = 0; k < kObservationSize; ++k) reply->add_observations(k == 0 ? tag + i : 0.0f);
  }
}

v1::ResetResponse ResetAll(int num_envs, const std::string& prefix) {
  v1::ResetResponse reply;
  FillObservations(num_envs, 100.0f, &reply);
  for (int i = 0; i < num_envs; ++i)
    AddStart(i, prefix + std::to_string(i), reply.mutable_episode_starts());
  return reply;
}

v1::StepRequest Discrete(std::vector<int32_t> actions) {
  v1::StepRequest request;
  request.mutable_discrete_actions()->Assign(actions.begin(), actions.end());
  return request;
}

v1::StepResponse StepReply(int num_envs, float tag) {
  v1::StepResponse reply;
  FillObservations(num_envs, tag, &reply);
  return reply;
}

std::vector<int32_t> Actions(const v1::EnvResume& env) {
  return {env.discrete_actions().begin(), env.discrete_actions().end()};
}

TEST(VectorJournalTest, UntouchedVectorIsNotResumable) {
  VectorJournal journal(Spec(2, 10));
  EXPECT_FALSE(journal.touched());
  EXPECT_FALSE(journal.CanResume());
  EXPECT_NE(journal.WhyNotResumable().find("no episode start"), std::string::npos);
}

TEST(VectorJournalTest, ResetThenStepsGiveStartActionsAndLastObservation) {
  VectorJournal journal(Spec(2, 10));
  ASSERT_TRUE(journal.RecordReset(ResetAll(2, "s")).ok());
  ASSERT_TRUE(journal.RecordStep(Discrete({1, 2}), StepReply(2, 10.0f)).ok());
  ASSERT_TRUE(journal.RecordStep(Discrete({3, 0}), StepReply(2, 20.0f)).ok());
  ASSERT_TRUE(journal.CanResume());
  EXPECT_EQ(journal.replay_steps(), 4);
  v1::MakeRequest make;
  journal.FillResume(&make);
  ASSERT_EQ(make.resume_size(), 2);
  EXPECT_EQ(make.resume(0).episode_start(), "s0");
  EXPECT_EQ(make.resume(1).episode_start(), "s1");
  EXPECT_EQ(Actions(make.resume(0)), (std::vector<int32_t>{1, 3}));
  EXPECT_EQ(Actions(make.resume(1)), (std::vector<int32_t>{2, 0}));
  ASSERT_EQ(make.resume(1).expected_observation_size(), kObservationSize);
  EXPECT_EQ(make.resume(1).expected_observation(0), 21.0f);
}

TEST(VectorJournalTest, StepThatBeginsAnEpisodeDropsItsActionAndTheOldEpisode) {
  VectorJournal journal(Spec(2, 10));
  ASSERT_TRUE(journal.RecordReset(ResetAll(2, "s")).ok());
  ASSERT_TRUE(journal.RecordStep(Discrete({1, 1}), StepReply(2, 10.0f)).ok());
  v1::StepResponse autoreset = StepReply(2, 30.0f);
  AddStart(1, "t1", autoreset.mutable_episode_starts());
  ASSERT_TRUE(journal.RecordStep(Discrete({2, 3}), autoreset).ok());
  ASSERT_TRUE(journal.RecordStep(Discrete({0, 2}), StepReply(2, 40.0f)).ok());
  v1::MakeRequest make;
  journal.FillResume(&make);
  EXPECT_EQ(make.resume(0).episode_start(), "s0");
  EXPECT_EQ(Actions(make.resume(0)), (std::vector<int32_t>{1, 2, 0}));
  EXPECT_EQ(make.resume(1).episode_start(), "t1");
  EXPECT_EQ(Actions(make.resume(1)), (std::vector<int32_t>{2}));
  EXPECT_EQ(journal.replay_steps(), 4);
}

TEST(VectorJournalTest, MaskedResetRestartsOnlyTheEnvsItReset) {
  VectorJournal journal(Spec(2, 10));
  ASSERT_TRUE(journal.RecordReset(ResetAll(2, "s")).ok());
  ASSERT_TRUE(journal.RecordStep(Discrete({1, 2}), StepReply(2, 10.0f)).ok());
  v1::ResetResponse masked;
  FillObservations(2, 50.0f, &masked);
  AddStart(0, "r0", masked.mutable_episode_starts());
  ASSERT_TRUE(journal.RecordReset(masked).ok());
  v1::MakeRequest make;
  journal.FillResume(&make);
  EXPECT_EQ(make.resume(0).episode_start(), "r0");
  EXPECT_TRUE(make.resume(0).discrete_actions().empty());
  EXPECT_EQ(make.resume(1).episode_start(), "s1");
  EXPECT_EQ(Actions(make.resume(1)), (std::vector<int32_t>{2}));
}

TEST(VectorJournalTest, ContinuousActionsKeepBothValuesPerStep) {
  VectorJournal journal(Spec(1, 10, /*continuous=*/true));
  ASSERT_TRUE(journal.RecordReset(ResetAll(1, "s")).ok());
  v1::StepRequest request;
  request.add_continuous_actions(0.5f);
  request.add_continuous_actions(-0.25f);
  ASSERT_TRUE(journal.RecordStep(request, StepReply(1, 10.0f)).ok());
  v1::MakeRequest make;
  journal.FillResume(&make);
  ASSERT_EQ(make.resume(0).continuous_actions_size(), 2);
  EXPECT_EQ(make.resume(0).continuous_actions(0), 0.5f);
  EXPECT_EQ(make.resume(0).continuous_actions(1), -0.25f);
  EXPECT_TRUE(make.resume(0).discrete_actions().empty());
}

TEST(VectorJournalTest, MoreStepsThanTheEpisodeLimitIsNotResumableUntilANewEpisode) {
  VectorJournal journal(Spec(1, 2));
  ASSERT_TRUE(journal.RecordReset(ResetAll(1, "s")).ok());
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(journal.RecordStep(Discrete({1}), StepReply(1, 10.0f)).ok());
  }
  EXPECT_TRUE(journal.CanResume());
  ASSERT_TRUE(journal.RecordStep(Discrete({1}), StepReply(1, 10.0f)).ok());
  EXPECT_FALSE(journal.CanResume());
  EXPECT_NE(journal.WhyNotResumable().find("episode limit of 2"), std::string::npos);
  ASSERT_TRUE(journal.RecordReset(ResetAll(1, "n")).ok());
  EXPECT_TRUE(journal.CanResume());
}

TEST(VectorJournalTest, EpisodeStartOfAnUnknownEnvIsInternal) {
  VectorJournal journal(Spec(2, 10));
  v1::ResetResponse reply = ResetAll(2, "s");
  AddStart(2, "x", reply.mutable_episode_starts());
  EXPECT_EQ(journal.RecordReset(reply).code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace lander
