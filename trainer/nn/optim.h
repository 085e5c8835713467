// Copyright 2026 The Lunar Lander Service Authors.
//
// Adam (as torch.optim.Adam: bias-corrected moments, eps added to the root of the second
// moment) and global gradient-norm clipping (as torch.nn.utils.clip_grad_norm_).
//
// Thread-safety: none; an optimiser belongs to the thread that trains.

#ifndef LANDER_TRAINER_NN_OPTIM_H_
#define LANDER_TRAINER_NN_OPTIM_H_

#include <cmath>
#include <cstdint>
#include <vector>

#include "trainer/nn/types.h"

namespace lander::nn {

struct AdamOptions {
  double learning_rate = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

template <typename T>
class Adam {
 public:
  // The parameters must outlive the optimiser and keep their shapes.
  Adam(std::vector<Parameter<T>*> params, const AdamOptions& options)
      : params_(std::move(params)), options_(options) {
    for (Parameter<T>* p : params_) {
      first_.push_back(Matrix<T>::Zero(p->value.rows(), p->value.cols()));
      second_.push_back(Matrix<T>::Zero(p->value.rows(), p->value.cols()));
    }
  }

  void set_learning_rate(double lr) { options_.learning_rate = lr; }
  double learning_rate() const { return options_.learning_rate; }
  const AdamOptions& options() const { return options_; }
  int64_t steps() const { return steps_; }

  // One update from the gradients currently accumulated in the parameters.
  void Step() {
    ++steps_;
    const double t = static_cast<double>(steps_);
    const double correction1 = 1.0 - std::pow(options_.beta1, t);
    const double correction2 = 1.0 - std::pow(options_.beta2, t);
    const T step_size = static_cast<T>(options_.learning_rate / correction1);
    const T inv_sqrt_correction2 = static_cast<T>(1.0 / std::sqrt(correction2));
    const T b1 = static_cast<T>(options_.beta1), b2 = static_cast<T>(options_.beta2);
    const T eps = static_cast<T>(options_.eps);
    for (size_t i = 0; i < params_.size(); ++i) {
      const auto g = params_[i]->grad.array();
      first_[i].array() = b1 * first_[i].array() + (T(1) - b1) * g;
      second_[i].array() = b2 * second_[i].array() + (T(1) - b2) * g.square();
      params_[i]->value.array() -=
          step_size * first_[i].array() / (second_[i].array().sqrt() * inv_sqrt_correction2 + eps);
    }
  }

  void ZeroGrad() {
    for (Parameter<T>* p : params_) p->grad.setZero();
  }

  // State for checkpoints: the moment estimates in parameter order, and the step count.
  std::vector<Matrix<T>>& first_moments() { return first_; }
  std::vector<Matrix<T>>& second_moments() { return second_; }
  void set_steps(int64_t steps) { steps_ = steps; }

 private:
  std::vector<Parameter<T>*> params_;
  AdamOptions options_;
  std::vector<Matrix<T>> first_;
  std::vector<Matrix<T>> second_;
  int64_t steps_ = 0;
};

// Scales all gradients together so that their joint L2 norm is at most max_norm. Returns the
// norm before clipping.
template <typename T>
double ClipGradNorm(const std::vector<Parameter<T>*>& params, double max_norm) {
  double squared = 0;
  // Per-tensor sums in T vectorise; they are accumulated in double.
  for (const Parameter<T>* p : params) squared += static_cast<double>(p->grad.squaredNorm());
  const double norm = std::sqrt(squared);
  const double coefficient = max_norm / (norm + 1e-6);
  if (coefficient < 1.0) {
    for (Parameter<T>* p : params) p->grad *= static_cast<T>(coefficient);
  }
  return norm;
}

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_OPTIM_H_
