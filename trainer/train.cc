// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/train.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <thread>

#include "server/sim/quoted.h"
#include "trainer/evaluate.h"
#include "trainer/state_io.h"

namespace lander::trainer {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Env seeds of the g-th set of envs of a run: the first gets `seed` (env i: seed + i); sets
// made after a fault or a resume get fresh streams far from the first set's.
uint64_t ResetSeed(uint64_t seed, int64_t generation) {
  return seed + static_cast<uint64_t>(generation) * 100003u;
}

std::unique_ptr<Algorithm> MakeAlgorithm(const TrainOptions& o) {
  if (o.preset == kPresetArticle) return std::make_unique<ArticlePpo>(o.article, o.seed);
  return std::make_unique<FastPpo>(o.fast, o.env.continuous, o.seed);
}

// INVALID_ARGUMENT for options no preset can train with.
Status CheckOptions(const TrainOptions& o) {
  if (o.preset != kPresetFast && o.preset != kPresetArticle) {
    return Status::InvalidArgument("unknown preset " + Quoted(o.preset) + " (fast or article)");
  }
  if (o.preset == kPresetFast) LANDER_RETURN_IF_ERROR(ValidatePpoConfig(o.fast));
  if (o.preset == kPresetArticle && o.env.continuous) {
    return Status::InvalidArgument(
        "the article preset has a softmax policy over the 4 discrete actions; use the fast "
        "preset for --continuous");
  }
  LANDER_RETURN_IF_ERROR(ValidateOptions(o.env));
  if (o.validate_every == 0) return Status::InvalidArgument("--validate-every must be >= 1");
  if (o.select_until_score > 0 && !(o.select_until_score >= 200 && o.select_until_score <= 400)) {
    return Status::InvalidArgument("--select-until-score must be 0 (off) or in [200, 400]");
  }
  if (o.validate_episodes < 1 || o.validate_episodes > 1024) {
    return Status::InvalidArgument("--validate-episodes must be in [1, 1024]");
  }
  if (o.validate_sampled_episodes < 0 || o.validate_sampled_episodes > 1024) {
    return Status::InvalidArgument("--validate-sampled must be in [0, 1024]");
  }
  if (o.exam_candidates > 16) {
    return Status::InvalidArgument("--exam-candidates must be in [0, 16] (0 = no final exam)");
  }
  if (o.exam_episodes < 1 || o.exam_episodes > 1000) {
    return Status::InvalidArgument("--exam-episodes must be in [1, 1000]");
  }
  return Status::Ok();
}

// Sleeps up to `seconds`, waking early for a stop request.
void SleepUnlessStopped(double seconds, const std::atomic<bool>* stop) {
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < until) {
    if (stop != nullptr && stop->load()) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string FormatRate(double steps_per_second) {
  char buf[32];
  if (steps_per_second >= 1000) {
    std::snprintf(buf, sizeof(buf), "%.1fk", steps_per_second / 1000);
  } else {
    std::snprintf(buf, sizeof(buf), "%.0f", steps_per_second);
  }
  return buf;
}

// One candidate's marks in the final exam.
struct ExamMark {
  int64_t env_steps = 0;  // when the candidate was validated
  int64_t updates = 0;
  double validation_score = 0;
  int episodes = 0;  // of each mode
  ValidationResult deterministic, sampled;
  double score() const { return SelectionScore(deterministic.mean, sampled.mean); }
};

// exam.csv: one row per candidate in the order examined (best-validated first).
Status WriteExamCsv(const std::string& dir, const std::vector<ExamMark>& marks, size_t kept) {
  const std::string path = (std::filesystem::path(dir) / kExamCsvFileName).string();
  std::ofstream csv(path);
  csv << "env_steps,updates,validation_score,episodes,mean,min,landed,sampled_mean,sampled_min,"
         "sampled_landed,score,kept\n";
  for (size_t i = 0; i < marks.size(); ++i) {
    const ExamMark& m = marks[i];
    csv << m.env_steps << ',' << m.updates << ',' << m.validation_score << ',' << m.episodes << ','
        << m.deterministic.mean << ',' << m.deterministic.min << ',' << m.deterministic.landed
        << ',' << m.sampled.mean << ',' << m.sampled.min << ',' << m.sampled.landed << ','
        << m.score() << ',' << (i == kept ? 1 : 0) << '\n';
  }
  csv.close();
  if (!csv) return Status::Internal("cannot write " + path);
  return Status::Ok();
}

}  // namespace

nlohmann::json EnvOptionsToJson(const EnvOptions& e) {
  return {{"continuous", e.continuous},
          {"gravity", e.gravity},
          {"enable_wind", e.enable_wind},
          {"wind_power", e.wind_power},
          {"turbulence_power", e.turbulence_power},
          {"max_episode_steps", e.max_episode_steps}};
}

EnvOptions EnvOptionsFromJson(const nlohmann::json& j) {
  EnvOptions e;
  e.continuous = j.value("continuous", e.continuous);
  e.gravity = j.value("gravity", e.gravity);
  e.enable_wind = j.value("enable_wind", e.enable_wind);
  e.wind_power = j.value("wind_power", e.wind_power);
  e.turbulence_power = j.value("turbulence_power", e.turbulence_power);
  e.max_episode_steps = j.value("max_episode_steps", e.max_episode_steps);
  return e;
}

Status SettingsFromCheckpoint(const Checkpoint& checkpoint, TrainOptions* options) {
  const nlohmann::json& h = checkpoint.header;
  try {
    options->preset = h.at("preset").get<std::string>();
    options->fast = h.at("fast").get<PpoConfig>();
    options->article = h.at("article").get<ArticleConfig>();
    options->env = EnvOptionsFromJson(h.at("env"));
    options->seed = h.at("seed").get<uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss(std::string("checkpoint header lacks its training settings: ") +
                            e.what());
  }
  return Status::Ok();
}

int64_t SelectSteps(const TrainOptions& options) {
  if (options.select_steps >= 0) return options.select_steps;
  if (options.preset == kPresetArticle) return 0;
  return options.env.continuous ? kFastSelectStepsContinuous : kFastSelectSteps;
}

double SelectUntilScore(const TrainOptions& options) {
  if (options.select_until_score >= 0) return options.select_until_score;
  return options.fast.anneal_over_selection ? kSelectUntilScoreAnnealed : kSelectUntilScore;
}

int ValidateEvery(const TrainOptions& options) {
  if (options.validate_every >= 1) return options.validate_every;
  return options.env.continuous ? kValidateEveryContinuous : kValidateEvery;
}

int ExamCandidates(const TrainOptions& options) {
  if (options.exam_candidates >= 0) return options.exam_candidates;
  return options.env.continuous ? kExamCandidatesContinuous : kExamCandidates;
}

namespace {

// One call of Train: the state its phases share, and one method per phase. The loop (Run)
// reads as the phases in order: make envs if there are none, one iteration, its bookkeeping,
// validation, progress and checkpoints; then the final files. Not thread-safe (one run, the
// calling thread); `stop_` is only read.
class TrainingRun {
 public:
  TrainingRun(const TrainOptions& options, EnvFactory* envs, TrainerMetrics* metrics,
              const std::atomic<bool>* stop, TrainResult* result)
      : o_(options),
        out_(options.out != nullptr ? *options.out : std::cout),
        envs_(envs),
        metrics_(metrics),
        stop_(stop),
        result_(result),
        history_(result->history) {}

