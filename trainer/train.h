// Copyright 2026 The Lunar Lander Service Authors.
//
// The training loop behind `lander-train train`: builds (or restores) the preset's algorithm,
// makes the envs, iterates until the budget is spent, the task is solved or a stop is
// requested, and keeps the history, metrics, log lines and checkpoints.
//
// Selection: a policy that has just met the solve rule (a mean over 100 *stochastic* episodes
// spread over many updates) is good on average but uneven from one update to the next; its
// deterministic return swings by +-25 between neighbouring updates. So once solved, the loop
// keeps training for select_steps env steps (longer where no validation meets
// select_until_score) and validates the policy every validate_every
// updates (Validate: one deterministic episode on each of validate_episodes envs and one
// sampled episode on each of validate_sampled_episodes more, the same seeds and sampling noise
// every time); the best-validated policy is written to best.bin, which is what `eval`
// should be given. checkpoint.bin is always the latest state (what --resume continues).
// Validation episodes are not training steps: they are counted apart.
//
// Final exam: a 64-episode validation score follows a policy's true quality only loosely, so
// the best-scored policy is often not the best lander of the phase. The exam_candidates
// best-validated policies wait in candidates/ (full checkpoints, replaced as better ones come);
// when the phase ends, each plays exam_episodes deterministic and as many sampled episodes on
// landers no validation met, and the one with the highest exam score (the mean of the two
// means, as a validation's) becomes best.bin; exam.csv has the marks. An interrupted run, or
// an exam an env error cuts short, keeps the best-validated policy in best.bin.
//
// Faults: an env error that a restart can cure (see IsRetryable) drops the iteration in
// progress (its steps and episodes are not counted), logs one line, bumps
// lander_trainer_env_failures_total, and re-makes the envs with exponential backoff (0.1 s
// doubling to 5 s) for up to retry_timeout_seconds. A stop request (Ctrl-C) is honoured
// between iterations and during backoff: the loop then saves a checkpoint and returns OK with
// `interrupted` set.
//
// Thread-safety: Train runs on the calling thread; `stop` may be set from a signal handler.

#ifndef LANDER_TRAINER_TRAIN_H_
#define LANDER_TRAINER_TRAIN_H_

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <string>

#include "server/sim/lunar_lander_spec.h"
#include "trainer/article.h"
#include "trainer/envs.h"
#include "trainer/history.h"
#include "trainer/metrics.h"
#include "trainer/ppo.h"

