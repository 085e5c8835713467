// Copyright 2026 The Lunar Lander Service Authors.
//
// Gymnasium's heuristic over seeds 1000..1999 must score like it does on Gymnasium itself
// (tests/data/heuristic_returns_seeds_1000_1999.jsonl). Bands: ±10 discrete and ±5 continuous
// as the issue asks (about 3 and 4.5 standard errors); the wind and low-gravity variants are
// held to ±15 and ±5.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "server/sim/tools/heuristic_eval.h"

namespace lander {
namespace {

struct Reference {
  double mean = 0;
  double frac_ge_200 = 0;
};

Reference ReadReference(bool continuous, bool wind, double gravity) {
  std::ifstream in(std::string(LANDER_TEST_DATA_DIR) + "/heuristic_returns_seeds_1000_1999.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    const nlohmann::json r = nlohmann::json::parse(line);
    const nlohmann::json& o = r["options"];
    if (o.value("continuous", false) == continuous && o.value("enable_wind", false) == wind &&
        o.value("gravity", -10.0) == gravity) {
      return {r["mean"].get<double>(), r["frac_ge_200"].get<double>()};
    }
  }
  ADD_FAILURE() << "no reference line for these options";
  return {};
}

void ExpectWithin(bool continuous, bool wind, double gravity, double band) {
  EnvOptions options;
  options.continuous = continuous;
  options.enable_wind = wind;
  options.gravity = gravity;
  WorkerPool pool(0);
  const ReturnStats s = Summarize(RunHeuristicEpisodes(options, 1000, 2000, &pool));
  const Reference ref = ReadReference(continuous, wind, gravity);
  ASSERT_EQ(s.n, 1000);
  EXPECT_NEAR(s.mean, ref.mean, band);
  EXPECT_NEAR(s.frac_ge_200, ref.frac_ge_200, 0.03);
}

TEST(HeuristicStatsTest, DiscreteMeanWithin10OfGymnasium) { ExpectWithin(false, false, -10, 10); }
TEST(HeuristicStatsTest, ContinuousMeanWithin5OfGymnasium) { ExpectWithin(true, false, -10, 5); }
TEST(HeuristicStatsTest, WindMeanWithin15OfGymnasium) { ExpectWithin(false, true, -10, 15); }
TEST(HeuristicStatsTest, LowGravityMeanWithin5OfGymnasium) { ExpectWithin(false, false, -5, 5); }

}  // namespace
}  // namespace lander