  // Resume (if asked), check the options, resolve the preset's defaults, build the algorithm,
  // bring metrics and the output folder in line. Nothing is trained or written yet.
  Status Prepare();
  // Trains until the budget or selection phase is spent, a stop request, or a fatal env error,
  // then writes the final files. Returns that fatal error (or a final checkpoint's), else OK.
  Status Run();

 private:
  bool StopRequested() const { return stop_ != nullptr && stop_->load(); }

  // Prepare's parts.
  // DATA_LOSS for a checkpoint whose state does not read back (RestoreStateFrom throws).
  Status RestoreFrom(const Checkpoint& resumed);
  Status RestoreStateFrom(const Checkpoint& resumed);
  Status PrepareOutput();

  // Envs: (re-)makes and resets them, backing off while the server is unreachable. Sets
  // failure_ for an error retrying cannot cure or one that outlasts the retry timeout; leaves
  // env_ null if a stop request came during the backoff.
  void MakeEnvsWithBackoff();
  // Copies the env factory's rebuild totals into the result and the metrics.
  void NoteRecovery();
  // One Iterate. False if it failed: a retryable failure drops the envs (the loop re-makes
  // them) and the partial rollout; any other also sets failure_.
  bool Iterate(IterationResult* r, double* steps_per_second);
  // The iteration's bookkeeping: counters, history, metrics, epoch lines, the solve.
  void Record(const IterationResult& r, double steps_per_second);
  void RecordEpisode(const FinishedEpisode& e, int64_t steps_before);

  // The solve rule: >= 100 episodes and a mean of the last 100 >= threshold (article: >).
  bool SolvedNow() const;
  // The budget, or the selection phase that follows the solve, is spent.
  bool Finished() const;
  // Env steps trained since the solve, or -1 without a solve that ends a phase (not solved
  // yet, or stop_when_solved off).
  int64_t StepsSinceSolve() const;
  // The selection phase may end: no bar is set, or the best validation meets it (or
  // validation is off, so nothing could meet it).
  bool GoodEnoughToStop() const;
  // Once select_steps are done (annealed: the policy they end with validated): whether the phase
  // goes on for the bar; says so once.
  void DecideExtension();
  // The fast preset's PpoConfig::anneal_over_selection.
  bool AnnealsOverSelection() const { return !article_ && o_.fast.anneal_over_selection; }
  // The fraction of the budget spent, for the learning-rate schedule.
  double BudgetFraction() const;
  // The fraction of the selection phase's first learning-rate cycle done (-1 before the
  // solve, or without a phase that ends at select_steps), for the entropy and rollout
  // schedules; from counters a checkpoint carries. Its later cycles restart the learning
  // rate only: the entropy coefficient stays at its end value.
  double SelectionFraction() const;
  // The selection phase's env steps as they will be trained (solved): select_steps_, or what
  // the budget leaves after the solve if less, so the schedules over the phase end with it.
  int64_t SelectionLength() const;
  // The learning-rate cycles over the selection phase: PpoConfig::selection_lr_cycles with
  // anneal_over_selection, else 1 (the phase).
  int LrCycles() const { return AnnealsOverSelection() ? o_.fast.selection_lr_cycles : 1; }
  // The env steps of one of them.
  double CycleLength() const;
  // An annealed extension's env steps as they will be trained: select_steps_, or what the
  // budget leaves after the phase if less.
  int64_t ExtensionLength() const;

