// Copyright 2026 The Lunar Lander Service Authors.
//
// Wire <-> simulator conversions.

#include "server/proto_convert.h"

#include <gtest/gtest.h>

namespace lander::server {
namespace {

TEST(ProtoConvertTest, UnsetOptionsTakeGymnasiumDefaults) {
  v1::MakeRequest request;
  request.set_num_envs(3);
  VectorEnvSpec spec;
  ASSERT_TRUE(ToVectorEnvSpec(request, &spec).ok());
  EXPECT_EQ(spec.num_envs, 3);
  EXPECT_FALSE(spec.options.continuous);
  EXPECT_EQ(spec.options.gravity, -10.0);
  EXPECT_EQ(spec.options.wind_power, 15.0);
  EXPECT_EQ(spec.options.turbulence_power, 1.5);
  EXPECT_EQ(spec.options.max_episode_steps, 1000);
  EXPECT_EQ(spec.autoreset, AutoresetMode::kNextStep);
  EXPECT_FALSE(spec.seed.has_value());
}

TEST(ProtoConvertTest, SetOptionsAreCarriedOver) {
  v1::MakeRequest request;
  request.set_num_envs(1);
  request.set_seed(0);  // an explicit zero seed is a seed
  request.set_autoreset_mode(v1::AUTORESET_MODE_DISABLED);
  auto* o = request.mutable_options();
  o->set_continuous(true);
  o->set_gravity(-3.5);
  o->set_enable_wind(true);
  o->set_wind_power(0.0);
  o->set_turbulence_power(0.25);
  o->set_max_episode_steps(7);
  o->set_render(true);
  VectorEnvSpec spec;
  ASSERT_TRUE(ToVectorEnvSpec(request, &spec).ok());
  EXPECT_TRUE(spec.options.continuous);
  EXPECT_EQ(spec.options.gravity, -3.5);
  EXPECT_TRUE(spec.options.enable_wind);
  EXPECT_EQ(spec.options.wind_power, 0.0);
  EXPECT_EQ(spec.options.turbulence_power, 0.25);
  EXPECT_EQ(spec.options.max_episode_steps, 7);
  EXPECT_TRUE(spec.options.render);
  EXPECT_EQ(spec.autoreset, AutoresetMode::kDisabled);
  ASSERT_TRUE(spec.seed.has_value());
  EXPECT_EQ(*spec.seed, 0u);
}

TEST(ProtoConvertTest, ResetArgsRefuseSeedAndSeeds) {
  v1::ResetRequest request;
  request.set_seed(1);
  request.add_seeds(2);
  ResetArgs args;
  EXPECT_EQ(ToResetArgs(request, &args).code(), StatusCode::kInvalidArgument);
  request.clear_seed();
  request.add_mask(true);
  request.add_mask(false);
  ASSERT_TRUE(ToResetArgs(request, &args).ok());
  EXPECT_FALSE(args.seed.has_value());
  EXPECT_EQ(args.seeds, std::vector<uint64_t>{2});
  EXPECT_EQ(args.mask, (std::vector<uint8_t>{1, 0}));
}

TEST(ProtoConvertTest, SameStepSendsFinalObservationsOfFinishedEnvsOnly) {
  VectorStep step;
  step.Resize(3);
  for (size_t k = 0; k < step.final_observations.size(); ++k) step.final_observations[k] = k;
  step.has_final = {0, 1, 0};
  step.terminated = {0, 1, 0};
  v1::StepResponse response;
  ToStepResponse(step, AutoresetMode::kSameStep, &response);
  ASSERT_EQ(response.has_final_observation_size(), 3);
  EXPECT_TRUE(response.has_final_observation(1));
  ASSERT_EQ(response.final_observations_size(), kObservationSize);
  EXPECT_EQ(response.final_observations(0), kObservationSize);  // row 1
  // Reused for a NEXT_STEP-style reply, the SAME_STEP fields are cleared.
  ToStepResponse(step, AutoresetMode::kNextStep, &response);
  EXPECT_EQ(response.has_final_observation_size(), 0);
  EXPECT_EQ(response.final_observations_size(), 0);
  EXPECT_EQ(response.observations_size(), 3 * kObservationSize);
  EXPECT_EQ(response.terminated_size(), 3);
}

}  // namespace
}  // namespace lander::server
