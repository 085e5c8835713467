// Copyright 2026 The Lunar Lander Service Authors.
//
// PPO pieces on scripted envs: truncations bootstrap from V(final observation) and
// terminations do not, episode accounting, both presets learn a one-step bandit, and an
// algorithm restored from a checkpoint continues exactly.

#include "trainer/ppo.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/trainer/fake_env.h"
#include "trainer/article.h"
#include "trainer/nn/distributions.h"
#include "trainer/state_io.h"

namespace lander::trainer {
namespace {

using testing::ScriptedEnv;
using testing::ScriptedEnvConfig;

PpoConfig SmallConfig() {
  PpoConfig c;
  c.num_envs = 2;
  c.rollout_steps = 6;
  c.minibatches = 1;
  c.epochs = 1;
  c.hidden = {16};
  // Raw observations and rewards, so that the rollout can be checked by hand.
  c.normalize_observations = false;
  c.normalize_rewards = false;
  return c;
}

float ValueOf(FastPpo* ppo, const std::vector<float>& obs) {
  Matrix<float> x = Eigen::Map<const Matrix<float>>(obs.data(), 8, 1);
  Matrix<float> v;
  ppo->agent().Value(x, nn::Mode::kEval, nullptr, &v);
  return v(0, 0);
}

void CheckBootstrap(bool truncate) {
  const PpoConfig config = SmallConfig();
  FastPpo ppo(config, /*continuous=*/false, /*seed=*/3);
  ScriptedEnvConfig env_config{.num_envs = 2, .episode_length = 5, .truncate = truncate};
  ScriptedEnv env(env_config);
  VectorStep first;
  ASSERT_TRUE(env.Reset({}, &first).ok());
  ppo.Begin(first);
  IterationResult result;
  ASSERT_TRUE(ppo.Collect(&env, &result).ok());

  const Rollout& ro = ppo.rollout();
  EXPECT_EQ(result.env_steps, 12);
  ASSERT_EQ(result.episodes.size(), 2u);
  for (const FinishedEpisode& e : result.episodes) {
    EXPECT_EQ(e.length, 5);
    EXPECT_DOUBLE_EQ(e.episode_return, 5.0);
    EXPECT_EQ(e.iteration_steps, 10);  // both ended on the 5th step of 2 envs
  }
  for (int t = 0; t < 6; ++t) {
    for (int e = 0; e < 2; ++e) {
      const int i = t * 2 + e;
      EXPECT_EQ(ro.episode_end[i], t == 4) << t;
      // Step 5 starts a new episode: its observation is the reset one.
      const std::vector<float> expected = ScriptedEnv::ObservationAt(t == 5 ? 0 : t, e);
      EXPECT_EQ(ro.observations(0, i), expected[0]) << t;
      EXPECT_EQ(ro.observations(1, i), expected[1]) << t;
      float reward = 1.0f;
      if (t == 4 && truncate) {
        // The time limit cut the episode: bootstrap from V(s_final), s_final = obs at t = 5.
        reward +=
            static_cast<float>(config.gamma) * ValueOf(&ppo, ScriptedEnv::ObservationAt(5, e));
      }
      EXPECT_FLOAT_EQ(ro.rewards[i], reward) << "t " << t << " env " << e;
    }
  }
  // Returns are advantages plus values (GAE's definition).
  for (int i = 0; i < ro.size(); ++i) {
    EXPECT_NEAR(ro.returns[i], ro.advantages[i] + ro.values[i], 1e-5);
  }
}

TEST(FastPpoTest, TruncationBootstrapsFromTheFinalObservation) { CheckBootstrap(true); }
TEST(FastPpoTest, TerminationDoesNotBootstrap) { CheckBootstrap(false); }

TEST(FastPpoTest, RejectsEnvsWithoutSameStepAutoreset) {
  FastPpo ppo(SmallConfig(), false, 1);
  class NextStepEnv : public VectorEnv {
   public:
    NextStepEnv() { spec_.num_envs = 2; }
    const VectorEnvSpec& spec() const override { return spec_; }
    Status Reset(const ResetArgs&, VectorStep*) override { return Status::Ok(); }
    Status StepDiscrete(std::span<const int32_t>, VectorStep*) override { return Status::Ok(); }
    Status StepContinuous(std::span<const float>, VectorStep*) override { return Status::Ok(); }
    VectorEnvSpec spec_;
  } env;
  VectorStep first;
  first.Resize(2);
  ppo.Begin(first);
  IterationResult r;
  EXPECT_EQ(ppo.Iterate(&env, &r).code(), StatusCode::kFailedPrecondition);
}

TEST(FastPpoTest, ValidateRejectsMinibatchesThatDoNotDivideTheBatch) {
  PpoConfig c;
  c.num_envs = 3;
  c.rollout_steps = 5;
  c.minibatches = 4;
  EXPECT_EQ(ValidatePpoConfig(c).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(ValidatePpoConfig(PpoConfig()).ok());
  // The selection phase's rollouts must divide too (16 x 60 = 960 is not a multiple of 128).
  PpoConfig selection;
  selection.minibatches = 128;
  selection.selection_rollout_steps = 60;
  const Status s = ValidatePpoConfig(selection);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("selection rollout steps (960)"), std::string::npos) << s.ToString();
  selection.selection_rollout_steps = 256;
  EXPECT_TRUE(ValidatePpoConfig(selection).ok());
  selection.selection_rollout_steps = -1;
  EXPECT_EQ(ValidatePpoConfig(selection).code(), StatusCode::kInvalidArgument);
}

// A checkpoint is anyone's file: its learning-rate cycles are checked as the flag's are.
TEST(FastPpoTest, ValidateRejectsSelectionLrCyclesOutsideTheirRange) {
  for (const int cycles : {0, -1, 17}) {
    PpoConfig c;
    c.selection_lr_cycles = cycles;
    const Status s = ValidatePpoConfig(c);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << cycles;
    EXPECT_NE(s.message().find("cycles must be in 1..16"), std::string::npos) << s.ToString();
  }
  PpoConfig c;
  c.selection_lr_cycles = 16;
  EXPECT_TRUE(ValidatePpoConfig(c).ok());
}

// Action 2 pays 1, the others 0: the policy must come to prefer it.
double ProbabilityOfBestAction(Algorithm* algorithm) {
  const std::vector<float> o = ScriptedEnv::ObservationAt(3, 0);
  const Matrix<float> obs = Eigen::Map<const Matrix<float>>(o.data(), 8, 1);
  nn::Tape<float> tape;
  const Matrix<float>& logits =
      algorithm->agent().actor().Forward(obs, nn::Mode::kEval, nullptr, &tape);
  const Eigen::ArrayXf p = (logits.col(0).array() - logits.col(0).maxCoeff()).exp();
  return p(2) / p.sum();
}

TEST(FastPpoTest, LearnsADiscreteBandit) {
  PpoConfig c;
  c.num_envs = 4;
  c.rollout_steps = 32;
  c.minibatches = 2;
  c.epochs = 4;
  c.learning_rate = 3e-3;
  c.anneal_learning_rate = false;
  c.hidden = {32};
  FastPpo ppo(c, false, 7);
  ScriptedEnv env(
      {.num_envs = 4, .episode_length = 8, .reward = [](double a) { return a == 2 ? 1.0 : 0.0; }});
  VectorStep first;
  ASSERT_TRUE(env.Reset({}, &first).ok());
  ppo.Begin(first);
  EXPECT_NEAR(ProbabilityOfBestAction(&ppo), 0.25, 0.05);  // near-uniform at the start
  for (int i = 0; i < 25; ++i) {
    IterationResult r;
    ASSERT_TRUE(ppo.Iterate(&env, &r).ok());
  }
  EXPECT_GT(ProbabilityOfBestAction(&ppo), 0.9);
}

TEST(FastPpoTest, LearnsAContinuousBandit) {
  PpoConfig c;
  c.num_envs = 4;
  c.rollout_steps = 32;
  c.minibatches = 2;
  c.epochs = 4;
  c.learning_rate = 3e-3;
  c.anneal_learning_rate = false;
  c.entropy_coef = 0;
  c.hidden = {32};
  FastPpo ppo(c, /*continuous=*/true, 7);
  ScriptedEnv env({.num_envs = 4, .episode_length = 8, .continuous = true, .reward = [](double a) {
                     return -(a - 0.5) * (a - 0.5);
                   }});
  VectorStep first;
  ASSERT_TRUE(env.Reset({}, &first).ok());
  ppo.Begin(first);
  for (int i = 0; i < 100; ++i) {
    IterationResult r;
    ASSERT_TRUE(ppo.Iterate(&env, &r).ok());
  }
  const std::vector<float> o = ScriptedEnv::ObservationAt(2, 1);
  const Matrix<float> obs = Eigen::Map<const Matrix<float>>(o.data(), 8, 1);
  ActionBatch act;
  ppo.agent().Act(obs, nn::Mode::kEval, {.deterministic = true}, false, nullptr, &act);
  EXPECT_NEAR(act.continuous(0, 0), 0.5, 0.15);
  EXPECT_LT(ppo.agent().log_std().value(0, 0), 0.0);  // it grew more certain
}

// What is sent is clamp(u) or tanh(u) of the stored sample u, and the log-probabilities
// stored while acting are the ones the update recomputes (so the first ratio is exactly 1).
TEST(FastPpoTest, ContinuousActionsAndLogProbsFollowTheSquash) {
  for (const std::string squash : {"clip", "tanh"}) {
    PpoConfig c = SmallConfig();
    c.squash = squash;
    c.initial_log_std = 0.5;  // wide, so that some samples fall outside [-1, 1]
    FastPpo ppo(c, /*continuous=*/true, 5);
    ScriptedEnv env({.num_envs = 2, .episode_length = 4, .continuous = true});
    VectorStep first;
    ASSERT_TRUE(env.Reset({}, &first).ok());
    ppo.Begin(first);
    IterationResult result;
    ASSERT_TRUE(ppo.Collect(&env, &result).ok());
    const Rollout& ro = ppo.rollout();
    nn::Tape<float> tape;
    const Matrix<float> mean =
        ppo.agent().actor().Forward(ro.observations, nn::Mode::kEval, nullptr, &tape);
    Matrix<float> gaussian, log_prob;
    nn::GaussianLogProb(mean, ppo.agent().log_std().value, ro.continuous, &gaussian);
    ppo.agent().ContinuousLogProb(mean, ro.continuous, &log_prob);
    int outside = 0;
    for (int i = 0; i < ro.size(); ++i) {
      EXPECT_NEAR(log_prob(0, i), ro.log_probs[i], 1e-5) << squash << " sample " << i;
      double log_det = 0;
      for (int d = 0; d < 2; ++d) {
        const float u = ro.continuous(d, i);
        outside += std::abs(u) > 1;
        log_det += std::log(1 - std::tanh(double{u}) * std::tanh(double{u}));
      }
      EXPECT_NEAR(log_prob(0, i), gaussian(0, i) - (squash == "tanh" ? log_det : 0.0), 1e-4);
    }
    EXPECT_GT(outside, 0);
    // The last step's actions, as the env received them.
    const int last = (c.rollout_steps - 1) * c.num_envs;
    for (int e = 0; e < c.num_envs; ++e) {
      for (int d = 0; d < 2; ++d) {
        const float u = ro.continuous(d, last + e);
        const float sent = env.last_continuous_actions()[e * 2 + d];
        EXPECT_FLOAT_EQ(sent, squash == "tanh" ? std::tanh(u) : std::clamp(u, -1.0f, 1.0f));
      }
    }
    const UpdateStats stats = ppo.Update();
    EXPECT_EQ(stats.clip_fraction, 0.0);  // one minibatch, one epoch: ratio 1 before the step
  }
}

// An agent whose logits differ a lot between actions, and one observation repeated n times.
ActorCritic SharpAgent(bool continuous, int n, Matrix<float>* obs) {
  PpoConfig c = SmallConfig();
  ActorCritic agent(FastPolicySpec(c, continuous));
  nn::Rng init(3);
  agent.Initialize(InitScheme::kXavierNormal, &init);  // output weights of order 1, not 0.01
  *obs = Matrix<float>::Constant(8, n, 0.7f);
  return agent;
}

// Below 1 a temperature sharpens what is sampled: softmax(logits / t), with log_prob that
// distribution's; at 1 it is exactly the network's own (training's) distribution.
TEST(ActorCriticTest, DiscreteSamplesFollowTheTemperedSoftmax) {
  constexpr int kN = 20000;
  Matrix<float> obs;
  ActorCritic agent = SharpAgent(/*continuous=*/false, kN, &obs);
  nn::Tape<float> tape;
  const Matrix<float> logits =
      agent.actor().Forward(obs.leftCols(1), nn::Mode::kEval, nullptr, &tape);
  const double t = 0.5;
  std::vector<double> own(4), tempered(4);
  for (int a = 0; a < 4; ++a) {
    own[a] = std::exp(static_cast<double>(logits(a, 0)));
    tempered[a] = std::exp(static_cast<double>(logits(a, 0)) / t);
  }
  for (std::vector<double>* p : {&own, &tempered}) {
    const double sum = p->at(0) + p->at(1) + p->at(2) + p->at(3);
    for (double& x : *p) x /= sum;
  }
  // Else tempering would hardly change anything and the check below would mean little.
  ASSERT_GT(std::abs(own[0] - tempered[0]) + std::abs(own[1] - tempered[1]), 0.1);

  ActionBatch plain, at_one, sharp;
  nn::Rng r1(7), r2(7), r3(7);
  agent.Act(obs, nn::Mode::kEval, ActionChoice{}, false, &r1, &plain);
  agent.Act(obs, nn::Mode::kEval, {.temperature = 1}, false, &r2, &at_one);
  agent.Act(obs, nn::Mode::kEval, {.temperature = t}, false, &r3, &sharp);
  EXPECT_EQ(at_one.discrete, plain.discrete);
  EXPECT_EQ(at_one.log_prob, plain.log_prob);
  std::vector<int> count(4);
  for (int j = 0; j < kN; ++j) {
    const int a = sharp.discrete[j];
    ++count[a];
    EXPECT_NEAR(sharp.log_prob(0, j), std::log(tempered[a]), 1e-4);
  }
  for (int a = 0; a < 4; ++a) {  // 3.5 standard errors at most
    EXPECT_NEAR(count[a] / static_cast<double>(kN), tempered[a], 0.0125) << "action " << a;
  }
  // The mode is the mode at any temperature.
  ActionBatch mode, mode_tempered;
  agent.Act(obs, nn::Mode::kEval, {.deterministic = true}, false, nullptr, &mode);
  agent.Act(obs, nn::Mode::kEval, {.deterministic = true, .temperature = t}, false, nullptr,
            &mode_tempered);
  EXPECT_EQ(mode.discrete, mode_tempered.discrete);
}

// Continuous: the Gaussian's std times t, so each sample's distance from the mean scales by t
// for the same draw; the mean itself does not move.
TEST(ActorCriticTest, ContinuousSamplesKeepTheirMeanAndScaleTheirSpread) {
  constexpr int kN = 50;
  Matrix<float> obs;
  ActorCritic agent = SharpAgent(/*continuous=*/true, kN, &obs);
  ActionBatch mean, own, sharp;
  agent.Act(obs, nn::Mode::kEval, {.deterministic = true, .temperature = 0.5}, false, nullptr,
            &mean);
  nn::Rng r1(11), r2(11);
  agent.Act(obs, nn::Mode::kEval, ActionChoice{}, false, &r1, &own);
  agent.Act(obs, nn::Mode::kEval, {.temperature = 0.5}, false, &r2, &sharp);
  const Matrix<float> own_offset = own.continuous - mean.continuous;
  const Matrix<float> sharp_offset = sharp.continuous - mean.continuous;
  ASSERT_GT(own_offset.cwiseAbs().maxCoeff(), 0.1);
  for (Eigen::Index i = 0; i < own_offset.size(); ++i) {
    EXPECT_NEAR(sharp_offset(i), 0.5f * own_offset(i), 1e-5);
  }
  // log_prob is that of the tempered Gaussian: log N(u | mean, (0.5 std)^2).
  Matrix<float> log_std = agent.log_std().value.array() + std::log(0.5f);
  Matrix<float> want;
  nn::GaussianLogProb(mean.continuous, log_std, sharp.continuous, &want);
  for (int j = 0; j < kN; ++j) EXPECT_NEAR(sharp.log_prob(0, j), want(0, j), 1e-4);
}

TEST(ArticlePpoTest, LearnsADiscreteBanditOneEpisodePerUpdate) {
  ArticlePpo article(ArticleConfig(), 5);
  ScriptedEnv env(
      {.num_envs = 1, .episode_length = 20, .reward = [](double a) { return a == 2 ? 1.0 : 0.0; }});
  VectorStep first;
  ASSERT_TRUE(env.Reset({}, &first).ok());
  article.Begin(first);
  for (int i = 0; i < 60; ++i) {
    IterationResult r;
    ASSERT_TRUE(article.Iterate(&env, &r).ok());
    ASSERT_EQ(r.episodes.size(), 1u);  // one update per finished episode
    ASSERT_EQ(r.episodes[0].length, 20);
    ASSERT_TRUE(r.updated);
  }
  EXPECT_GT(ProbabilityOfBestAction(&article), 0.6);
}

TEST(FastPpoTest, RestoredAlgorithmContinuesExactly) {
  PpoConfig c = SmallConfig();
  FastPpo a(c, false, 11);
  ScriptedEnv env_a({.num_envs = 2});
  VectorStep first;
  ASSERT_TRUE(env_a.Reset({}, &first).ok());
  a.Begin(first);
  for (int i = 0; i < 3; ++i) {
    IterationResult r;
    ASSERT_TRUE(a.Iterate(&env_a, &r).ok());
  }
  Checkpoint checkpoint;
  a.Save(&checkpoint);
  FastPpo b(c, false, /*seed=*/999);
  ASSERT_TRUE(b.Restore(checkpoint).ok());
  // Same weights, same RNG: the same next iteration from the same env state.
  ScriptedEnv env_b({.num_envs = 2});
  ScriptedEnv env_c({.num_envs = 2});
  ASSERT_TRUE(env_b.Reset({}, &first).ok());
  ASSERT_TRUE(env_c.Reset({}, &first).ok());
  a.Begin(first);
  b.Begin(first);
  IterationResult ra, rb;
  ASSERT_TRUE(a.Iterate(&env_b, &ra).ok());
  ASSERT_TRUE(b.Iterate(&env_c, &rb).ok());
  EXPECT_EQ(a.rollout().discrete, b.rollout().discrete);
  EXPECT_EQ(ra.update.policy_loss, rb.update.policy_loss);
  EXPECT_EQ(ra.update.value_loss, rb.update.value_loss);
  auto pa = a.agent().named_parameters(), pb = b.agent().named_parameters();
  for (size_t i = 0; i < pa.size(); ++i) EXPECT_EQ(pa[i].second->value, pb[i].second->value);
}

TEST(PolicySpecTest, JsonRoundTripKeepsEveryField) {
  PolicySpec spec;
  spec.action_kind = ActionKind::kContinuous;
  spec.observation_size = 8;
  spec.action_size = 2;
  spec.actor = MlpSpec(8, {16}, 2, nn::LayerKind::kPrelu, 0.2);
  spec.critic = MlpSpec(8, {12, 6}, 1, nn::LayerKind::kRelu);
  spec.actor[2].prelu_init = 0.1;
  spec.initial_log_std = -0.7;
  spec.squash = ActionSquash::kTanh;
  spec.normalize_observations = true;
  nlohmann::json j = spec;
  const PolicySpec back = j.get<PolicySpec>();
  EXPECT_EQ(back.action_kind, spec.action_kind);
  EXPECT_EQ(back.action_size, 2);
  EXPECT_EQ(back.initial_log_std, -0.7);
  EXPECT_EQ(back.squash, ActionSquash::kTanh);
  j.erase("squash");  // a checkpoint from before the option: it clipped
  EXPECT_EQ(j.get<PolicySpec>().squash, ActionSquash::kClip);
  EXPECT_TRUE(back.normalize_observations);
  ASSERT_EQ(back.actor.size(), spec.actor.size());
  EXPECT_EQ(back.actor[1].kind, nn::LayerKind::kDropout);
  EXPECT_EQ(back.actor[1].probability, 0.2);
  EXPECT_EQ(back.actor[2].prelu_init, 0.1);
  ASSERT_EQ(back.critic.size(), spec.critic.size());
  EXPECT_EQ(back.critic[2].out, 6);
  EXPECT_EQ(back.critic[1].kind, nn::LayerKind::kRelu);
}

// The settings a checkpoint stores (and --resume trains on) keep the continuous fields; a
// checkpoint from before --squash existed clipped.
TEST(PpoConfigTest, JsonRoundTripKeepsTheContinuousSettings) {
  PpoConfig c = FastPpoDefaults(/*continuous=*/true);
  c.squash = "tanh";
  nlohmann::json j = c;
  const PpoConfig back = j.get<PpoConfig>();
  EXPECT_EQ(back.squash, "tanh");
  EXPECT_EQ(back.initial_log_std, c.initial_log_std);
  EXPECT_EQ(back.entropy_coef, c.entropy_coef);
  j.erase("squash");
  EXPECT_EQ(j.get<PpoConfig>().squash, "clip");
  // Before the eval temperature existed, eval sampled the network's own distribution.
  EXPECT_EQ(back.eval_temperature, kEvalTemperature);
  j.erase("eval_temperature");
  EXPECT_EQ(j.get<PpoConfig>().eval_temperature, 1);
  // Before the learning rate annealed over the selection phase, it annealed over the budget;
  // both landers' defaults now anneal over the phase.
  nlohmann::json discrete = FastPpoDefaults(/*continuous=*/false);
  EXPECT_TRUE(discrete.get<PpoConfig>().anneal_over_selection);
  discrete.erase("anneal_over_selection");
  EXPECT_FALSE(discrete.get<PpoConfig>().anneal_over_selection);
  // Before the learning rate could restart within the phase, it fell once over it.
  nlohmann::json cycling = c;
  cycling["selection_lr_cycles"] = 2;
  EXPECT_EQ(cycling.get<PpoConfig>().selection_lr_cycles, 2);
  cycling.erase("selection_lr_cycles");
  EXPECT_EQ(cycling.get<PpoConfig>().selection_lr_cycles, 1);
  nlohmann::json continuous_defaults = FastPpoDefaults(/*continuous=*/true);
  EXPECT_EQ(continuous_defaults.get<PpoConfig>().selection_lr_cycles, 2);
  continuous_defaults.erase("selection_lr_cycles");
  EXPECT_EQ(continuous_defaults.get<PpoConfig>().selection_lr_cycles, 1);
  continuous_defaults.erase("anneal_over_selection");
  EXPECT_FALSE(continuous_defaults.get<PpoConfig>().anneal_over_selection);
  EXPECT_EQ(FastPolicySpec(back, true).squash, ActionSquash::kTanh);
}

TEST(FastPpoTest, NormalisersTravelWithTheCheckpoint) {
  PpoConfig c = SmallConfig();
  c.normalize_observations = true;
  c.normalize_rewards = true;
  FastPpo a(c, false, 4);
  ScriptedEnv env({.num_envs = 2});
  VectorStep first;
  ASSERT_TRUE(env.Reset({}, &first).ok());
  a.Begin(first);
  IterationResult r;
  ASSERT_TRUE(a.Iterate(&env, &r).ok());
  // The filter has seen the scripted observations: feature 0 is t / 10 for t in 0..4.
  const ObservationFilter& fa = a.agent().observation_filter();
  EXPECT_NEAR(fa.mean()(0), 0.2, 0.05);
  EXPECT_NEAR(fa.mean()(1), 0.5, 1e-3);  // envs 0 and 1
  // The stored rollout holds what the networks saw: normalised observations.
  EXPECT_LT(std::abs(a.rollout().observations.row(1).mean()), 0.05);

  Checkpoint checkpoint;
  a.Save(&checkpoint);
  const PolicySpec spec = checkpoint.header["policy"].get<PolicySpec>();
  ASSERT_TRUE(spec.normalize_observations);
  ActorCritic restored(spec);
  ASSERT_TRUE(RestoreAgent(checkpoint, &restored).ok());
  EXPECT_TRUE(restored.observation_filter().mean().isApprox(fa.mean(), 1e-6));
  EXPECT_TRUE(restored.observation_filter().variance().isApprox(fa.variance(), 1e-6));
  const std::vector<float> o = ScriptedEnv::ObservationAt(3, 1);
  const Matrix<float> raw = Eigen::Map<const Matrix<float>>(o.data(), 8, 1);
  Matrix<float> seen_a, seen_b;
  a.agent().PrepareObservations(raw, &seen_a);
  restored.PrepareObservations(raw, &seen_b);
  EXPECT_TRUE(seen_a.isApprox(seen_b, 1e-5));
  EXPECT_GT((seen_a - raw).norm(), 0.1);  // it does normalise
}

TEST(FastPpoTest, RestoreRejectsAMismatchedNetwork) {
  PpoConfig small = SmallConfig();
  FastPpo a(small, false, 1);
  Checkpoint checkpoint;
  a.Save(&checkpoint);
  PpoConfig wide = small;
  wide.hidden = {32};
  FastPpo b(wide, false, 1);
  const Status s = b.Restore(checkpoint);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("actor/0/weight"), std::string::npos) << s.ToString();
}

}  // namespace
}  // namespace lander::trainer
