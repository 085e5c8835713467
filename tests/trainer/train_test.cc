// Copyright 2026 The Lunar Lander Service Authors.
//
// The training loop on in-process envs with tiny budgets: reproducibility, resume, recovery
// from env failures, stop requests, output files, metrics (checked by promtool) and eval.

#include "trainer/train.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "tests/support/metrics_scrape.h"
#include "tests/support/promtool.h"
#include "tests/trainer/fake_env.h"
#include "trainer/checkpoint.h"
#include "trainer/evaluate.h"
#include "trainer/state_io.h"

namespace lander::trainer {
namespace {

namespace fs = std::filesystem;

class TrainTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("lander_train_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    local_ = MakeLocalEnvFactory(1);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // 4 envs x 64 steps per update: 256 env steps an iteration, a few ms each.
  TrainOptions Tiny(const std::string& sub = "") {
    TrainOptions o;
    o.fast.num_envs = 4;
    o.fast.rollout_steps = 64;
    o.fast.minibatches = 2;
    o.fast.epochs = 2;
    o.fast.hidden = {32, 32};
    o.seed = 5;
    o.max_env_steps = 6 * 256;
    // Scripted envs pay the same whatever the policy; the selection bar has tests of its own.
    o.select_until_score = 0;
    o.exam_candidates = 0;  // the final exam has tests of its own
    o.log_every = 0;
    o.progress_every_seconds = 1000;
    o.plot = false;
    o.out = &sink_;
    if (!sub.empty()) o.output_dir = (dir_ / sub).string();
    return o;
  }

  // Tiny, validating 3 deterministic envs every 2 updates of a 700-step selection phase
  // (updates 3..5 on the scripted envs) under a bar of 260, over the 250 they always score.
  TrainOptions UnderTheBar(const std::string& sub) {
    TrainOptions o = Tiny(sub);
    o.select_steps = 700;
    o.validate_every = 2;
    o.validate_episodes = 3;
    o.validate_sampled_episodes = 0;
    o.select_until_score = 260;
    return o;
  }

  // Tiny, unbudgeted, validating 3 envs after every update of a 700-step selection phase:
  // on the scripted envs (100 episodes of 5 steps in the first 2 updates) it ends in update 5.
  TrainOptions Validating(const std::string& sub) {
    TrainOptions o = Tiny(sub);
    o.max_env_steps = 0;
    o.select_steps = 700;
    o.validate_every = 1;
    o.validate_episodes = 3;
    return o;
  }

  static void ExpectSameHistory(const History& a, const History& b) {
    ASSERT_EQ(a.episodes().size(), b.episodes().size());
    for (size_t i = 0; i < a.episodes().size(); ++i) {
      EXPECT_EQ(a.episodes()[i].episode_return, b.episodes()[i].episode_return) << i;
      EXPECT_EQ(a.episodes()[i].length, b.episodes()[i].length) << i;
      EXPECT_EQ(a.episodes()[i].env_steps, b.episodes()[i].env_steps) << i;
    }
    ASSERT_EQ(a.updates().size(), b.updates().size());
    for (size_t i = 0; i < a.updates().size(); ++i) {
      EXPECT_EQ(a.updates()[i].stats.policy_loss, b.updates()[i].stats.policy_loss) << i;
      EXPECT_EQ(a.updates()[i].stats.value_loss, b.updates()[i].stats.value_loss) << i;
      EXPECT_EQ(a.updates()[i].stats.approx_kl, b.updates()[i].stats.approx_kl) << i;
    }
  }

  // The schedule tests' runs: on envs that pay 50 a step the solve rule is met at 500 env
  // steps (update 2 of 256; update k starts at (k - 1) * 256), and o's budget or phase ends
  // the run after update 6.
  void TrainSolvedAt500(const TrainOptions& o, TrainResult* r) {
    ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, r).ok());
    ASSERT_EQ(r->solved_at_env_steps, 500);
    ASSERT_EQ(r->history.updates().size(), 6u);
  }

  using Breakages = std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>>;
  // For each (breakage of the header, expected message): writes `good` with the header so
  // broken and expects `read(path)` to refuse it with DATA_LOSS and that message.
  void ExpectDataLoss(const Checkpoint& good, const Breakages& breakages,
                      const std::function<Status(const std::string&)>& read) {
    for (const auto& [breakage, expected] : breakages) {
      Checkpoint bad = good;
      breakage(bad.header);
      const std::string path = (dir_ / "bad.bin").string();
      ASSERT_TRUE(WriteCheckpoint(path, bad).ok());
      const Status s = read(path);
      EXPECT_EQ(s.code(), StatusCode::kDataLoss) << expected << ": " << s.ToString();
      EXPECT_NE(s.message().find(expected), std::string::npos) << s.ToString();
    }
  }

  fs::path dir_;
  std::unique_ptr<EnvFactory> local_;
  std::ostringstream sink_;
  testing::ScriptedEnvFactory paying_50_{
      {.episode_length = 5, .reward = [](double) { return 50.0; }}};
};

TEST_F(TrainTest, SameSeedSameHistoryOtherSeedDifferent) {
  TrainResult a, b, c;
  ASSERT_TRUE(Train(Tiny(), local_.get(), nullptr, nullptr, &a).ok());
  ASSERT_TRUE(Train(Tiny(), local_.get(), nullptr, nullptr, &b).ok());
  ASSERT_GT(a.history.episodes().size(), 5u);
  EXPECT_EQ(a.updates, 6);
  EXPECT_EQ(a.env_steps, 6 * 256);
  ExpectSameHistory(a.history, b.history);
  TrainOptions other = Tiny();
  other.seed = 6;
  ASSERT_TRUE(Train(other, local_.get(), nullptr, nullptr, &c).ok());
  EXPECT_NE(a.history.episodes()[0].episode_return, c.history.episodes()[0].episode_return);
}

TEST_F(TrainTest, ArticlePresetIsReproducibleAndCountsOneUpdatePerEpisode) {
  TrainOptions o = Tiny();
  o.preset = kPresetArticle;
  o.max_env_steps = 0;
  o.max_episodes = 4;
  TrainResult a, b;
  ASSERT_TRUE(Train(o, local_.get(), nullptr, nullptr, &a).ok());
  ASSERT_TRUE(Train(o, local_.get(), nullptr, nullptr, &b).ok());
  EXPECT_EQ(a.episodes, 4);
  EXPECT_EQ(a.updates, 4);
  int64_t steps = 0;
  for (const EpisodeRow& e : a.history.episodes()) steps += e.length;
  EXPECT_EQ(a.env_steps, steps);
  ExpectSameHistory(a.history, b.history);
}

TEST_F(TrainTest, WritesCheckpointCsvAndPlot) {
  TrainOptions o = Tiny("run");
  o.plot = true;
  TrainResult r;
  ASSERT_TRUE(Train(o, local_.get(), nullptr, nullptr, &r).ok());
  EXPECT_EQ(r.checkpoint_path, (dir_ / "run" / "checkpoint.bin").string());
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &c).ok());
  EXPECT_EQ(c.header["counters"]["updates"], 6);

  std::ifstream episodes(dir_ / "run" / "episodes.csv");
  std::string line;
  std::getline(episodes, line);
  EXPECT_EQ(line, "episode,env_steps,return,length,mean100");
  size_t rows = 0;
  while (std::getline(episodes, line)) ++rows;
  EXPECT_EQ(rows, r.history.episodes().size());
  std::ifstream updates(dir_ / "run" / "updates.csv");
  rows = 0;
  while (std::getline(updates, line)) ++rows;
  EXPECT_EQ(rows, 1u + 6u);

  std::ifstream png(dir_ / "run" / "training.png", std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_GT(fs::file_size(dir_ / "run" / "training.png"), 10000u);
}