  // Selection: from the solve on, validates at once, every validate_every updates and at the
  // very end. A failed validation costs the run its score, not its training.
  void MaybeValidate();
  Status ValidateAndKeepBest();
  // `episodes` episodes of `agent` on `envs` envs made for the purpose, seeded from `seed`.
  Status ValidateOn(ActorCritic& agent, int envs, int episodes, uint64_t seed, bool deterministic,
                    ValidationResult* v);
  // Deterministic episodes from `seed`, then (unless sampled_episodes is 0) sampled ones on
  // landers of their own (kSampledValidationSeedOffset further), each mode on
  // min(its episodes, max_envs) envs: a validation, or one candidate's exam.
  Status ValidateBothModes(ActorCritic& agent, int deterministic_episodes, int sampled_episodes,
                           int max_envs, uint64_t seed, ValidationResult* deterministic,
                           ValidationResult* sampled);

  // The final exam (see the top of train.h).
  bool ExamOn() const { return exam_candidates_ >= 2 && !o_.output_dir.empty(); }
  std::string OutputPath(const std::string& name) const;
  std::string CandidatePath(int64_t env_steps) const;
  // Whether the latest validation's policy is among the exam_candidates best so far.
  bool IsCandidate() const;
  // Writes `state` (the latest validation's) to candidates/ and drops the candidate it
  // displaced. A file not written is only warned about.
  void KeepCandidate(const Checkpoint& state);
  // Examines the candidates and makes the winner best.bin. A stop request or an error ends
  // it early (warned about), leaving best.bin the best-validated policy.
  void FinalExam();
  Status Examine(const ValidationRow& candidate, Checkpoint* policy, ExamMark* mark);

  // The whole state (settings, counters, history, the algorithm's tensors): what every
  // checkpoint file holds.
  Checkpoint Snapshot();
  // Checkpoints: `path` empty writes nothing. SaveTo takes a snapshot; WriteState writes one
  // already taken, so that a policy written to two files is serialised once.
  Status SaveTo(const std::string& path);
  Status WriteState(const std::string& path, const Checkpoint& state);
  void MaybeCheckpoint();
  void ProgressLine(double steps_per_second);
  // The final files: progress line, checkpoint, CSVs, plot; fills the result's totals.
  Status Finish();

  TrainOptions o_;  // as asked, or as the resumed checkpoint says
  std::ostream& out_;
  EnvFactory* const envs_;
  TrainerMetrics* const metrics_;  // may be null
  const std::atomic<bool>* const stop_;
  TrainResult* const result_;
  History& history_;

  // The preset's defaults, resolved.
  bool article_ = false;
  int64_t max_steps_ = 0, max_episodes_ = 0, select_steps_ = 0;
  double select_until_score_ = 0;
  int validate_every_ = 0;
  int exam_candidates_ = 0;
  int log_every_ = 0;

  std::unique_ptr<Algorithm> algorithm_;
  int64_t env_steps_ = 0, updates_ = 0, iterations_ = 0;
  int64_t generation_ = 0;    // sets of envs made so far, resumed runs included
  double previous_wall_ = 0;  // wall-clock of the resumed parts

  std::unique_ptr<VectorEnv> env_;
  VectorStep first_;
  Status failure_;  // a fatal error, returned after the final checkpoint

  Clock::time_point start_, last_progress_;
  UpdateStats last_update_;
  bool have_update_ = false;

