// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/policy.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "server/sim/lunar_lander_spec.h"
#include "trainer/nn/distributions.h"
#include "trainer/nn/init.h"

namespace lander::trainer {

using nn::LayerKind;
using nn::LayerSpec;

std::vector<LayerSpec> MlpSpec(int in, const std::vector<int>& hidden, int out,
                               LayerKind activation, double dropout) {
  std::vector<LayerSpec> specs;
  int width = in;
  for (int h : hidden) {
    specs.push_back({.kind = LayerKind::kDense, .in = width, .out = h});
    if (dropout > 0) specs.push_back({.kind = LayerKind::kDropout, .probability = dropout});
    specs.push_back({.kind = activation});
    width = h;
  }
  specs.push_back({.kind = LayerKind::kDense, .in = width, .out = out});
  return specs;
}

void ObservationFilter::Update(const Matrix<float>& raw) {
  const double n = static_cast<double>(raw.cols());
  if (n == 0) return;
  const Eigen::MatrixXd x = raw.cast<double>();
  const Eigen::VectorXd batch_mean = x.rowwise().mean();
  const Eigen::VectorXd batch_var = (x.colwise() - batch_mean).array().square().rowwise().sum() / n;
  const Eigen::VectorXd delta = batch_mean - mean_;
  const double total = count_ + n;
  mean_ += delta * (n / total);
  variance_ = (variance_ * count_ + batch_var * n +
               delta.array().square().matrix() * (count_ * n / total)) /
              total;
  count_ = total;
}

void ObservationFilter::Apply(const Matrix<float>& raw, Matrix<float>* out) const {
  const Eigen::ArrayXf mean = mean_.cast<float>().array();
  const Eigen::ArrayXf inv_std = (variance_.array() + 1e-8).rsqrt().cast<float>();
  out->resize(raw.rows(), raw.cols());
  for (Eigen::Index j = 0; j < raw.cols(); ++j) {
    out->col(j).array() = ((raw.col(j).array() - mean) * inv_std).max(-10.0f).min(10.0f);
  }
}

namespace {

constexpr int kMaxLayerWidth = 4096;  // as --hidden's widths

// "" if `layers` is a chain from `in` to `out` features of layers the project can build.
std::string CheckNetwork(const std::vector<nn::LayerSpec>& layers, int in, int out) {
  if (layers.empty()) return "has no layers";
  int size = in;
  for (size_t i = 0; i < layers.size(); ++i) {
    const nn::LayerSpec& l = layers[i];
    const std::string where = "layer " + std::to_string(i) + " ";
    switch (l.kind) {
      case LayerKind::kDense:
        if (l.in != size) {
          return where + "(dense) takes " + std::to_string(l.in) + " features, but " +
                 std::to_string(size) + " reach it";
        }
        if (l.out < 1 || l.out > kMaxLayerWidth) {
          return where + "(dense) has " + std::to_string(l.out) + " outputs, not 1.." +
                 std::to_string(kMaxLayerWidth);
        }
        size = l.out;
        break;
      case LayerKind::kTanh:
      case LayerKind::kRelu:
        break;
      case LayerKind::kPrelu:
        if (!std::isfinite(l.prelu_init)) return where + "(prelu) has a non-finite slope";
        break;
      case LayerKind::kDropout:
        if (!(l.probability >= 0 && l.probability < 1)) {
          return where + "(dropout) has probability " + std::to_string(l.probability) +
                 ", not in [0, 1)";
        }
        break;
      default:
        return where + "has unknown kind " + std::to_string(static_cast<int>(l.kind));
    }
  }
  if (size != out) {
    return "ends in " + std::to_string(size) + " outputs, not " + std::to_string(out);
  }
  return "";
}

}  // namespace

Status ValidatePolicySpec(const PolicySpec& spec) {
  const bool continuous = spec.action_kind == ActionKind::kContinuous;
  if (spec.action_kind != ActionKind::kDiscrete && !continuous) {
    return Status::InvalidArgument("policy: unknown action kind " +
                                   std::to_string(static_cast<int>(spec.action_kind)));
  }
  const int actions = continuous ? kContinuousActionSize : kNumDiscreteActions;
  if (spec.observation_size != kObservationSize || spec.action_size != actions) {
    return Status::InvalidArgument(
        "policy: observation size " + std::to_string(spec.observation_size) + " and action size " +
        std::to_string(spec.action_size) + " are not the lander's " +
        std::to_string(kObservationSize) + " and " + std::to_string(actions));
  }
  if (const std::string why = CheckNetwork(spec.actor, spec.observation_size, actions);
      !why.empty()) {
    return Status::InvalidArgument("policy: the actor network " + why);
  }
  if (const std::string why = CheckNetwork(spec.critic, spec.observation_size, 1); !why.empty()) {
    return Status::InvalidArgument("policy: the critic network " + why);
  }
  if (!std::isfinite(spec.initial_log_std)) {
    return Status::InvalidArgument("policy: the initial log std is not finite");
  }
  return Status::Ok();
}

ActorCritic::ActorCritic(const PolicySpec& spec)
    : spec_(spec),
      actor_(spec.observation_size, spec.actor),
      critic_(spec.observation_size, spec.critic),
      filter_(spec.observation_size) {
  log_std_.name = "log_std";
  if (continuous()) {
    log_std_.Resize(spec.action_size, 1);
    log_std_.value.setConstant(static_cast<float>(spec.initial_log_std));
  }
}

namespace {

void InitializeNetwork(nn::Sequential<float>* net, InitScheme scheme, double output_gain,
                       nn::Rng* rng) {
  int last_dense = -1;
  for (int i = 0; i < net->num_layers(); ++i) {
    if (net->layer(i).spec().kind == LayerKind::kDense) last_dense = i;
  }
  for (int i = 0; i < net->num_layers(); ++i) {
    if (net->layer(i).spec().kind != LayerKind::kDense) continue;
    auto& dense = static_cast<nn::Dense<float>&>(net->layer(i));
    if (scheme == InitScheme::kOrthogonal) {
      nn::OrthogonalInit(i == last_dense ? output_gain : std::sqrt(2.0), rng, &dense.weight());
    } else {
      nn::XavierNormalInit(1.0, rng, &dense.weight());
    }
    dense.bias().setZero();
  }
}

}  // namespace

void ActorCritic::Initialize(InitScheme scheme, nn::Rng* rng) {
  InitializeNetwork(&actor_, scheme, 0.01, rng);
  InitializeNetwork(&critic_, scheme, 1.0, rng);
  if (continuous()) log_std_.value.setConstant(static_cast<float>(spec_.initial_log_std));
}

std::vector<nn::Parameter<float>*> ActorCritic::actor_parameters() {
  std::vector<nn::Parameter<float>*> params = actor_.parameters();
  if (continuous()) params.push_back(&log_std_);
  return params;
}

std::vector<nn::Parameter<float>*> ActorCritic::critic_parameters() { return critic_.parameters(); }

std::vector<std::pair<std::string, nn::Parameter<float>*>> ActorCritic::named_parameters() {
  std::vector<std::pair<std::string, nn::Parameter<float>*>> out;
  auto add = [&out](const std::string& prefix, nn::Sequential<float>& net) {
    for (int i = 0; i < net.num_layers(); ++i) {
      for (nn::Parameter<float>& p : net.layer(i).parameters()) {
        out.emplace_back(prefix + "/" + std::to_string(i) + "/" + p.name, &p);
      }
    }
  };
  add("actor", actor_);
  add("critic", critic_);
  if (continuous()) out.emplace_back("log_std", &log_std_);
  return out;
}

void ActorCritic::PrepareObservations(const Matrix<float>& raw, Matrix<float>* out) const {
  if (spec_.normalize_observations) {
    filter_.Apply(raw, out);
  } else {
    *out = raw;
  }
}

void ActorCritic::Act(const Matrix<float>& observations, nn::Mode mode, const ActionChoice& choice,
                      bool with_value, nn::Rng* rng, ActionBatch* out) {
  const Eigen::Index n = observations.cols();
  const Matrix<float>& head = actor_.Forward(observations, mode, rng, &act_actor_tape_);
  out->log_prob.resize(1, n);
  const bool tempered = !choice.deterministic && choice.temperature != 1;
  const auto temperature = static_cast<float>(choice.temperature);
  if (!continuous()) {
    if (tempered) {
      tempered_logits_ = head / temperature;
      nn::LogSoftmax(tempered_logits_, &log_probs_);
    } else {
      nn::LogSoftmax(head, &log_probs_);
    }
    out->discrete.resize(n);
    for (Eigen::Index j = 0; j < n; ++j) {
      const int32_t a = choice.deterministic ? nn::CategoricalMode(log_probs_, j)
                                             : nn::CategoricalSample(log_probs_, j, rng);
      out->discrete[j] = a;
      out->log_prob(0, j) = log_probs_(a, j);
    }
  } else {
    // std * t is exp(log_std + log t).
    tempered_log_std_ = log_std_.value;
    if (tempered) tempered_log_std_.array() += std::log(temperature);
    const Eigen::Index dims = spec_.action_size;
    out->continuous.resize(dims, n);
    for (Eigen::Index j = 0; j < n; ++j) {
      if (choice.deterministic) {
        out->continuous.col(j) = head.col(j);
      } else {
        nn::GaussianSample(head, tempered_log_std_, j, rng, out->continuous.col(j).data());
      }
    }
    ContinuousLogProb(head, tempered_log_std_, out->continuous, &out->log_prob);
    out->env_actions.resize(n * dims);
    const float* u = out->continuous.data();
    for (Eigen::Index i = 0; i < n * dims; ++i) {
      out->env_actions[i] =
          spec_.squash == ActionSquash::kTanh ? std::tanh(u[i]) : std::clamp(u[i], -1.0f, 1.0f);
    }
  }
  if (with_value) {
    out->value = critic_.Forward(observations, mode, rng, &act_critic_tape_);
  }
}

void ActorCritic::ContinuousLogProb(const Matrix<float>& mean, const Matrix<float>& samples,
                                    Matrix<float>* log_prob) {
  ContinuousLogProb(mean, log_std_.value, samples, log_prob);
}

void ActorCritic::ContinuousLogProb(const Matrix<float>& mean, const Matrix<float>& log_std,
                                    const Matrix<float>& samples, Matrix<float>* log_prob) {
  nn::GaussianLogProb(mean, log_std, samples, log_prob);
  if (spec_.squash == ActionSquash::kTanh) {
    nn::TanhLogDetJacobian(samples, &log_det_);
    *log_prob -= log_det_;
  }
}

void ActorCritic::Value(const Matrix<float>& observations, nn::Mode mode, nn::Rng* rng,
                        Matrix<float>* values) {
  *values = critic_.Forward(observations, mode, rng, &value_tape_);
}

}  // namespace lander::trainer