TEST_F(TrainTest, ResumeRestoresStateAndContinuesTheCounts) {
  TrainOptions first = Tiny("run");
  first.max_env_steps = 3 * 256;
  TrainResult a;
  ASSERT_TRUE(Train(first, local_.get(), nullptr, nullptr, &a).ok());
  Checkpoint saved;
  ASSERT_TRUE(ReadCheckpoint(a.checkpoint_path, &saved).ok());

  // Resuming with the budget already spent changes nothing: state survives the round trip.
  TrainOptions same = Tiny("run");
  same.max_env_steps = 3 * 256;
  same.resume_from = a.checkpoint_path;
  same.seed = 999;  // ignored: the checkpoint's seed wins
  TrainResult b;
  ASSERT_TRUE(Train(same, local_.get(), nullptr, nullptr, &b).ok());
  EXPECT_EQ(b.updates, 3);
  Checkpoint again;
  ASSERT_TRUE(ReadCheckpoint(b.checkpoint_path, &again).ok());
  ASSERT_EQ(again.tensors.size(), saved.tensors.size());
  for (const auto& [name, m] : saved.tensors) EXPECT_EQ(again.tensors.at(name), m) << name;
  EXPECT_EQ(again.header["seed"], 5);
  EXPECT_EQ(again.header["adam_steps"], saved.header["adam_steps"]);

  // Now train on to 6 updates.
  TrainOptions more = Tiny("run");
  more.resume_from = a.checkpoint_path;
  TrainResult c;
  ASSERT_TRUE(Train(more, local_.get(), nullptr, nullptr, &c).ok());
  EXPECT_EQ(c.updates, 6);
  EXPECT_EQ(c.env_steps, 6 * 256);
  ASSERT_GE(c.history.episodes().size(), a.history.episodes().size());
  for (size_t i = 0; i < a.history.episodes().size(); ++i) {
    EXPECT_EQ(c.history.episodes()[i].episode_return, a.history.episodes()[i].episode_return);
  }
  EXPECT_EQ(c.history.updates().size(), 6u);
  Checkpoint last;
  ASSERT_TRUE(ReadCheckpoint(c.checkpoint_path, &last).ok());
  EXPECT_NE(last.tensors.at("actor/0/weight"), saved.tensors.at("actor/0/weight"));
}

TEST_F(TrainTest, ResumeFromACorruptCheckpointIsAClearError) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "bad.bin") << "LANDERCK garbage";
  TrainOptions o = Tiny();
  o.resume_from = (dir_ / "bad.bin").string();
  TrainResult r;
  const Status s = Train(o, local_.get(), nullptr, nullptr, &r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("bad.bin"), std::string::npos) << s.ToString();
}

// Found by fuzz_checkpoint: a resume whose header lacked "counters" read freed memory (const
// operator[] on a missing key), and a non-object there threw out of Train.
TEST_F(TrainTest, ResumeFromACheckpointWithoutItsCountersIsDataLoss) {
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), nullptr, nullptr, &r).ok());
  Checkpoint good;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &good).ok());
  ExpectDataLoss(good,
                 {
                     {[](nlohmann::json& h) { h.erase("counters"); }, "does not read back"},
                     {[](nlohmann::json& h) { h["counters"] = 7; }, "does not read back"},
                     {[](nlohmann::json& h) { h["algorithm"] = "x"; }, "does not read back"},
                     {[](nlohmann::json& h) { h["history"] = nlohmann::json::array(); }, "history"},
                     {[](nlohmann::json& h) { h["fast"]["num_envs"] = 1e300; }, "magnitude 2^31"},
                 },
                 [&](const std::string& path) {
                   TrainOptions o = Tiny();
                   o.resume_from = path;
                   TrainResult resumed;
                   return Train(o, local_.get(), nullptr, nullptr, &resumed);
                 });
}

// Found by fuzz_checkpoint: a layer kind outside LayerKind made Evaluate build a network with
// a null layer (UBSan: member call on null pointer). Every description is checked first.
TEST_F(TrainTest, EvalOfACheckpointWhoseNetworksCannotBeBuiltIsDataLoss) {
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), nullptr, nullptr, &r).ok());
  Checkpoint good;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &good).ok());
  auto policy = [](std::function<void(nlohmann::json&)> f) {
    return [f](nlohmann::json& h) { f(h["policy"]); };
  };
  ExpectDataLoss(
      good,
      {
          {policy([](nlohmann::json& p) { p["critic"][2]["kind"] = 5; }), "unknown kind 5"},
          {policy([](nlohmann::json& p) { p["actor"][2]["in"] = 31; }),
           "takes 31 features, but 32"},
          {policy([](nlohmann::json& p) { p["actor"][4]["out"] = 3; }), "ends in 3 outputs, not 4"},
          {policy([](nlohmann::json& p) { p["critic"][0]["out"] = 1 << 20; }), "not 1..4096"},
          {policy([](nlohmann::json& p) { p["observation_size"] = 9; }), "observation size 9"},
          {policy([](nlohmann::json& p) { p["actor"] = nlohmann::json::array(); }),
           "has no layers"},
          {[](nlohmann::json& h) { h["fast"]["eval_temperature"] = -2; }, "eval temperature"},
          {[](nlohmann::json& h) { h["fast"]["eval_temperature"] = 0; }, "eval temperature"},
      },
      [&](const std::string& path) {
        EvalResult result;
        return Evaluate({.checkpoint = path, .episodes = 1, .out = &sink_}, local_.get(), &result);
      });
}

TEST_F(TrainTest, RecoversFromAnEnvFailureByDiscardingThePartialRollout) {
  // The first envs break 100 step calls in (inside the second rollout), and the next two attempts
  // to make envs are refused, as while a server restarts.
  testing::FlakyEnvFactory flaky(local_.get(), /*fail_generation=*/0, /*fail_after_steps=*/100,
                                 /*refuse_makes=*/2);
  TrainerMetrics metrics(kPresetFast);
  TrainOptions o = Tiny();
  TrainResult r;
  ASSERT_TRUE(Train(o, &flaky, &metrics, nullptr, &r).ok());
  EXPECT_EQ(r.env_failures, 1);
  EXPECT_EQ(flaky.makes(), 4);  // the first, two refused, the one that worked
  EXPECT_EQ(r.updates, 6);
  EXPECT_EQ(r.env_steps, 6 * 256);  // the 100 steps of the broken rollout are not counted
  auto families = metrics.registry().Collect();
  double failures = -1;
  for (const auto& f : families) {
    if (f.name == "lander_trainer_env_failures_total") failures = f.metric[0].counter.value;
  }
  EXPECT_EQ(failures, 1);
}

TEST_F(TrainTest, NonRetryableEnvErrorStopsTrainingButSavesACheckpoint) {
  class RefusingFactory : public EnvFactory {
   public:
    Status Make(const EnvOptions&, int, std::unique_ptr<VectorEnv>*) override {
      return Status(StatusCode::kPermissionDenied, "no token");
    }
    std::string Describe() const override { return "refusing"; }
  } refusing;
  TrainOptions o = Tiny("run");
  TrainResult r;
  const Status s = Train(o, &refusing, nullptr, nullptr, &r);
  EXPECT_EQ(s.code(), StatusCode::kPermissionDenied);
  EXPECT_TRUE(fs::exists(dir_ / "run" / "checkpoint.bin"));
}

TEST_F(TrainTest, GivesUpAfterTheRetryTimeout) {
  testing::FlakyEnvFactory flaky(local_.get(), 0, 10, /*refuse_makes=*/1000000);
  TrainOptions o = Tiny();
  o.retry_timeout_seconds = 0.3;
  TrainResult r;
  const Status s = Train(o, &flaky, nullptr, nullptr, &r);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_NE(s.message().find("gave up"), std::string::npos) << s.ToString();
}

TEST_F(TrainTest, StopRequestSavesACheckpointAndReturnsInterrupted) {
  std::atomic<bool> stop{false};
  testing::SteppingHookFactory hook(local_.get(), [&](int64_t steps) {
    if (steps == 64 * 2 + 10) stop = true;  // inside the third rollout
  });
  TrainOptions o = Tiny("run");
  o.max_env_steps = 0;  // would run for ever
  TrainResult r;
  ASSERT_TRUE(Train(o, &hook, nullptr, &stop, &r).ok());
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.updates, 3);  // the rollout in progress finishes; nothing after it
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &c).ok());
  EXPECT_EQ(c.header["counters"]["updates"], 3);
}

