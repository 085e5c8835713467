// Copyright 2026 The Lunar Lander Service Authors.
//
// VectorJournal keeps, for each env of a vector made with MakeRequest.journal, what a rebuild
// on another replica needs (lander.proto, EnvResume): the EpisodeStart bytes of its current
// episode, the actions sent to it since, and the last observation the client saw. Only
// acknowledged requests are recorded (a request the server refused changed nothing), so
// replaying the journal and then re-sending the unanswered requests is exact.
//
// Memory: everything is sized at construction (max_episode_steps actions per env), so
// recording a step does not allocate once each env's EpisodeStart string has its capacity.
//
// Thread-safety: none; owned by one RemoteVectorEnv.

#ifndef LANDER_CLIENT_JOURNAL_H_
#define LANDER_CLIENT_JOURNAL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/sim/status.h"
#include "server/sim/vector_env.h"

namespace lander {

class VectorJournal {
 public:
  explicit VectorJournal(const VectorEnvSpec& spec);

  // Records an acknowledged reset: the episode starts it carries and the observations.
  Status RecordReset(const v1::ResetResponse& reply);
  // Records an acknowledged step: its actions (those of envs whose episode began in this step
  // excluded, as EnvResume defines) and observations. INTERNAL for an episode start of an env
  // the vector does not have.
  Status RecordStep(const v1::StepRequest& request, const v1::StepResponse& reply);

  // True once a request has been acknowledged since the vector was made.
  bool touched() const { return touched_; }
  // True when every env has an episode start and no env has more actions than the episode
  // limit, i.e. Make with resume can rebuild the vector.
  bool CanResume() const;
  // Why CanResume is false, for logs.
  std::string WhyNotResumable() const;
  // Fills `out->resume` with one EnvResume per env (call only when CanResume).
  void FillResume(v1::MakeRequest* out) const;
  // Actions a rebuild replays, all envs.
  int64_t replay_steps() const;

 private:
  Status RecordStarts(const google::protobuf::RepeatedPtrField<v1::EpisodeStart>& starts);
  void AppendActions(const v1::StepRequest& request);

  const int num_envs_;
  const int max_steps_;
  const int width_;  // action values per step: 1 discrete, 2 continuous
  const bool continuous_;
  std::vector<std::string> starts_;
  std::vector<uint8_t> has_start_;
  std::vector<uint8_t> overflowed_;
  std::vector<int> counts_;                // actions recorded per env
  std::vector<int32_t> discrete_;          // num_envs x max_steps
  std::vector<float> continuous_actions_;  // num_envs x max_steps x 2
  std::vector<float> observations_;        // num_envs x 8
  bool touched_ = false;
};

}  // namespace lander

#endif  // LANDER_CLIENT_JOURNAL_H_
