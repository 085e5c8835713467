// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/ppo_flags.h"

#include <sstream>

#include "server/sim/cli_checks.h"
#include "server/sim/quoted.h"

namespace lander::trainer {

std::string WidthList(const std::vector<int>& widths) {
  std::string s;
  for (const int w : widths) {
    if (!s.empty()) s += ',';
    s += std::to_string(w);
  }
  return s;
}

namespace {

std::string Show(bool v) { return v ? "on" : "off"; }
std::string Show(const std::string& v) { return v; }
std::string Show(const std::vector<int>& widths) { return WidthList(widths); }
template <typename T>
std::string Show(const T& v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// " [X]" or " [X; continuous Y]".
template <typename T>
std::string DefaultsNote(T PpoConfig::*field) {
  const std::string discrete = Show(FastPpoDefaults(false).*field);
  const std::string continuous = Show(FastPpoDefaults(true).*field);
  if (discrete == continuous) return " [" + discrete + "]";
  return " [" + discrete + "; continuous " + continuous + "]";
}

}  // namespace

template <typename T>
CLI::Option* FastPpoFlags::Bind(CLI::App* app, const std::string& names, T PpoConfig::*field,
                                const std::string& help) {
  const std::string text = help + " (fast)" + DefaultsNote(field);
  CLI::Option* option = nullptr;
  if constexpr (std::is_same_v<T, bool>) {
    option = app->add_flag(names, parsed_.*field, text);
  } else {
    option = app->add_option(names, parsed_.*field, text);
  }
  fields_.push_back(
      {option, [field](const PpoConfig& from, PpoConfig* to) { to->*field = from.*field; }});
  return option;
}

void FastPpoFlags::Add(CLI::App* app) {
  Bind(app, "--envs", &PpoConfig::num_envs, "envs stepped together")
      ->check(cli::Between(1, 100000));
  Bind(app, "--lr", &PpoConfig::learning_rate, "learning rate")->check(cli::Between(1e-9, 1.0));
  Bind(app, "--anneal-lr,!--no-anneal-lr", &PpoConfig::anneal_learning_rate,
       "anneal the learning rate linearly to 0 over the budget");
  Bind(app, "--rollout-steps", &PpoConfig::rollout_steps, "steps per env per update")
      ->check(cli::Between(1, 100000));
  Bind(app, "--selection-rollout-steps", &PpoConfig::selection_rollout_steps,
       "steps per env per update once solved (0 = --rollout-steps)")
      ->check(cli::Between(0, 100000));
  Bind(app, "--epochs", &PpoConfig::epochs, "passes over each rollout")
      ->check(cli::Between(1, 1000));
  Bind(app, "--minibatches", &PpoConfig::minibatches, "minibatches per epoch")
      ->check(cli::Between(1, 1000000));
  Bind(app, "--gamma", &PpoConfig::gamma, "discount")->check(cli::Between(1e-9, 1.0));
  Bind(app, "--gae-lambda", &PpoConfig::gae_lambda, "GAE lambda")->check(cli::Between(0.0, 1.0));
  Bind(app, "--clip", &PpoConfig::clip, "PPO clip range")->check(cli::Between(1e-9, 10.0));
  Bind(app, "--ent-coef", &PpoConfig::entropy_coef, "entropy bonus")
      ->check(cli::Between(0.0, 10.0));
  Bind(app, "--anneal-over-selection,!--no-anneal-over-selection",
       &PpoConfig::anneal_over_selection,
       "once solved, anneal the learning rate to 0 over the selection phase (an extension "
       "for --select-until-score trains that schedule again)");
  Bind(app, "--selection-lr-cycles", &PpoConfig::selection_lr_cycles,
       "with --anneal-over-selection, how many times the learning rate falls from its value "
       "at the solve to 0 over the selection phase (back at it at each 1/N of the phase; the "
       "entropy bonus anneals over the first 1/N)")
      ->check(cli::Between(1, kMaxSelectionLrCycles));
  Bind(app, "--selection-ent-coef", &PpoConfig::selection_entropy_coef,
       "once solved, anneal the entropy bonus linearly to this over the selection phase "
       "(-1 = keep --ent-coef)")
      ->check(cli::Between(-1.0, 10.0));
  Bind(app, "--vf-coef", &PpoConfig::value_coef, "value loss weight")
      ->check(cli::Between(0.0, 100.0));
  Bind(app, "--max-grad-norm", &PpoConfig::max_grad_norm, "global gradient-norm clip")
      ->check(cli::Between(1e-9, 1e6));
  Bind(app, "--adam-eps", &PpoConfig::adam_eps, "Adam epsilon")->check(cli::Between(1e-20, 1.0));
  Bind(app, "--adv-norm,!--no-adv-norm", &PpoConfig::normalize_advantages,
       "normalise advantages per minibatch");
  Bind(app, "--reward-norm,!--no-reward-norm", &PpoConfig::normalize_rewards,
       "scale rewards by the running std of the discounted return");
  Bind(app, "--obs-norm,!--no-obs-norm", &PpoConfig::normalize_observations,
       "normalise observations by their running mean and std");
  hidden_option_ = app->add_option("--hidden", hidden_,
                                   "hidden layer widths, comma-separated (fast)" +
                                       DefaultsNote(&PpoConfig::hidden))
                       ->check(cli::ListOf(cli::Between(1, 4096), 16));
  Bind(app, "--activation", &PpoConfig::activation, "hidden activation, tanh or relu")
      ->check(CLI::IsMember({"tanh", "relu"}));
  Bind(app, "--init-log-std", &PpoConfig::initial_log_std,
       "initial log-std of the Gaussian policy (--continuous)")
      ->check(cli::Between(-20.0, 2.0));
  Bind(app, "--eval-temperature", &PpoConfig::eval_temperature,
       "temperature at which `eval` samples this run's policies (1 = the network's own "
       "distribution; training, validation and the exam sample at 1)")
      ->check(cli::Between(kMinTemperature, kMaxTemperature));
  Bind(app, "--squash", &PpoConfig::squash,
       "how a Gaussian sample becomes an action in [-1, 1]: clip (log-probabilities of the "
       "sample) or tanh (with its log-determinant) (--continuous)")
      ->check(CLI::IsMember({"clip", "tanh"}));
}

Status FastPpoFlags::Resolve(bool continuous, PpoConfig* out) const {
  *out = FastPpoDefaults(continuous);
  for (const Field& f : fields_) {
    if (f.option->count() > 0) f.copy(parsed_, out);
  }
  if (hidden_option_ != nullptr && hidden_option_->count() > 0) {
    out->hidden.clear();
    std::stringstream widths(hidden_);
    for (std::string w; std::getline(widths, w, ',');) {
      try {
        size_t used = 0;
        out->hidden.push_back(std::stoi(w, &used));
        if (used != w.size()) throw std::invalid_argument(w);
      } catch (const std::exception&) {
        return Status::InvalidArgument("--hidden: " + Quoted(hidden_) +
                                       " is not a list of widths like 64,64");
      }
    }
  }
  return Status::Ok();
}

}  // namespace lander::trainer