// --select-steps and --validate-every unset (-1) take the defaults of the preset and variant
// (the continuous lander's phase twice the discrete one's, for its two learning-rate cycles of
// the same length; validated less often for the discrete lander); a value given, a 0 phase
// included, overrides them for either variant; 0 validate-every is refused.
TEST(SelectionDefaultsTest, FollowThePresetAndVariantAndTheFlagsOverrideThem) {
  TrainOptions o;
  EXPECT_EQ(kFastSelectSteps, 294912);
  EXPECT_EQ(kFastSelectStepsContinuous, 589824);
  EXPECT_EQ(FastPpoDefaults(false).selection_lr_cycles, 1);
  EXPECT_EQ(FastPpoDefaults(true).selection_lr_cycles, 2);
  EXPECT_TRUE(FastPpoDefaults(false).anneal_over_selection);
  EXPECT_TRUE(FastPpoDefaults(true).anneal_over_selection);
  EXPECT_EQ(kValidateEvery, 10);
  EXPECT_EQ(kValidateEveryContinuous, 3);
  // With the phase's rollouts that is every 20,480 env steps discrete and 12,288 continuous.
  EXPECT_EQ(FastPpoDefaults(false).selection_rollout_steps, 128);
  EXPECT_EQ(FastPpoDefaults(true).selection_rollout_steps, 256);
  for (const bool continuous : {false, true}) {
    o.env.continuous = continuous;
    o.select_steps = -1;
    o.validate_every = -1;
    EXPECT_EQ(SelectSteps(o), continuous ? kFastSelectStepsContinuous : kFastSelectSteps);
    EXPECT_EQ(ValidateEvery(o), continuous ? kValidateEveryContinuous : kValidateEvery);
    for (const int64_t given : {int64_t{0}, int64_t{1000}, int64_t{98304}, kFastSelectSteps}) {
      o.select_steps = given;
      EXPECT_EQ(SelectSteps(o), given) << continuous << " " << given;
    }
    o.validate_every = 7;
    EXPECT_EQ(ValidateEvery(o), 7) << continuous;
    o.exam_candidates = -1;  // the final exam: the discrete lander's only
    EXPECT_EQ(ExamCandidates(o), continuous ? 0 : 3);
    o.exam_candidates = 5;
    EXPECT_EQ(ExamCandidates(o), 5) << continuous;
    // The bar: its cycles once more for an annealed phase under 270, both variants.
    o.fast = FastPpoDefaults(continuous);
    o.select_until_score = -1;
    EXPECT_EQ(SelectUntilScore(o), kSelectUntilScoreAnnealed) << continuous;
    o.fast.anneal_over_selection = false;
    EXPECT_EQ(SelectUntilScore(o), kSelectUntilScore) << continuous;
    for (const double given : {0.0, 280.0}) {
      o.select_until_score = given;
      EXPECT_EQ(SelectUntilScore(o), given) << continuous;
    }
  }
  EXPECT_EQ(kSelectUntilScoreAnnealed, 270);
  TrainOptions article;
  article.preset = kPresetArticle;
  EXPECT_EQ(SelectSteps(article), 0);
  article.select_steps = 500;
  EXPECT_EQ(SelectSteps(article), 500);
  o.validate_every = 0;
  TrainResult r;
  const Status s = Train(o, nullptr, nullptr, nullptr, &r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
  EXPECT_NE(s.message().find("--validate-every"), std::string::npos) << s.ToString();
  o.validate_every = -1;
  o.exam_candidates = 17;
  const Status too_many = Train(o, nullptr, nullptr, nullptr, &r);
  EXPECT_EQ(too_many.code(), StatusCode::kInvalidArgument) << too_many.ToString();
  EXPECT_NE(too_many.message().find("--exam-candidates"), std::string::npos) << too_many.ToString();
}

TEST_F(TrainTest, StopsWhenSolved) {
  // A scripted env that pays 250 per episode: solved as soon as 100 episodes are in.
  TrainOptions o = Tiny();
  o.max_env_steps = 0;
  o.select_steps = 0;
  TrainResult r;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &r).ok());
  EXPECT_TRUE(r.solved);
  EXPECT_EQ(r.solved_at_episode, 100);
  EXPECT_EQ(r.solved_at_env_steps, 5 * 100);  // 4 envs finish together every 5 steps
  EXPECT_EQ(r.env_steps, 2 * 256);            // it stops after that iteration
  EXPECT_TRUE(r.history.validations().empty());
  EXPECT_EQ(r.validation_env_steps, 0);
}

// The generous env again: solved in the 2nd update (at 500 env steps). Every episode pays 250
// whatever the policy does, so each validation scores exactly 250 and the first one stays best.
TEST_F(TrainTest, SelectionTrainsOnAfterTheSolveValidatingAndKeepsTheBest) {
  std::unique_ptr<TrainerMetrics> metrics;
  ASSERT_TRUE(TrainerMetrics::Serve("127.0.0.1:0", kPresetFast, &metrics).ok());
  TrainOptions o = Tiny("run");
  o.max_env_steps = 0;
  o.select_steps = 700;  // ends in the first update past 500 + 700: the 5th
  o.validate_every = 2;
  o.validate_episodes = 3;
  o.validate_sampled_episodes = 0;  // deterministic only (see the next test for sampled)
  TrainResult r;
  ASSERT_TRUE(Train(o, &paying_50_, metrics.get(), nullptr, &r).ok());
  EXPECT_EQ(r.solved_at_env_steps, 500);
  EXPECT_EQ(r.env_steps, 5 * 256);  // validation steps are not training steps
  // At the solve (update 2), two updates later (4), and at the end (5).
  const auto& v = r.history.validations();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].updates, 2);
  EXPECT_EQ(v[1].updates, 4);
  EXPECT_EQ(v[2].updates, 5);
  EXPECT_EQ(v[2].env_steps, 5 * 256);
  for (const ValidationRow& row : v) {
    EXPECT_EQ(row.mean, 250.0);
    EXPECT_EQ(row.stddev, 0.0);
  }
  EXPECT_EQ(r.validation_env_steps, 3 * 3 * 5);  // 3 validations x 3 envs x 5 steps
  EXPECT_EQ(r.history.BestValidation(), &v[0]);  // ties keep the earlier policy

  // best.bin holds the policy of update 2, checkpoint.bin the last state.
  ASSERT_EQ(r.best_path, (dir_ / "run" / kBestCheckpointFileName).string());
  Checkpoint best, last;
  ASSERT_TRUE(ReadCheckpoint(r.best_path, &best).ok());
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &last).ok());
  EXPECT_EQ(best.header["counters"]["updates"], 2);
  EXPECT_EQ(last.header["counters"]["updates"], 5);
  EXPECT_NE(best.tensors.at("actor/0/weight"), last.tensors.at("actor/0/weight"));
  std::ifstream csv(dir_ / "run" / "validations.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "env_steps,updates,mean,stddev,min,sampled_episodes,sampled_mean,sampled_min,"
            "sampled_landed,score");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 3);

  std::string body;
  ASSERT_TRUE(lander::testing::ScrapeMetrics(metrics->address(), &body).ok());
  using lander::testing::FindSample;
  EXPECT_EQ(FindSample(body, "lander_trainer_validations_total"), 3);
  EXPECT_EQ(FindSample(body, "lander_trainer_validation_return"), 250);
  EXPECT_EQ(FindSample(body, "lander_trainer_validation_return_best"), 250);
}

