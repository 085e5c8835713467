// Copyright 2026 The Lunar Lander Service Authors.
//
// The training history: one row per finished episode and one per update. It answers "mean of
// the last 100 returns" for the stop rule, survives in checkpoints (so a resumed run's CSV and
// plot cover the whole run), and is written at the end as CSV plus a PNG plot drawn by
// gnuplot (pngcairo): returns per episode with their mean of 100 above, policy and value
// losses per update below, like the article's figure.
//
// Files in the output folder: episodes.csv, updates.csv, validations.csv (if any), training.gp (the
// gnuplot script, kept so the plot can be redrawn or restyled), training.png.
//
// Thread-safety: none; owned by the training thread.

#ifndef LANDER_TRAINER_HISTORY_H_
#define LANDER_TRAINER_HISTORY_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/sim/status.h"
#include "trainer/algorithm.h"

namespace lander::trainer {

struct EpisodeRow {
  int64_t episode = 0;    // 1-based
  int64_t env_steps = 0;  // total env steps when it finished (all envs)
  double episode_return = 0;
  int length = 0;
  double mean100 = 0;  // mean return of the last (up to) 100 episodes, this one included
};

struct UpdateRow {
  int64_t update = 0;  // 1-based
  int64_t env_steps = 0;
  int64_t episodes = 0;
  UpdateStats stats;
};

// What selection ranks policies by, a validation's as the final exam's: the mean of the
// deterministic and the sampled means.
inline double SelectionScore(double deterministic_mean, double sampled_mean) {
  return (deterministic_mean + sampled_mean) / 2;
}

// One validation of the policy during the selection phase (see TrainOptions::select_steps):
// its deterministic episodes and, if the run validates sampled episodes too, those.
struct ValidationRow {
  int64_t env_steps = 0;  // training env steps when the policy was validated
  int64_t updates = 0;
  double mean = 0;  // of the deterministic episodes
  double stddev = 0;
  double min = 0;
  int sampled_episodes = 0;  // 0: deterministic only, and the sampled fields are 0
  double sampled_mean = 0;
  double sampled_min = 0;
  int sampled_landed = 0;  // sampled episodes with a return >= 200
  // What selection ranks by: SelectionScore (the deterministic mean alone without sampled
  // episodes).
  double score() const { return sampled_episodes > 0 ? SelectionScore(mean, sampled_mean) : mean; }
};

class History {
 public:
  void AddEpisode(int64_t env_steps, const FinishedEpisode& episode);
  void AddUpdate(int64_t env_steps, const UpdateStats& stats);
  void AddValidation(const ValidationRow& row) { validations_.push_back(row); }

  const std::vector<EpisodeRow>& episodes() const { return episodes_; }
  const std::vector<UpdateRow>& updates() const { return updates_; }
  const std::vector<ValidationRow>& validations() const { return validations_; }
  // The highest validation score so far (the first of equals), or nullptr before the first.
  const ValidationRow* BestValidation() const;
  // The min(k, validations) highest-scored validations, best first; equals in the order they
  // were played (so the first is BestValidation()).
  std::vector<const ValidationRow*> BestValidations(int k) const;
  // Mean return of the last min(n, episodes) episodes; 0 with none.
  double MeanOfLast(int n) const;

  nlohmann::json ToJson() const;
  // DATA_LOSS if the JSON does not hold a history.
  Status FromJson(const nlohmann::json& j);

  // episodes.csv, updates.csv and (if there were validations) validations.csv in `dir`.
  Status WriteCsv(const std::string& dir) const;

 private:
  std::vector<EpisodeRow> episodes_;
  std::vector<UpdateRow> updates_;
  std::vector<ValidationRow> validations_;
};

// Writes training.gp next to the CSVs in `dir` and runs gnuplot on it to draw training.png.
// UNAVAILABLE if gnuplot cannot be run, INTERNAL if it fails.
Status PlotHistory(const std::string& dir, const std::string& title, double solved_threshold);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_HISTORY_H_
