// Copyright 2026 The Lunar Lander Service Authors.
//
// The PPO losses, each returning its value and writing its gradient with respect to its first
// argument. Per-sample quantities are 1 x batch matrices.
//
// Thread-safety: plain functions of their arguments.

#ifndef LANDER_TRAINER_NN_LOSSES_H_
#define LANDER_TRAINER_NN_LOSSES_H_

#include <algorithm>
#include <cmath>

#include "trainer/nn/types.h"

namespace lander::nn {

// How per-sample losses are combined: the article sums its policy loss, PPO usually averages.
enum class Reduction { kMean, kSum };

struct SurrogateStats {
  double loss = 0;
  double approx_kl = 0;      // mean of (r - 1) - log r, the low-variance estimator of KL(old||new)
  double clip_fraction = 0;  // share of samples with |r - 1| > clip
};

// PPO's clipped surrogate: l_j = -min(r_j A_j, clip(r_j, 1 - eps, 1 + eps) A_j) with
// r_j = exp(log_prob_j - old_log_prob_j). Writes dL/dlog_prob.
template <typename T>
SurrogateStats ClippedSurrogateLoss(const Matrix<T>& log_prob, const Matrix<T>& old_log_prob,
                                    const Matrix<T>& advantage, double clip, Reduction reduction,
                                    Matrix<T>* grad_log_prob) {
  const Eigen::Index n = log_prob.cols();
  grad_log_prob->resize(1, n);
  const double scale = reduction == Reduction::kMean ? 1.0 / static_cast<double>(n) : 1.0;
  SurrogateStats stats;
  double loss = 0, kl = 0, clipped = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double log_ratio = static_cast<double>(log_prob(0, j)) - old_log_prob(0, j);
    const double r = std::exp(log_ratio);
    const double a = advantage(0, j);
    const double unclipped = r * a;
    const double clipped_term = std::clamp(r, 1.0 - clip, 1.0 + clip) * a;
    // The unclipped term carries the gradient when it is the minimum; the clipped one is
    // constant in log_prob once r is outside the band.
    const bool use_unclipped = unclipped <= clipped_term;
    loss -= std::min(unclipped, clipped_term);
    (*grad_log_prob)(0, j) = static_cast<T>(use_unclipped ? -unclipped * scale : 0.0);
    kl += (r - 1.0) - log_ratio;
    if (std::abs(r - 1.0) > clip) clipped += 1;
  }
  stats.loss = loss * scale;
  stats.approx_kl = n > 0 ? kl / static_cast<double>(n) : 0;
  stats.clip_fraction = n > 0 ? clipped / static_cast<double>(n) : 0;
  return stats;
}

// 0.5 * mean((v - target)^2).
template <typename T>
double HalfMeanSquaredError(const Matrix<T>& value, const Matrix<T>& target, Matrix<T>* grad) {
  const Eigen::Index n = value.cols();
  grad->resize(1, n);
  grad->array() = (value.array() - target.array()) / static_cast<T>(n);
  return 0.5 * (value.array() - target.array()).square().template cast<double>().sum() /
         static_cast<double>(n);
}

// PyTorch's F.smooth_l1_loss with beta = 1 and mean reduction: per sample 0.5 d^2 where
// |d| < 1, else |d| - 0.5.
template <typename T>
double SmoothL1Loss(const Matrix<T>& value, const Matrix<T>& target, Matrix<T>* grad) {
  const Eigen::Index n = value.cols();
  grad->resize(1, n);
  double loss = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double d = static_cast<double>(value(0, j)) - target(0, j);
    if (std::abs(d) < 1.0) {
      loss += 0.5 * d * d;
      (*grad)(0, j) = static_cast<T>(d / static_cast<double>(n));
    } else {
      loss += std::abs(d) - 0.5;
      (*grad)(0, j) = static_cast<T>((d > 0 ? 1.0 : -1.0) / static_cast<double>(n));
    }
  }
  return loss / static_cast<double>(n);
}

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_LOSSES_H_
