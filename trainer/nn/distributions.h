// Copyright 2026 The Lunar Lander Service Authors.
//
// The policy heads: a softmax categorical over logits (discrete lander) and a diagonal
// Gaussian with a state-independent log-std (continuous lander), optionally tanh-squashed. Both are
// evaluated column-wise over a batch and give back dL/d(network output) from per-sample gradients
// of the loss with respect to log-probability and entropy, which is all PPO needs.
//
// Per-sample quantities are 1 x batch matrices, as the batch runs along the columns.
//
// Thread-safety: plain functions of their arguments.

#ifndef LANDER_TRAINER_NN_DISTRIBUTIONS_H_
#define LANDER_TRAINER_NN_DISTRIBUTIONS_H_

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>

#include "trainer/nn/types.h"

namespace lander::nn {

// ---- Categorical -------------------------------------------------------------------------------

// Column-wise log-softmax of logits (K x batch), computed stably. Whole-matrix array
// expressions, so that Eigen vectorises exp and log across the batch.
template <typename T>
void LogSoftmax(const Matrix<T>& logits, Matrix<T>* log_probs) {
  const RowVector<T> max = logits.colwise().maxCoeff();
  *log_probs = logits.rowwise() - max;
  const RowVector<T> log_sum = log_probs->array().exp().colwise().sum().log();
  log_probs->rowwise() -= log_sum;
}

// log pi(a_j) and the entropy of each column of log_probs (K x batch).
template <typename T>
void CategoricalEvaluate(const Matrix<T>& log_probs, std::span<const int32_t> actions,
                         Matrix<T>* log_prob, Matrix<T>* entropy) {
  const Eigen::Index n = log_probs.cols();
  log_prob->resize(1, n);
  *entropy = -(log_probs.array().exp() * log_probs.array()).colwise().sum();
  for (Eigen::Index j = 0; j < n; ++j) (*log_prob)(0, j) = log_probs(actions[j], j);
}

// dL/dlogits from g_log_prob = dL/dlog pi(a_j) and g_entropy = dL/dH_j (1 x batch each):
// d log pi(a)/dz_k = [k = a] - p_k and dH/dz_k = -p_k (log p_k + H).
template <typename T>
void CategoricalBackward(const Matrix<T>& log_probs, std::span<const int32_t> actions,
                         const Matrix<T>& g_log_prob, const Matrix<T>& g_entropy,
                         Matrix<T>* d_logits) {
  const Eigen::Index n = log_probs.cols();
  // d = -p * (g_lp + g_H * (log p + H)), column by column through row broadcasts.
  *d_logits = log_probs.array().exp();  // p
  const RowVector<T> h = -(d_logits->array() * log_probs.array()).colwise().sum();
  Matrix<T> inner = log_probs;  // log p + H
  inner.rowwise() += h;
  inner.array().rowwise() *= g_entropy.row(0).array();
  inner.rowwise() += g_log_prob.row(0);
  d_logits->array() *= -inner.array();
  for (Eigen::Index j = 0; j < n; ++j) (*d_logits)(actions[j], j) += g_log_prob(0, j);
}

// Draws from column `col` of log_probs by inverting the CDF.
template <typename T>
int32_t CategoricalSample(const Matrix<T>& log_probs, Eigen::Index col, Rng* rng) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double u = uniform(*rng);
  double cumulative = 0;
  const Eigen::Index k = log_probs.rows();
  for (Eigen::Index i = 0; i < k - 1; ++i) {
    cumulative += std::exp(static_cast<double>(log_probs(i, col)));
    if (u < cumulative) return static_cast<int32_t>(i);
  }
  return static_cast<int32_t>(k - 1);
}

template <typename T>
int32_t CategoricalMode(const Matrix<T>& log_probs, Eigen::Index col) {
  Eigen::Index best = 0;
  log_probs.col(col).maxCoeff(&best);
  return static_cast<int32_t>(best);
}

// ---- Diagonal Gaussian -------------------------------------------------------------------------

// log N(a | mean, exp(log_std)) summed over the action dimensions, per column of actions and
// mean (A x batch); log_std is A x 1.
template <typename T>
void GaussianLogProb(const Matrix<T>& mean, const Matrix<T>& log_std, const Matrix<T>& actions,
                     Matrix<T>* log_prob) {
  const T half_log_two_pi = static_cast<T>(0.5 * std::log(2 * std::numbers::pi));
  log_prob->resize(1, mean.cols());
  const Eigen::Array<T, Eigen::Dynamic, 1> inv_std = (-log_std.col(0).array()).exp();
  const T constant = -log_std.sum() - half_log_two_pi * static_cast<T>(mean.rows());
  for (Eigen::Index j = 0; j < mean.cols(); ++j) {
    const auto z = (actions.col(j).array() - mean.col(j).array()) * inv_std;
    (*log_prob)(0, j) = T(-0.5) * z.square().sum() + constant;
  }
}

// The entropy, the same for every state: sum_i (log_std_i + 0.5 log(2 pi e)).
template <typename T>
T GaussianEntropy(const Matrix<T>& log_std) {
  const T per_dim = static_cast<T>(0.5 * (1.0 + std::log(2 * std::numbers::pi)));
  return log_std.sum() + per_dim * static_cast<T>(log_std.rows());
}

// dL/dmean (written) and dL/dlog_std (added) from per-sample g_log_prob and g_entropy:
// d log p/d mean = (a - mean) / std^2, d log p/d log_std = z^2 - 1, dH/d log_std = 1.
template <typename T>
void GaussianBackward(const Matrix<T>& mean, const Matrix<T>& log_std, const Matrix<T>& actions,
                      const Matrix<T>& g_log_prob, const Matrix<T>& g_entropy, Matrix<T>* d_mean,
                      Matrix<T>* d_log_std) {
  d_mean->resize(mean.rows(), mean.cols());
  const Eigen::Array<T, Eigen::Dynamic, 1> inv_std = (-log_std.col(0).array()).exp();
  for (Eigen::Index j = 0; j < mean.cols(); ++j) {
    const auto z = (actions.col(j).array() - mean.col(j).array()) * inv_std;
    d_mean->col(j).array() = g_log_prob(0, j) * z * inv_std;
    d_log_std->col(0).array() += g_log_prob(0, j) * (z.square() - T(1)) + g_entropy(0, j);
  }
}

// Tanh squashing, a = tanh(u) for a Gaussian sample u: the density of a is N(u) / |da/du|, so
// log pi(a) = log N(u) - sum_i log(1 - tanh(u_i)^2). Writes that sum per column of u
// (A x batch) into log_det (1 x batch), computed stably as 2 (log 2 - u - softplus(-2u)).
// It does not depend on the distribution's parameters, so it adds nothing to their gradients
// (GaussianBackward of u is the gradient of the squashed log-probability too).
template <typename T>
void TanhLogDetJacobian(const Matrix<T>& u, Matrix<T>* log_det) {
  const auto x = (T(-2) * u.array()).eval();
  const auto softplus = (x.max(T(0)) + (-x.abs()).exp().log1p()).eval();
  *log_det = (T(2) * (static_cast<T>(std::numbers::ln2) - u.array() - softplus)).colwise().sum();
}

// Writes mean + std * N(0, 1) for column `col` into out (A values).
template <typename T>
void GaussianSample(const Matrix<T>& mean, const Matrix<T>& log_std, Eigen::Index col, Rng* rng,
                    T* out) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (Eigen::Index i = 0; i < mean.rows(); ++i) {
    out[i] = mean(i, col) + std::exp(log_std(i, 0)) * static_cast<T>(normal(*rng));
  }
}

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_DISTRIBUTIONS_H_
