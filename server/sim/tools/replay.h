// Copyright 2026 The Lunar Lander Service Authors.
//
// Replays episodes recorded from Gymnasium's own LunarLander-v3 (the JSONL format of
// tests/data/lunar_lander_v3_episodes.jsonl) through this port, with the same options, seed and
// actions, and measures how far the two drift apart. Shared by `lander-sim replay` and the
// fidelity tests, so the figures in docs/simulator.md and the tests' assertions come from one
// computation.

#ifndef LANDER_SIM_TOOLS_REPLAY_H_
#define LANDER_SIM_TOOLS_REPLAY_H_

#include <string>
#include <vector>

#include "server/sim/lunar_lander_spec.h"
#include "server/sim/status.h"

namespace lander {

struct EpisodeReplay {
  bool terrain_match = false;  // all 11 heights within 1e-9
  double terrain_max_diff = 0.0;
  bool wind_match = true;        // wind/torque offsets after reset equal (true without wind)
  double reset_obs_diff = 0.0;   // max |ours - ref| over the 8 components
  double max_obs_diff_10 = 0.0;  // max over steps 1..10 and components
  double max_obs_diff_50 = 0.0;
  double max_obs_diff_all = 0.0;
  double max_reward_diff_10 = 0.0;
  int first_step_over_2e4 = -1;  // 1-based; -1 if never
  int steps = 0;                 // reference episode length
  int ref_end_step = 0;          // step at which the reference ended (= steps)
  bool ref_terminated = false, ref_truncated = false;
  int our_end_step = -1;  // first step at which ours ended; -1 if not within `steps`
  bool our_terminated = false, our_truncated = false;
  bool end_agrees = false;  // same step and same kind
  double ref_return = 0.0;
  double our_return = 0.0;  // our rewards summed up to our end (or over all `steps`)
};

struct CaseReplay {
  std::string label;  // e.g. "seed 0 heuristic continuous wind"
  EnvOptions options;
  std::vector<EpisodeReplay> episodes;
};

// Reads and replays every case of `path`. DATA_LOSS / NOT_FOUND on unreadable input.
Status ReplayReferenceFile(const std::string& path, std::vector<CaseReplay>* out);

}  // namespace lander

#endif  // LANDER_SIM_TOOLS_REPLAY_H_