  // Updates at the last validation try on schedule, whether or not it worked (a resumed run
  // carries on its schedule), and at the last try of any kind; -1: none yet.
  int64_t last_validation_attempt_ = -1;
  int64_t last_attempt_updates_ = -1;
  bool validation_off_ = false;  // after an error retrying cannot cure
  // The phase goes on past select_steps for the bar (DecideExtension); checkpoints carry it.
  bool extended_ = false;
};

Status TrainingRun::Prepare() {
  Checkpoint resumed;
  if (!o_.resume_from.empty()) {
    LANDER_RETURN_IF_ERROR(ReadCheckpoint(o_.resume_from, &resumed));
    LANDER_RETURN_IF_ERROR(SettingsFromCheckpoint(resumed, &o_));
  }
  LANDER_RETURN_IF_ERROR(CheckOptions(o_));
  article_ = o_.preset == kPresetArticle;
  max_steps_ = o_.max_env_steps >= 0 ? o_.max_env_steps : (article_ ? 0 : 1000000);
  max_episodes_ = o_.max_episodes >= 0 ? o_.max_episodes : (article_ ? 3000 : 0);
  log_every_ = o_.log_every >= 0 ? o_.log_every : (article_ ? 10 : 100);
  select_steps_ = SelectSteps(o_);
  select_until_score_ = SelectUntilScore(o_);
  validate_every_ = ValidateEvery(o_);
  exam_candidates_ = ExamCandidates(o_);

  algorithm_ = MakeAlgorithm(o_);
  if (!o_.resume_from.empty()) LANDER_RETURN_IF_ERROR(RestoreFrom(resumed));
  if (metrics_ != nullptr) {
    metrics_->Restore(env_steps_, static_cast<int64_t>(history_.episodes().size()), updates_);
    if (result_->solved) metrics_->OnSolved();
  }
  if (!history_.validations().empty()) {
    last_validation_attempt_ = history_.validations().back().updates;
    last_attempt_updates_ = last_validation_attempt_;
  }
  return PrepareOutput();
}

// The algorithm's state, the counters, the solve and the history of a resumed run.
Status TrainingRun::RestoreFrom(const Checkpoint& resumed) {
  try {
    return RestoreStateFrom(resumed);
  } catch (const nlohmann::json::exception& e) {
    return Status::DataLoss("checkpoint " + o_.resume_from +
                            ": its training state does not read back: " + e.what());
  }
}

Status TrainingRun::RestoreStateFrom(const Checkpoint& resumed) {
  LANDER_RETURN_IF_ERROR(algorithm_->Restore(resumed));
  const nlohmann::json& counters = resumed.header.at("counters");
  env_steps_ = counters.value("env_steps", int64_t{0});
  updates_ = counters.value("updates", int64_t{0});
  generation_ = counters.value("generation", int64_t{0});
  previous_wall_ = counters.value("wall_seconds", 0.0);
  result_->solved_at_episode = counters.value("solved_at_episode", int64_t{0});
  result_->solved_at_env_steps = counters.value("solved_at_env_steps", int64_t{0});
  result_->solved_at_wall_seconds = counters.value("solved_at_wall_seconds", 0.0);
  result_->solved = result_->solved_at_episode > 0;
  result_->validation_env_steps = counters.value("validation_env_steps", int64_t{0});
  extended_ = counters.value("selection_extended", false);
  LANDER_RETURN_IF_ERROR(history_.FromJson(resumed.header.at("history")));
  spdlog::info("resuming {} from {}: {} episodes, {} env steps, {} updates", o_.preset,
               o_.resume_from, history_.episodes().size(), env_steps_, updates_);
  return Status::Ok();
}

// Creates the output folder and names checkpoint.bin (and best.bin, if a resumed run has one).
Status TrainingRun::PrepareOutput() {
  if (o_.output_dir.empty()) return Status::Ok();
  std::error_code ec;
  std::filesystem::create_directories(o_.output_dir, ec);
  if (ec) return Status::Internal("cannot create " + o_.output_dir + ": " + ec.message());
  result_->checkpoint_path = (std::filesystem::path(o_.output_dir) / kCheckpointFileName).string();
  if (const ValidationRow* best = history_.BestValidation()) {
    result_->best_path = OutputPath(kBestCheckpointFileName);
    result_->kept_env_steps = best->env_steps;
  }
  return Status::Ok();
}

Status TrainingRun::Run() {
  result_->ran = true;
  start_ = Clock::now();
  last_progress_ = start_;
  while (true) {
    result_->wall_seconds = SecondsSince(start_);
    if (StopRequested()) {
      result_->interrupted = true;
      break;
    }
    if (Finished()) break;
    if (env_ == nullptr) {
      MakeEnvsWithBackoff();
      if (!failure_.ok()) break;
      if (env_ == nullptr) continue;  // stopped while backing off
      ++generation_;
      algorithm_->Begin(first_);
    }
    algorithm_->set_progress(BudgetFraction());
    algorithm_->set_selection_progress(SelectionFraction());
    IterationResult r;
    double steps_per_second = 0;
    if (!Iterate(&r, &steps_per_second)) {
      if (!failure_.ok()) break;
      continue;
    }
    Record(r, steps_per_second);
    MaybeValidate();
    DecideExtension();
    if (SecondsSince(last_progress_) >= o_.progress_every_seconds) {
      ProgressLine(steps_per_second);
      last_progress_ = Clock::now();
    }
    MaybeCheckpoint();
  }
  return Finish();
}

void TrainingRun::MakeEnvsWithBackoff() {
  double backoff = 0.1;
  const Clock::time_point first_attempt = Clock::now();
  bool announced = false;
  while (true) {
    Status s = envs_->Make(o_.env, algorithm_->num_envs(), &env_);
    if (s.ok()) {
      ResetArgs reset;
      reset.seed = ResetSeed(o_.seed, generation_);
      s = env_->Reset(reset, &first_);
    }
    if (s.ok()) return;
    env_.reset();
    if (!IsRetryable(s)) {
      failure_ = s;
      return;
    }
    if (SecondsSince(first_attempt) > o_.retry_timeout_seconds) {
      failure_ =
          Status::Unavailable("gave up making envs on " + envs_->Describe() + " after " +
                              std::to_string(o_.retry_timeout_seconds) + " s: " + s.ToString());
      return;
    }
    if (!announced && generation_ == 0 && iterations_ == 0) {
      spdlog::warn("cannot make envs on {} ({}); retrying with backoff for up to {} s",
                   envs_->Describe(), s.ToString(), o_.retry_timeout_seconds);
    }
    announced = true;
    SleepUnlessStopped(backoff, stop_);
    if (StopRequested()) return;
    backoff = std::min(backoff * 2, 5.0);
  }
}

void TrainingRun::NoteRecovery() {
  const EnvRecovery now = envs_->Recovery();
  if (now.failures > result_->recovery.failures) {
    spdlog::warn("{} env fault(s) a rebuild could not cure so far (see the env failure lines)",
                 now.failures);
  }
  result_->recovery = now;
  if (metrics_ != nullptr) metrics_->OnRecovery(now);
}

bool TrainingRun::Iterate(IterationResult* r, double* steps_per_second) {
  const Clock::time_point iteration_start = Clock::now();
  const Status s = algorithm_->Iterate(env_.get(), r);
  NoteRecovery();
  if (!s.ok()) {
    env_.reset();
    if (!IsRetryable(s)) {
      failure_ = s;
      return false;
    }
    ++result_->env_failures;
    if (metrics_ != nullptr) metrics_->OnEnvFailure();
    spdlog::warn(
        "env failure on {} ({}): discarded the partial {} of {} env steps; re-making "
        "the envs with backoff",
        envs_->Describe(), s.ToString(), article_ ? "episode" : "rollout", r->env_steps);
    return false;
  }
  ++iterations_;
  const double seconds = SecondsSince(iteration_start);
  *steps_per_second = seconds > 0 ? static_cast<double>(r->env_steps) / seconds : 0;
  return true;
}

void TrainingRun::Record(const IterationResult& r, double steps_per_second) {
  const int64_t steps_before = env_steps_;
  env_steps_ += r.env_steps;
  if (metrics_ != nullptr) metrics_->OnIteration(r.env_steps, steps_per_second);
  for (const FinishedEpisode& e : r.episodes) RecordEpisode(e, steps_before);
  if (r.updated) {
    ++updates_;
    last_update_ = r.update;
    have_update_ = true;
    history_.AddUpdate(env_steps_, r.update);
    if (metrics_ != nullptr) metrics_->OnUpdate(r.update);
  }
}

// One finished episode: history, metrics, the "Epoch:" line, and the solve it may complete.
void TrainingRun::RecordEpisode(const FinishedEpisode& e, int64_t steps_before) {
  history_.AddEpisode(steps_before + e.iteration_steps, e);
  const EpisodeRow& row = history_.episodes().back();
  if (metrics_ != nullptr) metrics_->OnEpisode(row.episode_return, row.mean100);
  if (log_every_ > 0 && row.episode % log_every_ == 0) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "Epoch: %lld, Reward: %.1f, Mean of last 100: %.1f",
                  static_cast<long long>(row.episode), row.episode_return, row.mean100);
    out_ << buf << std::endl;
  }
  if (!result_->solved && SolvedNow()) {
    result_->solved = true;
    result_->solved_at_episode = row.episode;
    result_->solved_at_env_steps = row.env_steps;
    result_->solved_at_wall_seconds = previous_wall_ + SecondsSince(start_);
    if (metrics_ != nullptr) metrics_->OnSolved();
  }
}