// The selection bar: every validation of the generous env scores 250. Under a bar of 260 the
// phase goes on past select_steps, validating on schedule, for at most select_steps more, and
// says so once; a bar of 250 is met by the first validation, so the run ends where it would
// without a bar.
TEST_F(TrainTest, SelectionGoesOnUnderTheBarForAtMostAsLongAgain) {
  TrainOptions o = UnderTheBar("run");
  o.max_env_steps = 0;  // as long again ends in update 8 (500 + 1400 <= 2048)
  std::ostringstream out;
  o.out = &out;
  TrainResult r;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &r).ok());
  EXPECT_EQ(r.solved_at_env_steps, 500);
  EXPECT_EQ(r.env_steps, 8 * 256);
  const auto& v = r.history.validations();
  ASSERT_EQ(v.size(), 4u);  // updates 2, 4, 6, 8 on schedule; 8 is also the end
  EXPECT_EQ(v.back().updates, 8);
  const std::string text = out.str();
  const std::string said =
      "Selection phase extended: the best validation scored 250.0, under 260.0";
  ASSERT_NE(text.find(said), std::string::npos) << text;
  EXPECT_EQ(text.find(said), text.rfind(said)) << text;

  // A run that is not extended ends with the phase, in update 5, and says nothing of it.
  const auto expect_not_extended = [&](TrainOptions options, const std::string& sub) {
    options.output_dir = (dir_ / sub).string();
    std::ostringstream quiet;
    options.out = &quiet;
    TrainResult ended;
    ASSERT_TRUE(Train(options, &paying_50_, nullptr, nullptr, &ended).ok()) << sub;
    EXPECT_EQ(ended.env_steps, 5 * 256) << sub;
    EXPECT_EQ(quiet.str().find("Selection phase extended"), std::string::npos) << quiet.str();
  };
  o.select_until_score = 250;
  expect_not_extended(o, "met");
  o.fast.anneal_over_selection = true;
  o.max_env_steps = 10000;
  expect_not_extended(o, "met-annealed");
}

// Annealed over the phase, an extension trains the learning rate's schedule once more, over
// as long again: the phase's 700 steps end in update 5 (1280 >= 500 + 700), whose policy is
// validated before the bar (260, over every validation's 250) extends it; the extension's
// rate restarts from its value at the solve and falls to 0 at 1900 steps, ending in update 8.
// Validation keeps its grid (every 2 updates from the solve), and checkpoints carry the
// extension.
TEST_F(TrainTest, AnnealedSelectionUnderTheBarTrainsItsScheduleOnceMore) {
  TrainOptions o = UnderTheBar("run");
  o.max_env_steps = 10000;
  o.fast.anneal_over_selection = true;
  std::ostringstream out;
  o.out = &out;
  TrainResult r;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &r).ok());
  EXPECT_EQ(r.solved_at_env_steps, 500);
  EXPECT_EQ(r.env_steps, 8 * 256);
  std::vector<int64_t> validated;
  for (const ValidationRow& v : r.history.validations()) validated.push_back(v.updates);
  EXPECT_EQ(validated, (std::vector<int64_t>{2, 4, 5, 6, 8}));
  const auto& u = r.history.updates();
  const double lr = o.fast.learning_rate;
  for (int k = 6; k <= 8; ++k) {  // update k starts at (k - 1) * 256 env steps
    const double done = ((k - 1) * 256.0 - 500 - 700) / 700;
    EXPECT_NEAR(u[k - 1].stats.learning_rate, lr * (1 - (0.05 + 0.95 * done)), 1e-12) << k;
  }
  EXPECT_GT(u[5].stats.learning_rate, u[4].stats.learning_rate);  // the restart
  const std::string said =
      "Selection phase extended: the best validation scored 250.0, under 260.0; training the "
      "phase's learning-rate schedule once more";
  EXPECT_NE(out.str().find(said), std::string::npos) << out.str();
  Checkpoint last;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &last).ok());
  EXPECT_EQ(last.header["counters"]["selection_extended"], true);

  // Resumed, the finished run stays finished; a bar of 0 never extends.
  TrainOptions resumed = Tiny();
  resumed.resume_from = r.checkpoint_path;
  resumed.select_until_score = 260;
  TrainResult again;
  ASSERT_TRUE(Train(resumed, &paying_50_, nullptr, nullptr, &again).ok());
  EXPECT_EQ(again.env_steps, 8 * 256);
  o.select_until_score = 0;
  o.output_dir = (dir_ / "no-bar").string();
  TrainResult plain;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &plain).ok());
  EXPECT_EQ(plain.env_steps, 5 * 256);
}

TEST_F(TrainTest, SelectionBarOutsideItsRangeIsRefused) {
  for (const double bar : {150.0, 199.9, 400.1}) {
    TrainOptions o = Tiny("run");
    o.select_until_score = bar;
    TrainResult r;
    const Status s = Train(o, &paying_50_, nullptr, nullptr, &r);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bar;
    EXPECT_NE(s.message().find("--select-until-score"), std::string::npos) << s.ToString();
  }
}

// Sampled validation episodes: counted apart, scored with the deterministic ones, and the
// selection ranks by that score. The reward pays the action taken (deterministic: the most
// likely one), so the two modes score differently.
TEST_F(TrainTest, SampledValidationIsScoredWithTheDeterministicOne) {
  testing::ScriptedEnvFactory paying(
      {.episode_length = 5, .reward = [](double a) { return 40.0 + a; }});
  TrainOptions o = Validating("run");
  o.validate_sampled_episodes = 4;
  TrainResult r;
  ASSERT_TRUE(Train(o, &paying, nullptr, nullptr, &r).ok());
  const auto& v = r.history.validations();
  ASSERT_FALSE(v.empty());
  const ValidationRow* best = &v[0];
  for (const ValidationRow& row : v) {
    EXPECT_EQ(row.sampled_episodes, 4);
    EXPECT_DOUBLE_EQ(row.score(), (row.mean + row.sampled_mean) / 2);
    EXPECT_EQ(row.sampled_landed, 4);  // every episode pays 5 x >= 40
    if (row.score() > best->score()) best = &row;
  }
  EXPECT_EQ(r.history.BestValidation(), best);
  EXPECT_EQ(r.validation_env_steps, static_cast<int64_t>(v.size()) * (3 + 4) * 5);
  // The same run again validates identically: the sampling noise is the same every time.
  TrainResult again;
  ASSERT_TRUE(Train(o, &paying, nullptr, nullptr, &again).ok());
  ASSERT_EQ(again.history.validations().size(), v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(again.history.validations()[i].sampled_mean, v[i].sampled_mean);
  }
}

// --anneal-over-selection: before the solve the budget's schedule, after it a schedule that
// reaches 0 at the end of the selection phase. Solved at 500 env steps (update 2 of 256).
TEST_F(TrainTest, AnnealOverSelectionEndsTheLearningRateWithTheSelection) {
  TrainOptions o = Tiny();
  o.max_env_steps = 10000;
  o.select_steps = 1024;  // ends after update 6 (1536 >= 500 + 1024)
  o.fast.anneal_over_selection = true;
  TrainResult r;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &r));
  const auto& u = r.history.updates();
  const double lr = o.fast.learning_rate;
  // Each update's rate is set from the env steps before it: update k starts at (k - 1) * 256.
  EXPECT_NEAR(u[1].stats.learning_rate, lr * (1 - 256.0 / 10000), 1e-12);
  for (int k = 3; k <= 6; ++k) {
    const double done = ((k - 1) * 256.0 - 500) / 1024;
    EXPECT_NEAR(u[k - 1].stats.learning_rate, lr * (1 - (0.05 + 0.95 * done)), 1e-12) << k;
  }
  o.fast.anneal_over_selection = false;
  TrainResult plain;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &plain));
  EXPECT_NEAR(plain.history.updates().back().stats.learning_rate, lr * (1 - 1280.0 / 10000), 1e-12);
}

