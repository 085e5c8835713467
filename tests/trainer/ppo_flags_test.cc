// Copyright 2026 The Lunar Lander Service Authors.
//
// The fast preset's flags: the variant (--continuous) picks the defaults, and every flag given
// overrides them, whichever variant.

#include "trainer/ppo_flags.h"

#include <gtest/gtest.h>

namespace lander::trainer {
namespace {

// Parses `command_line` as lander-train's train command would, into *out.
Status Parse(const std::string& command_line, PpoConfig* out) {
  CLI::App app;
  bool continuous = false;
  app.add_flag("--continuous", continuous);
  FastPpoFlags flags;
  flags.Add(&app);
  app.parse(command_line, /*program_name_included=*/false);
  return flags.Resolve(continuous, out);
}

TEST(FastPpoFlagsTest, TheVariantPicksTheDefaults) {
  PpoConfig discrete, continuous;
  ASSERT_TRUE(Parse("", &discrete).ok());
  ASSERT_TRUE(Parse("--continuous", &continuous).ok());
  EXPECT_EQ(nlohmann::json(discrete), nlohmann::json(FastPpoDefaults(false)));
  EXPECT_EQ(nlohmann::json(continuous), nlohmann::json(FastPpoDefaults(true)));
  // The defaults do differ (else this test checks nothing).
  EXPECT_NE(nlohmann::json(discrete), nlohmann::json(continuous));
}

TEST(FastPpoFlagsTest, EveryFlagGivenOverridesEitherVariant) {
  const std::string flags =
      "--envs 8 --lr 1e-3 --no-anneal-lr --rollout-steps 32 --selection-rollout-steps 48 "
      "--epochs 3 --minibatches 4 "
      "--gamma 0.99 --gae-lambda 0.9 --clip 0.3 --ent-coef 0.02 --selection-ent-coef 0.001 "
      "--vf-coef 0.7 "
      "--max-grad-norm 0.9 --adam-eps 1e-7 --no-adv-norm --no-reward-norm --no-obs-norm "
      "--hidden 32,16 --activation tanh --init-log-std -0.3 --squash tanh --eval-temperature 0.8 "
      "--no-anneal-over-selection --selection-lr-cycles 3";
  for (const std::string variant : {"", "--continuous "}) {
    PpoConfig c;
    ASSERT_TRUE(Parse(variant + flags, &c).ok());
    EXPECT_EQ(c.num_envs, 8);
    EXPECT_EQ(c.learning_rate, 1e-3);
    EXPECT_FALSE(c.anneal_learning_rate);
    EXPECT_EQ(c.rollout_steps, 32);
    EXPECT_EQ(c.selection_rollout_steps, 48);
    EXPECT_EQ(c.epochs, 3);
    EXPECT_EQ(c.minibatches, 4);
    EXPECT_EQ(c.gamma, 0.99);
    EXPECT_EQ(c.gae_lambda, 0.9);
    EXPECT_EQ(c.selection_entropy_coef, 0.001);
    EXPECT_EQ(c.clip, 0.3);
    EXPECT_EQ(c.entropy_coef, 0.02);
    EXPECT_EQ(c.value_coef, 0.7);
    EXPECT_EQ(c.max_grad_norm, 0.9);
    EXPECT_EQ(c.adam_eps, 1e-7);
    EXPECT_FALSE(c.normalize_advantages);
    EXPECT_FALSE(c.normalize_rewards);
    EXPECT_FALSE(c.normalize_observations);
    EXPECT_EQ(c.hidden, (std::vector<int>{32, 16}));
    EXPECT_EQ(c.activation, "tanh");
    EXPECT_EQ(c.initial_log_std, -0.3);
    EXPECT_EQ(c.squash, "tanh");
    EXPECT_EQ(c.eval_temperature, 0.8);
    EXPECT_FALSE(c.anneal_over_selection);
    EXPECT_EQ(c.selection_lr_cycles, 3);
  }
}

TEST(FastPpoFlagsTest, OneFlagChangesOneFieldOfTheContinuousDefaults) {
  PpoConfig c;
  ASSERT_TRUE(Parse("--continuous --ent-coef 0.004", &c).ok());
  PpoConfig expected = FastPpoDefaults(true);
  expected.entropy_coef = 0.004;
  EXPECT_EQ(nlohmann::json(c), nlohmann::json(expected));
  // A flag set to the other variant's default is still a flag given.
  ASSERT_TRUE(Parse("--continuous --init-log-std 0", &c).ok());
  EXPECT_EQ(c.initial_log_std, 0.0);
}

TEST(FastPpoFlagsTest, WidthListIsWhatHiddenTakes) {
  EXPECT_EQ(WidthList({64, 32}), "64,32");
  EXPECT_EQ(WidthList({7}), "7");
  PpoConfig c;
  ASSERT_TRUE(Parse("--hidden " + WidthList({48, 24, 12}), &c).ok());
  EXPECT_EQ(c.hidden, (std::vector<int>{48, 24, 12}));
}

TEST(FastPpoFlagsTest, ABadWidthListIsAnError) {
  PpoConfig c;
  // Refused while parsing, by the flag's own check (server/sim/cli_checks.h).
  EXPECT_THROW((void)Parse("--hidden 64,x", &c), CLI::ValidationError);
  EXPECT_THROW((void)Parse("--hidden 64x", &c), CLI::ValidationError);
  EXPECT_THROW((void)Parse("--hidden 0", &c), CLI::ValidationError);
  EXPECT_THROW((void)Parse("--squash sigmoid", &c), CLI::ValidationError);
}

}  // namespace
}  // namespace lander::trainer
