// Copyright 2026 The Lunar Lander Service Authors.
//
// Fidelity to Gymnasium's own LunarLander-v3, replaying its recorded episodes (same options,
// seeds and actions). Everything the RNG decides must match exactly; the physics runs on
// Box2D 2.4.1 instead of Gymnasium's 2.3 snapshot, so observations are held to the tightest
// tolerances measured on it (docs/simulator.md, "Fidelity"), and drift after contacts is expected.

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>

#include "server/sim/tools/replay.h"

namespace lander {
namespace {

class FidelityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cases_ = std::make_unique<std::vector<CaseReplay>>();
    const Status s = ReplayReferenceFile(
        std::string(LANDER_TEST_DATA_DIR) + "/lunar_lander_v3_episodes.jsonl", cases_.get());
    ASSERT_TRUE(s.ok()) << s.ToString();
  }
  static void TearDownTestSuite() { cases_.reset(); }
  static std::unique_ptr<std::vector<CaseReplay>> cases_;
};

std::unique_ptr<std::vector<CaseReplay>> FidelityTest::cases_;

TEST_F(FidelityTest, CoversEveryRecordedVariant) {
  ASSERT_EQ(cases_->size(), 40u);
  for (const CaseReplay& c : *cases_) ASSERT_EQ(c.episodes.size(), 2u) << c.label;
}

TEST_F(FidelityTest, TerrainAndWindOffsetsMatchExactly) {
  for (const CaseReplay& c : *cases_) {
    for (size_t e = 0; e < c.episodes.size(); ++e) {
      EXPECT_TRUE(c.episodes[e].terrain_match)
          << c.label << " episode " << e << ": terrain differs by "
          << c.episodes[e].terrain_max_diff;
      EXPECT_TRUE(c.episodes[e].wind_match) << c.label << " episode " << e;
    }
  }
}

TEST_F(FidelityTest, ObservationsAgreeTightlyBeforeContact) {
  // Measured on Box2D 2.4.1: reset 2.34e-4 (the legs snapping onto their joint limits in the
  // internal step; the angular velocity carries it), steps 1-10 2.91e-5, rewards 1-10 4.76e-3.
  for (const CaseReplay& c : *cases_) {
    for (size_t e = 0; e < c.episodes.size(); ++e) {
      const EpisodeReplay& r = c.episodes[e];
      EXPECT_LE(r.reset_obs_diff, 2.5e-4) << c.label << " episode " << e;
      EXPECT_LE(r.max_obs_diff_10, 3.5e-5) << c.label << " episode " << e;
      EXPECT_LE(r.max_reward_diff_10, 5e-3) << c.label << " episode " << e;
      // The joint-limit solvers of 2.3 and 2.4.1 part ways at step 24 in every recorded case.
      EXPECT_GE(r.first_step_over_2e4, 24) << c.label << " episode " << e;
    }
  }
}

TEST_F(FidelityTest, RandomPolicyEpisodesMostlyEndWhenGymnasiumsDo) {
  // Random flights end in crashes within ~60-150 steps, before drift decides the outcome.
  int agree = 0, total = 0;
  for (const CaseReplay& c : *cases_) {
    if (c.label.find("random") == std::string::npos) continue;
    for (const EpisodeReplay& r : c.episodes) {
      ++total;
      agree += r.end_agrees;
    }
  }
  EXPECT_EQ(total, 20);
  // 14 since contacts get 900 velocity iterations (docs/simulator.md, "Coming to rest"), 16
  // with 180: these open-loop replays end in crashes, which is contact physics, so the count
  // moves with it (all 80 episodes: 25 agree with either setting).
  EXPECT_GE(agree, 14) << "measured: 14 of 20 end at the same step with the same kind";
}

}  // namespace
}  // namespace lander