// selection_lr_cycles 2: the rate falls from its value at the solve towards 0 over the first
// half of the phase, is back at it at the half, and falls again; the entropy coefficient
// anneals over the first half only. Solved at 500 env steps (update 2 of 256); the phase of
// 1024 steps ends after update 6.
TEST_F(TrainTest, SelectionLrCyclesRestartTheRateWithinThePhase) {
  TrainOptions o = Tiny();
  o.max_env_steps = 10000;
  o.select_steps = 1024;
  o.fast.anneal_over_selection = true;
  o.fast.selection_lr_cycles = 2;
  o.fast.entropy_coef = 0.01;
  o.fast.selection_entropy_coef = 0.002;
  TrainResult r;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &r));
  const auto& u = r.history.updates();
  const double lr = o.fast.learning_rate;
  // Update k starts at (k - 1) * 256 env steps, (k - 1) * 256 - 500 into the phase: updates
  // 3 and 4 (12 and 37 % of it) in the first cycle, 5 and 6 (62 and 87 %) in the second.
  for (int k = 3; k <= 6; ++k) {
    const double done = ((k - 1) * 256.0 - 500) / 1024;
    const double in_cycle = done < 0.5 ? 2 * done : 2 * done - 1;
    EXPECT_NEAR(u[k - 1].stats.learning_rate, lr * (1 - (0.05 + 0.95 * in_cycle)), 1e-12) << k;
    // The entropy coefficient reaches its target with the first cycle and stays there.
    EXPECT_NEAR(u[k - 1].stats.entropy_coef, 0.01 - 0.008 * std::min(1.0, 2 * done), 1e-12) << k;
  }
  EXPECT_GT(u[4].stats.learning_rate, u[3].stats.learning_rate);  // the restart
  // Without annealing over the phase the setting does nothing: the budget's schedule, and the
  // entropy over the whole phase.
  o.fast.anneal_over_selection = false;
  TrainResult plain;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &plain));
  const auto& p = plain.history.updates();
  EXPECT_NEAR(p.back().stats.learning_rate, lr * (1 - 1280.0 / 10000), 1e-12);
  EXPECT_NEAR(p.back().stats.entropy_coef, 0.01 - 0.008 * (780.0 / 1024), 1e-12);
}

// A phase the budget cuts short: the learning rate and the entropy coefficient reach their
// ends with the budget (1536 env steps), not with the longer phase asked for. Solved at 500
// env steps, so the phase trained is 1036 steps.
TEST_F(TrainTest, ThePhasesSchedulesEndWithTheBudgetIfItEndsFirst) {
  TrainOptions o = Tiny();
  o.max_env_steps = 1536;
  o.select_steps = 100000;
  o.fast.anneal_over_selection = true;
  o.fast.entropy_coef = 0.01;
  o.fast.selection_entropy_coef = 0.002;
  TrainResult r;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &r));
  const auto& u = r.history.updates();
  const double lr = o.fast.learning_rate;
  const double at_solve = 500.0 / 1536;
  for (int k = 3; k <= 6; ++k) {  // update k starts at (k - 1) * 256 env steps
    const double done = ((k - 1) * 256.0 - 500) / 1036;
    EXPECT_NEAR(u[k - 1].stats.learning_rate, lr * (1 - (at_solve + (1 - at_solve) * done)), 1e-12)
        << k;
    EXPECT_NEAR(u[k - 1].stats.entropy_coef, 0.01 - 0.008 * done, 1e-12) << k;
  }
}

// selection_entropy_coef: the budget's coefficient until the solve, then linearly to the
// target at the end of the selection phase. Solved at 500 env steps (update 2 of 256).
TEST_F(TrainTest, SelectionEntropyCoefAnnealsOverTheSelectionPhase) {
  TrainOptions o = Tiny();
  o.max_env_steps = 10000;
  o.select_steps = 1024;  // ends after update 6 (1536 >= 500 + 1024)
  o.fast.entropy_coef = 0.01;
  o.fast.selection_entropy_coef = 0.002;
  TrainResult r;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &r));
  const auto& u = r.history.updates();
  EXPECT_DOUBLE_EQ(u[0].stats.entropy_coef, 0.01);
  EXPECT_DOUBLE_EQ(u[1].stats.entropy_coef, 0.01);
  // Each update's coefficient is set from the env steps before it: update k starts at
  // (k - 1) * 256.
  for (int k = 3; k <= 6; ++k) {
    const double done = ((k - 1) * 256.0 - 500) / 1024;
    EXPECT_NEAR(u[k - 1].stats.entropy_coef, 0.01 - 0.008 * done, 1e-12) << k;
  }
  // Off (< 0): the coefficient stays, and the learning rate is the budget's either way.
  o.fast.selection_entropy_coef = -1;
  TrainResult plain;
  ASSERT_NO_FATAL_FAILURE(TrainSolvedAt500(o, &plain));
  for (const auto& row : plain.history.updates()) EXPECT_DOUBLE_EQ(row.stats.entropy_coef, 0.01);
  EXPECT_EQ(plain.history.updates().back().stats.learning_rate, u.back().stats.learning_rate);
  // A resumed run carries the schedule: its setting travels in the checkpoint's settings.
  TrainOptions first = o;
  first.fast.selection_entropy_coef = 0.002;
  first.output_dir = (dir_ / "entropy").string();
  first.max_env_steps = 768;  // stops after update 3, in the selection phase
  TrainResult part;
  ASSERT_TRUE(Train(first, &paying_50_, nullptr, nullptr, &part).ok());
  TrainOptions rest = o;  // no selection entropy flag given: it comes from the checkpoint
  rest.resume_from = part.checkpoint_path;
  rest.output_dir = first.output_dir;
  TrainResult resumed;
  ASSERT_TRUE(Train(rest, &paying_50_, nullptr, nullptr, &resumed).ok());
  const auto& ru = resumed.history.updates();
  ASSERT_EQ(ru.size(), 6u);
  EXPECT_NEAR(ru.back().stats.entropy_coef, u.back().stats.entropy_coef, 1e-12);
}

// Once solved, updates collect selection_rollout_steps per env: the generous env solves in
// update 2 (at 500 env steps), so updates 3 and 4 take 4 x 128 steps each; a run resumed in
// the phase goes on with the longer rollouts (the setting travels in the checkpoint).
TEST_F(TrainTest, SelectionRolloutsAreAsLongAsAsked) {
  TrainOptions o = Tiny();
  o.max_env_steps = 0;
  o.select_steps = 700;  // ends with the first update past 500 + 700: update 4, at 1536
  o.fast.selection_rollout_steps = 128;
  TrainResult r;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &r).ok());
  ASSERT_EQ(r.solved_at_env_steps, 500);
  const auto& u = r.history.updates();
  ASSERT_EQ(u.size(), 4u);
  const std::vector<int64_t> expected = {256, 512, 1024, 1536};
  for (size_t k = 0; k < u.size(); ++k) EXPECT_EQ(u[k].env_steps, expected[k]) << k;
  EXPECT_EQ(r.env_steps, 1536);

  TrainOptions first = o;
  first.output_dir = (dir_ / "rollouts").string();
  first.max_env_steps = 1024;  // stops after update 3, in the phase
  TrainResult part;
  ASSERT_TRUE(Train(first, &paying_50_, nullptr, nullptr, &part).ok());
  TrainOptions rest = Tiny();  // no selection rollout setting given: it comes from the checkpoint
  rest.max_env_steps = 0;
  rest.select_steps = 700;
  rest.resume_from = part.checkpoint_path;
  rest.output_dir = first.output_dir;
  TrainResult resumed;
  ASSERT_TRUE(Train(rest, &paying_50_, nullptr, nullptr, &resumed).ok());
  ASSERT_EQ(resumed.history.updates().size(), 4u);
  EXPECT_EQ(resumed.history.updates().back().env_steps, 1536);
}

// Makes envs from `inner` except vectors of `refused_size` envs, which fail with `code`.
class RefusingFactory final : public EnvFactory {
 public:
  RefusingFactory(EnvFactory* inner, int refused_size, StatusCode code)
      : inner_(inner), refused_size_(refused_size), code_(code) {}
  Status Make(const EnvOptions& options, int num_envs, std::unique_ptr<VectorEnv>* out) override {
    if (num_envs == refused_size_) {
      ++refusals_;
      return Status(code_, "scripted refusal");
    }
    return inner_->Make(options, num_envs, out);
  }
  std::string Describe() const override { return "refusing"; }
  int refusals() const { return refusals_; }

 private:
  EnvFactory* inner_;
  int refused_size_;
  StatusCode code_;
  int refusals_ = 0;
};