bool TrainingRun::SolvedNow() const {
  if (history_.episodes().size() < 100) return false;
  const double mean = history_.MeanOfLast(100);
  return article_ ? mean > o_.solved_threshold : mean >= o_.solved_threshold;
}

bool TrainingRun::Finished() const {
  const int64_t selected = StepsSinceSolve();
  if (selected >= select_steps_) {
    if (selected >= 2 * select_steps_) return true;
    // Annealed, an extension runs whole, so that its last cycle ends with the rate at 0;
    // otherwise it ends as soon as a validation meets the bar.
    if (AnnealsOverSelection() ? !extended_ : GoodEnoughToStop()) return true;
  }
  if (max_steps_ > 0 && env_steps_ >= max_steps_) return true;
  return max_episodes_ > 0 && static_cast<int64_t>(history_.episodes().size()) >= max_episodes_;
}

int64_t TrainingRun::StepsSinceSolve() const {
  if (!o_.stop_when_solved || !result_->solved) return -1;
  return env_steps_ - result_->solved_at_env_steps;
}

bool TrainingRun::GoodEnoughToStop() const {
  if (select_until_score_ == 0 || select_steps_ <= 0 || validation_off_) return true;
  const ValidationRow* best = history_.BestValidation();
  return best != nullptr && best->score() >= select_until_score_;
}

// Called after MaybeValidate: at the update that ends the phase, Finished() holds until an
// annealed extension is decided here, so that update's policy has been validated first.
void TrainingRun::DecideExtension() {
  const int64_t selected = StepsSinceSolve();
  if (extended_ || selected < select_steps_ || selected >= 2 * select_steps_ ||
      GoodEnoughToStop() || (max_steps_ > 0 && env_steps_ >= max_steps_)) {
    return;
  }
  extended_ = true;
  const ValidationRow* best = history_.BestValidation();
  char buf[240];
  std::snprintf(
      buf, sizeof(buf), "Selection phase extended: the best validation scored %.1f, under %.1f; %s",
      best != nullptr ? best->score() : 0.0, select_until_score_,
      AnnealsOverSelection() ? "training the phase's learning-rate schedule once more"
                             : "training on until one reaches it, for at most as long again");
  out_ << buf << std::endl;
}