namespace lander::trainer {

inline constexpr char kPresetFast[] = "fast";
inline constexpr char kPresetArticle[] = "article";
inline constexpr char kCheckpointFileName[] = "checkpoint.bin";
inline constexpr char kBestCheckpointFileName[] = "best.bin";
// Updates between validations, by default; with the selection phase's default rollouts
// (kSelectionRolloutSteps) every 20,480 env steps discrete, 12,288 continuous. For the
// discrete lander validating twice as often picked no better policies (a 32-episode score is
// noisier than neighbouring policies differ) at twice the validation cost, a third of the
// run's wall-clock; the continuous lander's picks at half its cadence were worse on 2 seeds
// of 16. Measured, see docs/trainer.md, "Towards an agent that lands every time".
inline constexpr int kValidateEvery = 10;
inline constexpr int kValidateEveryContinuous = 3;
// The fast preset's selection phase, discrete (144 updates of 16 x 128 steps): policies
// keep improving well past 96 updates after the solve, and the weakest seeds need the most;
// measured, see docs/trainer.md, "Towards an agent that lands every time".
inline constexpr int64_t kFastSelectSteps = 294912;
// The continuous lander's: kSelectionLrCyclesContinuous cycles of the learning rate of that
// length each, 144 updates of 16 x 256 steps in all; docs/trainer.md, "A second cycle for the
// continuous lander".
inline constexpr int64_t kFastSelectStepsContinuous =
    kSelectionLrCyclesContinuous * kFastSelectSteps;

// The validation score the selection phase goes on for past select_steps (see
// TrainOptions::select_until_score), without anneal_over_selection: under it the kept policy
// is a weak lander by the trainer's own measure. Every tuning seed's best validation reached
// it within the phase, so it only lengthens runs whose policy has not recovered from a
// collapse; see docs/trainer.md, "Towards an agent that lands every time".
inline constexpr double kSelectUntilScore = 260;
// The bar with anneal_over_selection, where the extension trains the learning rate's cycles
// once more: the tuning seeds whose best validation of the phase stayed under it (discrete 6
// of 20, continuous 3) are the ones a further cycle makes better landers (among them every
// discrete one whose deterministic mean was under 260). Measured, see docs/trainer.md, "A
// second cycle where the first falls short".
inline constexpr double kSelectUntilScoreAnnealed = 270;

// Sampled validation episodes play other landers than the deterministic ones.
inline constexpr uint64_t kSampledValidationSeedOffset = 5000;
// The final exam's defaults: the three best-validated policies, 100 episodes of each mode;
// none for the continuous lander. Measured on tuning seeds 1-20 against picking by validation
// alone (discrete: better picks where validation missed; continuous: no better), see
// docs/trainer.md, "Towards an agent that lands every time".
inline constexpr int kExamCandidates = 3;
inline constexpr int kExamCandidatesContinuous = 0;
inline constexpr int kExamEpisodes = 100;
// Envs the exam plays its episodes on (each plays its share in turn): enough to amortise a
// step's round trip, few enough that the envs' longest share ends soon after the average.
inline constexpr int kExamEnvs = 20;
// The exam's landers: envs seeded validate_seed + kExamSeedOffset + i (sampled ones
// kSampledValidationSeedOffset further), clear of validation's and of `eval`'s default.
inline constexpr uint64_t kExamSeedOffset = 20000;
inline constexpr char kCandidatesDirName[] = "candidates";
inline constexpr char kExamCsvFileName[] = "exam.csv";

struct TrainOptions {
  std::string preset = kPresetFast;
  PpoConfig fast;
  ArticleConfig article;
  EnvOptions env;
  uint64_t seed = 1;
  // Budgets; < 0 takes the preset's default (fast: 1,000,000 steps and no episode cap;
  // article: 3,000 episodes and no step cap), 0 means no cap.
  int64_t max_env_steps = -1;
  int64_t max_episodes = -1;
  // Stop once the mean of the last 100 returns reaches the threshold (fast: >=, article: >,
  // as the article wrote it); at least 100 episodes must have finished.
  bool stop_when_solved = true;
  double solved_threshold = kRewardThreshold;
  // Env steps trained after the solve while validating (see the top of this file); < 0 takes
  // the default of the preset and variant (SelectSteps); 0 = no validation, stop at the solve.
  // Without stop_when_solved, validation runs from the solve to the end of the budget.
  int64_t select_steps = -1;
  // When select_steps are done (annealed: the policy they end with validated), if none has
  // scored at least this, the phase goes on, validating on schedule, for at most select_steps
  // more (and within the budget): with fast.anneal_over_selection it trains the phase's
  // learning-rate cycles once more, whole; without, until a validation meets the bar. 0 =
  // stop at select_steps; < 0 takes the default (SelectUntilScore); otherwise in [200, 400]:
  // a bar under the solve rule's 200 means nothing.
  double select_until_score = -1;
  // Updates between validations; < 0 takes the variant's default (ValidateEvery).
  int validate_every = -1;
  int validate_episodes = 32;  // envs (one deterministic episode each) per validation
  // Sampled episodes (envs seeded validate_seed + kSampledValidationSeedOffset + i) per
  // validation, scored with the deterministic ones (ValidationRow::score); 0 = none.
  int validate_sampled_episodes = 32;
  uint64_t validate_seed = 20000;
  // Best-validated policies that sit the final exam (see the top of this file); 0 or 1 = no
  // exam, best.bin is the best-validated policy; < 0 takes the variant's default
  // (ExamCandidates). Needs output_dir.
  int exam_candidates = -1;
  int exam_episodes = kExamEpisodes;  // of each mode, per candidate
  // Checkpoint, CSVs and plot go here; empty writes nothing.
  std::string output_dir;
  // Continue from this checkpoint: the preset, its settings, env options and seed come from
  // it; budgets count the whole run, resumed part included.
  std::string resume_from;
  int checkpoint_every = 25;  // iterations (updates) between checkpoints; 0 = only at the end
  int log_every = -1;         // episodes between "Epoch: ..." lines; < 0: 10 article, 100 fast
  double progress_every_seconds = 2.0;  // 0 = a progress line after every iteration
  bool plot = true;
  double retry_timeout_seconds = 300;
  std::ostream* out = nullptr;  // progress and epoch lines; null = std::cout
};

struct TrainResult {
  bool ran = false;  // the options were good and training began (final files were written)
  bool solved = false;
  bool interrupted = false;
  int64_t env_steps = 0;
  int64_t episodes = 0;
  int64_t updates = 0;
  int64_t env_failures = 0;
  EnvRecovery recovery;           // the envs' rebuilds (faults cured without env_failures)
  int64_t solved_at_episode = 0;  // 0 unless solved
  int64_t solved_at_env_steps = 0;
  double solved_at_wall_seconds = 0;  // run wall-clock (resumed parts included) at the solve
  double wall_seconds = 0;            // this process's share of the run
  int64_t validation_env_steps = 0;   // all validations and the exam, not in env_steps
  double mean100 = 0;
  std::string checkpoint_path;  // empty if nothing was written
  std::string best_path;        // best.bin, empty unless a validation wrote it
  int64_t kept_env_steps = 0;   // when best.bin's policy was validated; 0 without best.bin
  bool examined = false;        // a final exam chose best.bin's policy
  double exam_score = 0;        // its exam score, if examined
  History history;
};

// The selection phase's length for `options`: select_steps if >= 0, else the preset's default
// (fast: kFastSelectSteps, with env.continuous kFastSelectStepsContinuous; article: 0, it
// stops where the article does).
int64_t SelectSteps(const TrainOptions& options);
// The selection bar for `options`: select_until_score if >= 0, else with
// fast.anneal_over_selection kSelectUntilScoreAnnealed, without it kSelectUntilScore.
double SelectUntilScore(const TrainOptions& options);
// Updates between validations for `options`: validate_every if >= 1, else the variant's
// default (kValidateEvery, with env.continuous kValidateEveryContinuous).
int ValidateEvery(const TrainOptions& options);
// Final exam candidates for `options`: exam_candidates if >= 0, else the variant's default
// (kExamCandidates, with env.continuous kExamCandidatesContinuous).
int ExamCandidates(const TrainOptions& options);

// INVALID_ARGUMENT for bad options. Env errors that cannot be retried, or that outlast the
// retry timeout, are returned after a checkpoint has been saved.
Status Train(const TrainOptions& options, EnvFactory* envs, TrainerMetrics* metrics,
             const std::atomic<bool>* stop, TrainResult* result);

// The settings a checkpoint was trained with (preset, preset settings, env options, seed),
// for `--resume` and `eval`. Errors as ReadCheckpoint, or DATA_LOSS for a bad header.
Status SettingsFromCheckpoint(const Checkpoint& checkpoint, TrainOptions* options);

nlohmann::json EnvOptionsToJson(const EnvOptions& options);
EnvOptions EnvOptionsFromJson(const nlohmann::json& j);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_TRAIN_H_