TEST_F(TrainTest, ValidationErrorsCostTheScoreNotTheTraining) {
  for (StatusCode code : {StatusCode::kResourceExhausted, StatusCode::kPermissionDenied}) {
    RefusingFactory refusing(&paying_50_, /*refused_size=*/3, code);
    TrainOptions o = Validating("run");
    TrainResult r;
    ASSERT_TRUE(Train(o, &refusing, nullptr, nullptr, &r).ok()) << static_cast<int>(code);
    EXPECT_EQ(r.env_steps, 5 * 256);  // the selection phase ran its course
    EXPECT_TRUE(r.history.validations().empty());
    EXPECT_TRUE(r.best_path.empty());
    // Retryable: tried at each due update (2..5); otherwise given up after the first.
    EXPECT_EQ(refusing.refusals(), code == StatusCode::kResourceExhausted ? 4 : 1);
  }
}

TEST_F(TrainTest, ValidationDoesNotChangeTraining) {
  testing::ScriptedEnvFactory generous(
      {.episode_length = 5, .reward = [](double a) { return 40.0 + a; }});
  TrainOptions plain = Tiny();
  plain.stop_when_solved = false;
  plain.select_steps = 0;
  TrainOptions validated = plain;
  validated.select_steps = 1;  // validates after every update from the solve to the budget's end
  validated.validate_every = 1;
  validated.validate_sampled_episodes = 3;  // sampling draws from a generator of its own
  TrainResult a, b;
  ASSERT_TRUE(Train(plain, &generous, nullptr, nullptr, &a).ok());
  ASSERT_TRUE(Train(validated, &generous, nullptr, nullptr, &b).ok());
  EXPECT_EQ(b.history.validations().size(), 5u);  // updates 2..6
  ExpectSameHistory(a.history, b.history);
}

// exam.csv's rows, split at the commas (header left out).
std::vector<std::vector<std::string>> ReadExamCsv(const fs::path& path) {
  std::ifstream csv(path);
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line,
            "env_steps,updates,validation_score,episodes,mean,min,landed,sampled_mean,"
            "sampled_min,sampled_landed,score,kept");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> fields;
    std::stringstream in(line);
    for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

// The final exam on the real lander (policies differ, so do their marks): the three
// best-validated policies wait in candidates/, sit the exam when the phase ends, and the one
// with the highest exam score becomes best.bin. Training itself is untouched.
TEST_F(TrainTest, FinalExamKeepsTheCandidateWithTheBestExamScore) {
  TrainOptions o = Tiny("exam");
  o.max_env_steps = 0;
  o.solved_threshold = -1000;  // solved at the 100th episode, whatever the policy
  o.select_steps = 1024;
  o.validate_every = 1;
  o.validate_episodes = 3;
  o.validate_sampled_episodes = 3;
  o.exam_candidates = 3;
  o.exam_episodes = 25;  // on 20 envs, 5 of which play two
  TrainResult r;
  ASSERT_TRUE(Train(o, local_.get(), nullptr, nullptr, &r).ok());
  ASSERT_GE(r.history.validations().size(), 4u);
  ASSERT_TRUE(r.examined);
  EXPECT_NE(sink_.str().find("Final exam of the 3 best-validated policies, 25 deterministic"),
            std::string::npos)
      << sink_.str();

  const std::vector<const ValidationRow*> best = r.history.BestValidations(3);
  std::set<std::string> want, kept_files;
  for (const ValidationRow* row : best)
    want.insert("at-" + std::to_string(row->env_steps) + ".bin");
  for (const auto& f : fs::directory_iterator(dir_ / "exam" / kCandidatesDirName)) {
    kept_files.insert(f.path().filename().string());
  }
  EXPECT_EQ(kept_files, want);  // displaced candidates were removed

  const auto rows = ReadExamCsv(dir_ / "exam" / kExamCsvFileName);
  ASSERT_EQ(rows.size(), 3u);
  size_t top = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 12u);
    EXPECT_EQ(rows[i][0], std::to_string(best[i]->env_steps));  // best-validated first
    EXPECT_EQ(rows[i][3], "25");
    if (std::stod(rows[i][10]) > std::stod(rows[top][10])) top = i;
  }
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i][11], i == top ? "1" : "0") << i;
  EXPECT_EQ(r.kept_env_steps, best[top]->env_steps);
  EXPECT_NEAR(r.exam_score, std::stod(rows[top][10]), 0.01);  // the CSV has 6 digits

  Checkpoint kept, candidate;
  ASSERT_TRUE(ReadCheckpoint(r.best_path, &kept).ok());
  const fs::path winner = dir_ / "exam" / kCandidatesDirName / ("at-" + rows[top][0] + ".bin");
  ASSERT_TRUE(ReadCheckpoint(winner.string(), &candidate).ok());
  EXPECT_TRUE(CompareCheckpoints(kept, candidate).ok());
  EXPECT_EQ(kept.header["counters"]["env_steps"], r.kept_env_steps);

  TrainOptions off = o;
  off.output_dir = (dir_ / "off").string();
  off.exam_candidates = 0;
  TrainResult q;
  ASSERT_TRUE(Train(off, local_.get(), nullptr, nullptr, &q).ok());
  ExpectSameHistory(r.history, q.history);
  Checkpoint last_on, last_off;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &last_on).ok());
  ASSERT_TRUE(ReadCheckpoint(q.checkpoint_path, &last_off).ok());
  ASSERT_EQ(last_on.tensors.size(), last_off.tensors.size());
  for (const auto& [name, tensor] : last_on.tensors) {
    EXPECT_TRUE(tensor == last_off.tensors.at(name)) << name;
  }
  EXPECT_FALSE(q.examined);
  EXPECT_FALSE(fs::exists(dir_ / "off" / kCandidatesDirName));
  EXPECT_FALSE(fs::exists(dir_ / "off" / kExamCsvFileName));
  EXPECT_EQ(q.kept_env_steps, q.history.BestValidation()->env_steps);
  EXPECT_GT(r.validation_env_steps, q.validation_env_steps);  // the exam's episodes count there
}

// An exam that cannot finish (here its envs are refused) leaves best.bin the best-validated
// policy, as without an exam; the run itself succeeds.
TEST_F(TrainTest, AnExamCutShortKeepsTheBestValidatedPolicy) {
  testing::ScriptedEnvFactory generous(
      {.episode_length = 5, .reward = [](double a) { return 40.0 + a; }});
  RefusingFactory refusing(&generous, /*refused_size=*/kExamEnvs, StatusCode::kUnavailable);
  TrainOptions o = Validating("run");
  o.exam_candidates = 3;
  TrainResult r;
  ASSERT_TRUE(Train(o, &refusing, nullptr, nullptr, &r).ok());
  EXPECT_EQ(refusing.refusals(), 1);
  EXPECT_FALSE(r.examined);
  EXPECT_FALSE(fs::exists(dir_ / "run" / kExamCsvFileName));
  Checkpoint best;
  ASSERT_TRUE(ReadCheckpoint(r.best_path, &best).ok());
  EXPECT_EQ(best.header["counters"]["env_steps"], r.history.BestValidation()->env_steps);
  EXPECT_EQ(r.kept_env_steps, r.history.BestValidation()->env_steps);
}

TEST_F(TrainTest, ResumeCarriesTheSolveAndTheValidationsOn) {
  TrainOptions o = Tiny("run");
  o.max_env_steps = 0;
  o.select_steps = 300;  // stops after update 4 (1024 >= 800)
  o.validate_every = 1;
  o.validate_episodes = 2;
  o.validate_sampled_episodes = 0;
  TrainResult a;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &a).ok());
  ASSERT_EQ(a.env_steps, 4 * 256);
  ASSERT_EQ(a.history.validations().size(), 3u);  // updates 2, 3, 4

  o.resume_from = a.checkpoint_path;
  o.select_steps = 1000;  // on to 500 + 1000: 6 updates
  TrainResult b;
  ASSERT_TRUE(Train(o, &paying_50_, nullptr, nullptr, &b).ok());
  EXPECT_TRUE(b.solved);
  EXPECT_EQ(b.solved_at_episode, 100);  // not re-detected later in the resumed part
  EXPECT_EQ(b.solved_at_env_steps, 500);
  EXPECT_EQ(b.env_steps, 6 * 256);
  EXPECT_EQ(b.history.validations().size(), 5u);
  EXPECT_EQ(b.validation_env_steps, 5 * 2 * 5);
  EXPECT_EQ(b.best_path, a.best_path);  // the earlier best still stands
}