double TrainingRun::BudgetFraction() const {
  double fraction = 0;
  if (max_steps_ > 0) {
    fraction = static_cast<double>(env_steps_) / static_cast<double>(max_steps_);
  }
  if (AnnealsOverSelection() && result_->solved && o_.stop_when_solved && select_steps_ > 0 &&
      max_steps_ > 0) {
    // From where the budget's schedule stood at the solve down to 0 at the end of each cycle
    // (PpoConfig::selection_lr_cycles), the last one ending with the phase; an extension
    // repeats the phase's cycles over its own length.
    const double at_solve = std::min(
        1.0, static_cast<double>(result_->solved_at_env_steps) / static_cast<double>(max_steps_));
    const int64_t selected = env_steps_ - result_->solved_at_env_steps;
    const bool in_extension = extended_ && selected >= select_steps_;
    const double since = static_cast<double>(in_extension ? selected - select_steps_ : selected);
    const double cycle =
        in_extension ? static_cast<double>(ExtensionLength()) / LrCycles() : CycleLength();
    const double last = static_cast<double>(LrCycles() - 1);
    const double index = std::min(std::floor(since / cycle), last);
    const double done = std::min(1.0, (since - index * cycle) / cycle);
    return at_solve + (1 - at_solve) * done;
  }
  if (max_episodes_ > 0) {
    fraction = std::max(fraction, static_cast<double>(history_.episodes().size()) /
                                      static_cast<double>(max_episodes_));
  }
  return fraction;
}

double TrainingRun::SelectionFraction() const {
  const int64_t since = StepsSinceSolve();
  if (since < 0 || select_steps_ <= 0) return -1;
  return std::min(1.0, static_cast<double>(since) / CycleLength());
}

double TrainingRun::CycleLength() const {
  return static_cast<double>(SelectionLength()) / LrCycles();
}

int64_t TrainingRun::SelectionLength() const {
  if (max_steps_ <= 0) return select_steps_;
  return std::clamp<int64_t>(max_steps_ - result_->solved_at_env_steps, 1, select_steps_);
}

int64_t TrainingRun::ExtensionLength() const {
  if (max_steps_ <= 0) return select_steps_;
  return std::clamp<int64_t>(max_steps_ - result_->solved_at_env_steps - select_steps_, 1,
                             select_steps_);
}

void TrainingRun::MaybeValidate() {
  if (select_steps_ <= 0 || !result_->solved || validation_off_) return;
  const int64_t last = last_validation_attempt_;
  const bool on_schedule = last < 0 || updates_ - last >= validate_every_;
  // The policy the phase ends with too, off the schedule, which an extension keeps.
  const bool at_end = Finished() && last_attempt_updates_ != updates_;
  if (!on_schedule && !at_end) return;
  if (on_schedule) last_validation_attempt_ = updates_;
  last_attempt_updates_ = updates_;
  const Status v = ValidateAndKeepBest();
  if (!v.ok() && IsRetryable(v)) {
    spdlog::warn("validation at {} env steps skipped ({}); the next one is due in {} updates",
                 env_steps_, v.ToString(), validate_every_);
  } else if (!v.ok()) {
    validation_off_ = true;
    spdlog::error("validation failed ({}); training goes on without validating{}", v.ToString(),
                  result_->best_path.empty() ? ", so no best.bin is written"
                                             : "; best.bin keeps the best so far");
  }
}

// Validates the current policy (deterministic episodes, then sampled ones if asked), and
// writes it to best.bin if its score beats every earlier one. Errors are the envs'; a
// best.bin that cannot be written is warned about, as checkpoints are.
Status TrainingRun::ValidateAndKeepBest() {
  ValidationRow row{.env_steps = env_steps_, .updates = updates_};
  ValidationResult d, s;
  LANDER_RETURN_IF_ERROR(
      ValidateBothModes(algorithm_->agent(), o_.validate_episodes, o_.validate_sampled_episodes,
                        std::numeric_limits<int>::max(), o_.validate_seed, &d, &s));
  row.mean = d.mean;
  row.stddev = d.stddev;
  row.min = d.min;
  if (o_.validate_sampled_episodes > 0) {
    row.sampled_episodes = o_.validate_sampled_episodes;
    row.sampled_mean = s.mean;
    row.sampled_min = s.min;
    row.sampled_landed = s.landed;
  }
  const ValidationRow* before = history_.BestValidation();
  const bool best = before == nullptr || row.score() > before->score();
  history_.AddValidation(row);
  if (metrics_ != nullptr) {
    metrics_->OnValidation(row.score(), history_.BestValidation()->score());
  }
  const bool candidate = ExamOn() && IsCandidate();
  std::optional<Checkpoint> state;  // taken once, for best.bin and the candidate alike
  if ((best || candidate) && !o_.output_dir.empty()) state = Snapshot();
  bool written = false;
  if (best && state) {
    const std::string path = OutputPath(kBestCheckpointFileName);
    const Status saved = WriteState(path, *state);
    if (saved.ok()) {
      result_->best_path = path;
      result_->kept_env_steps = row.env_steps;
      written = true;
    } else {
      spdlog::warn("{} not written: {}", kBestCheckpointFileName, saved.ToString());
    }
  }
  char buf[320];
  int used = std::snprintf(buf, sizeof(buf),
                           "Validation at %lld env steps: %.1f +- %.1f (min %.1f) over %d "
                           "deterministic episodes",
                           static_cast<long long>(env_steps_), row.mean, row.stddev, row.min,
                           o_.validate_episodes);
  if (row.sampled_episodes > 0) {
    used += std::snprintf(
        buf + used, sizeof(buf) - used, ", %.1f (min %.1f, %d >= 200) over %d sampled; score %.1f",
        row.sampled_mean, row.sampled_min, row.sampled_landed, row.sampled_episodes, row.score());
  }
  out_ << buf << (best ? (written ? ", the best so far: best.bin" : ", the best so far") : "")
       << std::endl;
  if (candidate) KeepCandidate(*state);
  return Status::Ok();
}

