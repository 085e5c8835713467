// Copyright 2026 The Lunar Lander Service Authors.
//
// Frames against Gymnasium's own rgb_array frames (tests/data/frames, made with
// render_mode="rgb_array": reset, render, 30 heuristic steps, render, 30 more, render). Our
// physics is Box2D 2.4.1, theirs the 2.3 snapshot, so only the reset frame is held to envpool's
// bar (mean absolute difference < 20 per channel, plus a tight regression bound); later frames,
// where the lander and its particles drift a little, are reported and held to a looser bound.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/render/frame_renderer.h"
#include "server/render/png_codec.h"
#include "server/sim/heuristic.h"
#include "server/sim/lunar_lander.h"

namespace lander::render {
namespace {

const std::string kFrames = std::string(LANDER_TEST_DATA_DIR) + "/frames";

struct Reference {
  std::string file;
  uint64_t seed;
  int steps;
};

std::vector<Reference> LoadIndex() {
  std::ifstream in(kFrames + "/index.json");
  const nlohmann::json index = nlohmann::json::parse(in);
  std::vector<Reference> refs;
  for (const auto& e : index) {
    refs.push_back({e.at("file").get<std::string>(), e.at("seed").get<uint64_t>(),
                    e.at("steps_after_reset").get<int>()});
  }
  return refs;
}

double MeanAbsDiff(const RgbFrame& a, const RgbFrame& b) {
  double sum = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) sum += std::abs(int{a.pixels[i]} - b.pixels[i]);
  return sum / static_cast<double>(a.pixels.size());
}

// Replays each seed with the heuristic, rendering (and so ageing particles) exactly at the
// steps Gymnasium rendered, and compares.
std::map<std::string, double> DiffsAgainstReference() {
  std::map<uint64_t, std::vector<Reference>> by_seed;
  for (const Reference& r : LoadIndex()) by_seed[r.seed].push_back(r);
  std::map<std::string, double> diffs;
  FrameRenderer renderer;
  for (auto& [seed, refs] : by_seed) {
    std::sort(refs.begin(), refs.end(),
              [](const Reference& a, const Reference& b) { return a.steps < b.steps; });
    EnvOptions options;
    options.render = true;
    LunarLander env(options);
    Observation obs = env.Reset(seed);
    int steps = 0;
    for (const Reference& ref : refs) {
      for (; steps < ref.steps; ++steps) {
        StepResult result;
        EXPECT_TRUE(env.StepDiscrete(HeuristicDiscreteAction(obs), &result).ok());
        obs = result.observation;
      }
      RgbFrame ours, theirs;
      EXPECT_TRUE(renderer.Render(&env, &ours).ok());
      const Status read = ReadPngFile(kFrames + "/" + ref.file, &theirs);
      EXPECT_TRUE(read.ok()) << read.ToString();
      EXPECT_EQ(theirs.width, ours.width);
      EXPECT_EQ(theirs.height, ours.height);
      if (theirs.pixels.size() != ours.pixels.size()) continue;
      diffs[ref.file] = MeanAbsDiff(ours, theirs);
      if (const char* dir = std::getenv("LANDER_RENDER_DUMP_DIR")) {
        EXPECT_TRUE(WritePngFile(std::string(dir) + "/ours_" + ref.file, ours).ok());
      }
    }
  }
  return diffs;
}

TEST(FrameFidelityTest, MatchesGymnasiumFrames) {
  const std::vector<Reference> refs = LoadIndex();
  ASSERT_EQ(refs.size(), 9u);
  const std::map<std::string, double> diffs = DiffsAgainstReference();
  ASSERT_EQ(diffs.size(), refs.size());
  for (const Reference& ref : refs) {
    const double diff = diffs.at(ref.file);
    std::printf("mean |ours - gymnasium| %s (seed %llu, step %d): %.3f\n", ref.file.c_str(),
                static_cast<unsigned long long>(ref.seed), ref.steps, diff);
    ::testing::Test::RecordProperty(ref.file, std::to_string(diff));
    if (ref.steps == 0) {
      EXPECT_LT(diff, 20.0) << ref.file << ": envpool's bar for the reset frame";
      // Measured 0.04-0.06 (only anti-aliased edge pixels differ); a frame without the lander
      // would be about 0.6 above that.
      EXPECT_LT(diff, 0.2) << ref.file << ": regression bound for the reset frame";
    } else {
      // Measured 0.06-0.50: the lander and its particles drift a little (Box2D 2.4.1 against
      // Gymnasium's 2.3); losing the terrain would cost tens.
      EXPECT_LT(diff, 1.5) << ref.file;
    }
  }
}

}  // namespace
}  // namespace lander::render