TEST_F(TrainTest, PrintsTheArticleEpochLineAndProgress) {
  TrainOptions o = Tiny();
  o.log_every = 2;
  o.progress_every_seconds = 0;
  TrainResult r;
  ASSERT_TRUE(Train(o, local_.get(), nullptr, nullptr, &r).ok());
  const std::string text = sink_.str();
  const EpisodeRow& second = r.history.episodes()[1];
  char expected[128];
  std::snprintf(expected, sizeof(expected), "Epoch: 2, Reward: %.1f, Mean of last 100: %.1f",
                second.episode_return, second.mean100);
  EXPECT_NE(text.find(expected), std::string::npos) << text;
  EXPECT_NE(text.find("[fast] episodes"), std::string::npos) << text;
  EXPECT_NE(text.find("steps/s"), std::string::npos);
}

TEST_F(TrainTest, MetricsEndpointPassesPromtool) {
  std::unique_ptr<TrainerMetrics> metrics;
  ASSERT_TRUE(TrainerMetrics::Serve("127.0.0.1:0", kPresetFast, &metrics).ok());
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), metrics.get(), nullptr, &r).ok());
  std::string body;
  ASSERT_TRUE(lander::testing::ScrapeMetrics(metrics->address(), &body).ok());
  using lander::testing::FindSample;
  EXPECT_EQ(FindSample(body, "lander_trainer_env_steps_total"), 6 * 256);
  EXPECT_EQ(FindSample(body, "lander_trainer_updates_total"), 6);
  EXPECT_EQ(FindSample(body, "lander_trainer_episodes_total"),
            static_cast<double>(r.history.episodes().size()));
  EXPECT_EQ(FindSample(body, "lander_trainer_episode_return"),
            r.history.episodes().back().episode_return);
  EXPECT_NEAR(*FindSample(body, "lander_trainer_episode_return_mean100"), r.mean100, 1e-6);
  EXPECT_EQ(FindSample(body, "lander_trainer_info{preset=\"fast\"}"), 1);
  EXPECT_EQ(FindSample(body, "lander_trainer_checkpoints_total"), 1);
  for (const char* name : {"lander_trainer_policy_loss", "lander_trainer_value_loss",
                           "lander_trainer_entropy", "lander_trainer_approx_kl",
                           "lander_trainer_clip_fraction", "lander_trainer_explained_variance",
                           "lander_trainer_learning_rate", "lander_trainer_steps_per_second",
                           "lander_trainer_env_failures_total", "lander_trainer_solved"}) {
    EXPECT_TRUE(FindSample(body, name).has_value()) << name;
  }
  EXPECT_GT(*FindSample(body, "lander_trainer_entropy"), 0.5);  // 4 actions, early in training
  EXPECT_GT(*FindSample(body, "lander_trainer_steps_per_second"), 0);

  const auto promtool = lander::testing::PromtoolCheckMetrics(body);
  EXPECT_EQ(promtool.exit_code, 0) << "promtool says:\n" << promtool.output;
}

TEST_F(TrainTest, MetricsAddressInUseIsAClearError) {
  std::unique_ptr<TrainerMetrics> first, second;
  ASSERT_TRUE(TrainerMetrics::Serve("127.0.0.1:0", kPresetFast, &first).ok());
  const Status s = TrainerMetrics::Serve(first->address(), kPresetFast, &second);
  EXPECT_EQ(s.code(), StatusCode::kUnavailable);
  EXPECT_NE(s.message().find(first->address()), std::string::npos);
}

// Validate's env i is the lander of seed + i: its episodes are the first episodes Evaluate
// plays with those seeds, deterministically.
TEST_F(TrainTest, ValidatePlaysOneDeterministicEpisodePerEnvOnFixedSeeds) {
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), nullptr, nullptr, &r).ok());
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &c).ok());
  ActorCritic agent(c.header.at("policy").get<PolicySpec>());
  ASSERT_TRUE(RestoreAgent(c, &agent).ok());

  constexpr int kEnvs = 3;
  constexpr uint64_t kSeed = 100;
  std::vector<double> expected;
  for (int i = 0; i < kEnvs; ++i) {
    std::ostringstream ignored;
    EvalResult one;
    ASSERT_TRUE(Evaluate({.checkpoint = r.checkpoint_path,
                          .episodes = 1,
                          .deterministic = true,
                          .seed = kSeed + i,
                          .record = "",
                          .out = &ignored},
                         local_.get(), &one)
                    .ok());
    expected.push_back(one.returns[0]);
  }
  std::unique_ptr<VectorEnv> env;
  ASSERT_TRUE(local_->Make(EnvOptions{}, kEnvs, &env).ok());
  ValidationResult v, again;
  ASSERT_TRUE(Validate(agent, kSeed, /*deterministic=*/true, kEnvs, env.get(), &v).ok());
  const ReturnStats want = SummarizeReturns(expected);
  EXPECT_NEAR(v.mean, want.mean, 1e-9);
  EXPECT_NEAR(v.stddev, want.stddev, 1e-9);
  EXPECT_EQ(v.min, want.min);
  EXPECT_EQ(v.max, want.max);
  EXPECT_GE(v.env_steps, kEnvs * 2);
  EXPECT_EQ(v.env_steps % kEnvs, 0);
  ASSERT_TRUE(Validate(agent, kSeed, /*deterministic=*/true, kEnvs, env.get(), &again)
                  .ok());  // same seeds, same landers
  EXPECT_EQ(again.mean, v.mean);
  EXPECT_EQ(again.env_steps, v.env_steps);
}

// With more episodes than envs each env plays its share in turn, carrying on its stream as
// `eval` does: 2 envs and 3 episodes are env 0's first two and env 1's first.
TEST_F(TrainTest, ValidateWithMoreEpisodesThanEnvsPlaysEachEnvsShareInTurn) {
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), nullptr, nullptr, &r).ok());
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &c).ok());
  std::unique_ptr<ActorCritic> agent;
  ASSERT_TRUE(LoadAgent(c, r.checkpoint_path, &agent).ok());

  constexpr uint64_t kSeed = 300;
  std::vector<double> expected;
  for (const auto& [seed, episodes] : {std::pair<uint64_t, int>{kSeed, 2}, {kSeed + 1, 1}}) {
    std::ostringstream ignored;
    EvalResult eval;
    ASSERT_TRUE(Evaluate({.checkpoint = r.checkpoint_path,
                          .episodes = episodes,
                          .deterministic = true,
                          .seed = seed,
                          .record = "",
                          .out = &ignored},
                         local_.get(), &eval)
                    .ok());
    expected.insert(expected.end(), eval.returns.begin(), eval.returns.end());
  }
  std::unique_ptr<VectorEnv> env;
  ASSERT_TRUE(local_->Make(EnvOptions{}, 2, &env).ok());
  ValidationResult v;
  ASSERT_TRUE(Validate(*agent, kSeed, /*deterministic=*/true, 3, env.get(), &v).ok());
  const ReturnStats want = SummarizeReturns(expected);
  EXPECT_NEAR(v.mean, want.mean, 1e-9);
  EXPECT_NEAR(v.stddev, want.stddev, 1e-9);
  EXPECT_EQ(v.min, want.min);
  EXPECT_EQ(v.max, want.max);
}

// The line run.sh ends with: the mode it tested in, and how many episodes reached 200.
TEST(EvalSummaryLineTest, NamesTheModeAndCountsEpisodesAtTheThreshold) {
  const std::vector<double> returns = {250.0, 100.0, 199.99, 200.0};
  EXPECT_EQ(EvalSummaryLine(returns, ActionChoice{}),
            "Mean reward over 4 stochastic episodes: 187.50 +- 54.49 (min 100.00, max 250.00, "
            "2 of 4 >= 200)");
  EXPECT_EQ(EvalSummaryLine({-50.0}, {.deterministic = true}),
            "Mean reward over 1 deterministic episodes: -50.00 +- 0.00 (min -50.00, max -50.00, "
            "0 of 1 >= 200)");
  // Sampled closer to the mode, the line says how close.
  EXPECT_EQ(EvalSummaryLine(returns, {.temperature = 0.5}),
            "Mean reward over 4 stochastic episodes (temperature 0.5): 187.50 +- 54.49 (min "
            "100.00, max 250.00, 2 of 4 >= 200)");
  EXPECT_EQ(EvalSummaryLine({-50.0}, {.deterministic = true, .temperature = 0.5}),
            "Mean reward over 1 deterministic episodes: -50.00 +- 0.00 (min -50.00, max -50.00, "
            "0 of 1 >= 200)");
}