// The envs live for one validation only: between validations (seconds to minutes) the trainer
// holds no more of a shared server's capacity than its training envs. Errors are the envs'.
Status TrainingRun::ValidateOn(ActorCritic& agent, int envs, int episodes, uint64_t seed,
                               bool deterministic, ValidationResult* v) {
  std::unique_ptr<VectorEnv> validation_env;
  LANDER_RETURN_IF_ERROR(envs_->Make(o_.env, envs, &validation_env));
  LANDER_RETURN_IF_ERROR(Validate(agent, seed, deterministic, episodes, validation_env.get(), v));
  result_->validation_env_steps += v->env_steps;
  return Status::Ok();
}

Status TrainingRun::ValidateBothModes(ActorCritic& agent, int deterministic_episodes,
                                      int sampled_episodes, int max_envs, uint64_t seed,
                                      ValidationResult* deterministic, ValidationResult* sampled) {
  LANDER_RETURN_IF_ERROR(ValidateOn(agent, std::min(deterministic_episodes, max_envs),
                                    deterministic_episodes, seed, true, deterministic));
  if (sampled_episodes == 0) return Status::Ok();
  return ValidateOn(agent, std::min(sampled_episodes, max_envs), sampled_episodes,
                    seed + kSampledValidationSeedOffset, false, sampled);
}

std::string TrainingRun::OutputPath(const std::string& name) const {
  return (std::filesystem::path(o_.output_dir) / name).string();
}

std::string TrainingRun::CandidatePath(int64_t env_steps) const {
  return (std::filesystem::path(o_.output_dir) / kCandidatesDirName /
          ("at-" + std::to_string(env_steps) + ".bin"))
      .string();
}

bool TrainingRun::IsCandidate() const {
  const std::vector<const ValidationRow*> best = history_.BestValidations(exam_candidates_);
  return std::find(best.begin(), best.end(), &history_.validations().back()) != best.end();
}

void TrainingRun::KeepCandidate(const Checkpoint& state) {
  const std::vector<const ValidationRow*> best = history_.BestValidations(exam_candidates_ + 1);
  std::error_code ec;
  std::filesystem::create_directories(OutputPath(kCandidatesDirName), ec);
  const Status saved = WriteState(CandidatePath(history_.validations().back().env_steps), state);
  if (!saved.ok()) spdlog::warn("exam candidate not written: {}", saved.ToString());
  if (static_cast<int>(best.size()) > exam_candidates_) {
    std::filesystem::remove(CandidatePath(best.back()->env_steps), ec);  // displaced
  }
}

void TrainingRun::FinalExam() {
  const std::vector<const ValidationRow*> candidates = history_.BestValidations(exam_candidates_);
  if (candidates.size() < 2) return;
  out_ << "Final exam of the " << candidates.size() << " best-validated policies, "
       << o_.exam_episodes << " deterministic and " << o_.exam_episodes
       << " sampled episodes each on landers no validation met:" << std::endl;
  std::vector<ExamMark> marks;
  Checkpoint winner;
  size_t kept = 0;
  for (const ValidationRow* candidate : candidates) {
    Checkpoint policy;
    ExamMark mark;
    const Status s =
        StopRequested() ? Status::Aborted("stop requested") : Examine(*candidate, &policy, &mark);
    if (!s.ok()) {
      spdlog::warn("final exam not finished ({}); best.bin stays the best-validated policy",
                   s.ToString());
      return;
    }
    char buf[240];
    std::snprintf(buf, sizeof(buf),
                  "  the policy of %lld env steps (validation %.1f): %.1f deterministic, %.1f "
                  "sampled (%d of %d >= 200); exam score %.1f",
                  static_cast<long long>(mark.env_steps), mark.validation_score,
                  mark.deterministic.mean, mark.sampled.mean, mark.sampled.landed, mark.episodes,
                  mark.score());
    out_ << buf << std::endl;
    marks.push_back(mark);
    if (marks.size() == 1 || mark.score() > marks[kept].score()) {
      kept = marks.size() - 1;
      winner = std::move(policy);
    }
  }
  if (const Status csv = WriteExamCsv(o_.output_dir, marks, kept); !csv.ok()) {
    spdlog::warn("{} not written: {}", kExamCsvFileName, csv.ToString());
  }
  if (kept != 0) {
    if (const Status s = WriteCheckpoint(result_->best_path, winner); !s.ok()) {
      spdlog::warn("best.bin not replaced by the exam's pick: {}", s.ToString());
      return;
    }
  }
  result_->kept_env_steps = marks[kept].env_steps;
  result_->examined = true;
  result_->exam_score = marks[kept].score();
  char buf[200];
  std::snprintf(buf, sizeof(buf), "Kept the policy of %lld env steps (exam score %.1f%s): %s",
                static_cast<long long>(marks[kept].env_steps), marks[kept].score(),
                kept == 0 ? ", the best-validated one too" : "", kBestCheckpointFileName);
  out_ << buf << std::endl;
}

Status TrainingRun::Examine(const ValidationRow& candidate, Checkpoint* policy, ExamMark* mark) {
  const std::string path = CandidatePath(candidate.env_steps);
  LANDER_RETURN_IF_ERROR(ReadCheckpoint(path, policy));
  std::unique_ptr<ActorCritic> agent;
  LANDER_RETURN_IF_ERROR(LoadAgent(*policy, path, &agent));
  mark->env_steps = candidate.env_steps;
  mark->updates = candidate.updates;
  mark->validation_score = candidate.score();
  mark->episodes = o_.exam_episodes;
  return ValidateBothModes(*agent, o_.exam_episodes, o_.exam_episodes, kExamEnvs,
                           o_.validate_seed + kExamSeedOffset, &mark->deterministic,
                           &mark->sampled);
}

Status TrainingRun::SaveTo(const std::string& path) {
  if (path.empty()) return Status::Ok();
  return WriteState(path, Snapshot());
}

// Atomically (WriteCheckpoint).
Status TrainingRun::WriteState(const std::string& path, const Checkpoint& state) {
  if (path.empty()) return Status::Ok();
  LANDER_RETURN_IF_ERROR(WriteCheckpoint(path, state));
  if (metrics_ != nullptr) metrics_->OnCheckpoint();
  return Status::Ok();
}

Checkpoint TrainingRun::Snapshot() {
  Checkpoint c;
  c.header["format"] = "lander-train checkpoint";
  c.header["preset"] = o_.preset;
  c.header["fast"] = o_.fast;
  c.header["article"] = o_.article;
  c.header["env"] = EnvOptionsToJson(o_.env);
  c.header["seed"] = o_.seed;
  c.header["counters"] = {{"env_steps", env_steps_},
                          {"episodes", history_.episodes().size()},
                          {"updates", updates_},
                          {"generation", generation_},
                          {"wall_seconds", previous_wall_ + result_->wall_seconds},
                          {"solved_at_episode", result_->solved_at_episode},
                          {"solved_at_env_steps", result_->solved_at_env_steps},
                          {"solved_at_wall_seconds", result_->solved_at_wall_seconds},
                          {"validation_env_steps", result_->validation_env_steps},
                          {"selection_extended", extended_}};
  c.header["history"] = history_.ToJson();
  algorithm_->Save(&c);
  return c;
}

// Every checkpoint_every iterations; a checkpoint that cannot be written is only warned about.
void TrainingRun::MaybeCheckpoint() {
  if (o_.checkpoint_every <= 0 || iterations_ % o_.checkpoint_every != 0) return;
  const Status saved = SaveTo(result_->checkpoint_path);
  if (!saved.ok()) spdlog::warn("checkpoint not written: {}", saved.ToString());
}

void TrainingRun::ProgressLine(double steps_per_second) {
  char buf[320];
  std::snprintf(
      buf, sizeof(buf),
      "[%s] episodes %zu | steps %lld | mean100 %.1f | %s steps/s | policy %.4f "
      "value %.4f entropy %.3f kl %.4f",
      o_.preset.c_str(), history_.episodes().size(), static_cast<long long>(env_steps_),
      history_.MeanOfLast(100), FormatRate(steps_per_second).c_str(),
      have_update_ ? last_update_.policy_loss : 0.0, have_update_ ? last_update_.value_loss : 0.0,
      have_update_ ? last_update_.entropy : 0.0, have_update_ ? last_update_.approx_kl : 0.0);
  out_ << buf << std::endl;
}

Status TrainingRun::Finish() {
  NoteRecovery();
  result_->wall_seconds = SecondsSince(start_);
  result_->env_steps = env_steps_;
  result_->episodes = static_cast<int64_t>(history_.episodes().size());
  result_->updates = updates_;
  result_->mean100 = history_.MeanOfLast(100);
  ProgressLine(result_->wall_seconds > 0 ? static_cast<double>(env_steps_) / result_->wall_seconds
                                         : 0);
  if (ExamOn() && !result_->interrupted && failure_.ok()) FinalExam();
  const Status saved = SaveTo(result_->checkpoint_path);
  if (!saved.ok()) {
    spdlog::error("final checkpoint not written: {}", saved.ToString());
    if (failure_.ok()) failure_ = saved;
  }
  if (!o_.output_dir.empty()) {
    const Status csv = history_.WriteCsv(o_.output_dir);
    if (!csv.ok()) spdlog::error("history not written: {}", csv.ToString());
    if (o_.plot && csv.ok()) {
      const Status plot = PlotHistory(
          o_.output_dir, "lander-train, " + o_.preset + " preset, seed " + std::to_string(o_.seed),
          o_.solved_threshold);
      if (!plot.ok()) spdlog::warn("plot not drawn: {}", plot.ToString());
    }
  }
  if (result_->interrupted) {
    spdlog::info("interrupted after {} env steps; checkpoint {}", env_steps_,
                 result_->checkpoint_path.empty() ? "not written (no output folder)"
                                                  : result_->checkpoint_path);
  }
  return failure_;
}

}  // namespace

Status Train(const TrainOptions& options, EnvFactory* envs, TrainerMetrics* metrics,
             const std::atomic<bool>* stop, TrainResult* result) {
  *result = TrainResult();
  TrainingRun run(options, envs, metrics, stop, result);
  LANDER_RETURN_IF_ERROR(run.Prepare());
  return run.Run();
}

}  // namespace lander::trainer