// The run's eval temperature changes how `eval` samples its policies and nothing of training;
// `eval --temperature` overrides it, and the article preset samples at 1.
TEST_F(TrainTest, EvalSamplesAtTheCheckpointsTemperature) {
  TrainOptions own = Tiny("own"), sharp = Tiny("sharp");
  sharp.fast.eval_temperature = 0.5;
  TrainResult a, b;
  ASSERT_TRUE(Train(own, local_.get(), nullptr, nullptr, &a).ok());
  ASSERT_TRUE(Train(sharp, local_.get(), nullptr, nullptr, &b).ok());
  EXPECT_EQ(a.history.ToJson(), b.history.ToJson());

  auto eval = [&](const std::string& checkpoint, double temperature, std::string* summary) {
    std::ostringstream out;
    EvalOptions e{.checkpoint = checkpoint,
                  .episodes = 4,
                  .temperature = temperature,
                  .seed = 42,
                  .summary_only = true,
                  .out = &out};
    EvalResult result;
    EXPECT_TRUE(Evaluate(e, local_.get(), &result).ok());
    *summary = out.str();
    return result.returns;
  };
  std::string own_line, sharp_line, sharp_at_one, own_at_half;
  const std::vector<double> own_returns = eval(a.checkpoint_path, -1, &own_line);
  const std::vector<double> sharp_returns = eval(b.checkpoint_path, -1, &sharp_line);
  EXPECT_NE(sharp_returns, own_returns);  // the same networks, sampled otherwise
  EXPECT_EQ(eval(b.checkpoint_path, 1, &sharp_at_one), own_returns);
  EXPECT_EQ(eval(a.checkpoint_path, 0.5, &own_at_half), sharp_returns);
  EXPECT_EQ(own_line.find("temperature"), std::string::npos) << own_line;
  EXPECT_EQ(sharp_line.rfind("Mean reward over 4 stochastic episodes (temperature 0.5): ", 0), 0u)
      << sharp_line;
  EXPECT_EQ(own_at_half, sharp_line);

  Checkpoint checkpoint;
  ASSERT_TRUE(ReadCheckpoint(b.checkpoint_path, &checkpoint).ok());
  TrainOptions settings;
  ASSERT_TRUE(SettingsFromCheckpoint(checkpoint, &settings).ok());
  EXPECT_EQ(CheckpointEvalTemperature(settings), 0.5);
  settings.preset = kPresetArticle;
  EXPECT_EQ(CheckpointEvalTemperature(settings), 1);
}

TEST_F(TrainTest, EvalPrintsEveryTestEpisodeAndASummary) {
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), nullptr, nullptr, &r).ok());
  for (bool deterministic : {false, true}) {
    std::ostringstream out;
    EvalOptions e{.checkpoint = r.checkpoint_path,
                  .episodes = 3,
                  .deterministic = deterministic,
                  .seed = 42,
                  .out = &out};
    EvalResult result;
    ASSERT_TRUE(Evaluate(e, local_.get(), &result).ok());
    ASSERT_EQ(result.returns.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      char line[96];
      std::snprintf(line, sizeof(line), "Test Episode %d, Total Reward: %.2f", i + 1,
                    result.returns[i]);
      EXPECT_NE(out.str().find(line), std::string::npos) << out.str();
    }
    EXPECT_NE(out.str().find(deterministic ? "deterministic episodes" : "stochastic episodes"),
              std::string::npos);
    // --summary-only: the summary line alone, naming the mode and the episodes >= 200.
    std::ostringstream summary;
    EvalOptions quiet = e;
    quiet.summary_only = true;
    quiet.out = &summary;
    EvalResult same;
    ASSERT_TRUE(Evaluate(quiet, local_.get(), &same).ok());
    EXPECT_EQ(summary.str(),
              EvalSummaryLine(result.returns, {.deterministic = deterministic}) + "\n");
    // The same seed gives the same episodes.
    EvalResult again;
    std::ostringstream ignored;
    e.out = &ignored;
    ASSERT_TRUE(Evaluate(e, local_.get(), &again).ok());
    EXPECT_EQ(again.returns, result.returns);
  }
}

TEST_F(TrainTest, ContinuousLanderTrainsAndEvaluates) {
  TrainOptions o = Tiny("run");
  o.env.continuous = true;
  TrainResult r;
  ASSERT_TRUE(Train(o, local_.get(), nullptr, nullptr, &r).ok());
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &c).ok());
  EXPECT_EQ(c.tensors.count("log_std"), 1u);
  std::ostringstream out;
  EvalResult result;
  ASSERT_TRUE(Evaluate({.checkpoint = r.checkpoint_path, .episodes = 2, .record = "", .out = &out},
                       local_.get(), &result)
                  .ok());
  EXPECT_EQ(result.returns.size(), 2u);
}

// The guards of the library call, which the command line's own checks keep it from reaching:
// each refusal has its code and names its cause, and no episode is played.
TEST_F(TrainTest, EvalRefusesBadOptionsWithTheirCause) {
  TrainResult r;
  ASSERT_TRUE(Train(Tiny("run"), local_.get(), nullptr, nullptr, &r).ok());
  auto refusal = [&](const EvalOptions& e, StatusCode code) {
    std::ostringstream out;
    EvalOptions quiet = e;
    quiet.out = &out;
    EvalResult result;
    const Status s = Evaluate(quiet, local_.get(), &result);
    EXPECT_EQ(s.code(), code) << s.ToString();
    EXPECT_TRUE(result.returns.empty());
    EXPECT_EQ(out.str(), "");
    return s.message();
  };
  EXPECT_NE(refusal({.checkpoint = r.checkpoint_path, .episodes = 0}, StatusCode::kInvalidArgument)
                .find("--episodes must be >= 1"),
            std::string::npos);
  EXPECT_NE(refusal({.checkpoint = r.checkpoint_path, .episodes = 1, .temperature = 20},
                    StatusCode::kInvalidArgument)
                .find("temperature 20 outside [0.01, 10]"),
            std::string::npos);
  // A checkpoint whose stored eval temperature is out of range is the file's fault.
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint(r.checkpoint_path, &c).ok());
  c.header["fast"]["eval_temperature"] = 50.0;
  const std::string odd = (dir_ / "odd-temperature.bin").string();
  ASSERT_TRUE(WriteCheckpoint(odd, c).ok());
  const std::string message = refusal({.checkpoint = odd, .episodes = 1}, StatusCode::kDataLoss);
  EXPECT_NE(message.find("has an eval temperature 50 outside [0.01, 10]; give eval --temperature"),
            std::string::npos)
      << message;
  std::ostringstream played;
  EvalResult result;
  EXPECT_TRUE(Evaluate({.checkpoint = odd, .episodes = 1, .temperature = 0.5, .out = &played},
                       local_.get(), &result)
                  .ok())
      << "--temperature overrides the checkpoint's";
  EXPECT_EQ(result.returns.size(), 1u);
}

TEST_F(TrainTest, RejectsBadOptions) {
  TrainResult r;
  TrainOptions o = Tiny();
  o.preset = "slow";
  EXPECT_EQ(Train(o, local_.get(), nullptr, nullptr, &r).code(), StatusCode::kInvalidArgument);
  o = Tiny();
  o.preset = kPresetArticle;
  o.env.continuous = true;
  EXPECT_EQ(Train(o, local_.get(), nullptr, nullptr, &r).code(), StatusCode::kInvalidArgument);
  o = Tiny();
  o.env.gravity = 5;
  EXPECT_EQ(Train(o, local_.get(), nullptr, nullptr, &r).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace lander::trainer
