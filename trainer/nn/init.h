// Copyright 2026 The Lunar Lander Service Authors.
//
// Weight initialisers. Orthogonal (Saxe et al., as torch.nn.init.orthogonal_): the Q factor of
// the Householder QR of a Gaussian matrix, sign-corrected by the diagonal of R so that the
// result is uniformly distributed, times a gain. Xavier-normal and PyTorch's default Linear
// init (uniform in +-1/sqrt(fan_in)) for the article preset.
//
// Thread-safety: plain functions; the Rng must not be shared across threads.

#ifndef LANDER_TRAINER_NN_INIT_H_
#define LANDER_TRAINER_NN_INIT_H_

#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "trainer/nn/types.h"

namespace lander::nn {

template <typename T>
void OrthogonalInit(double gain, Rng* rng, Matrix<T>* weight) {
  const Eigen::Index rows = weight->rows(), cols = weight->cols();
  const Eigen::Index big = std::max(rows, cols), small = std::min(rows, cols);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd gaussian(big, small);
  for (Eigen::Index i = 0; i < gaussian.size(); ++i) gaussian.data()[i] = normal(*rng);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(gaussian);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(big, small);
  const Eigen::MatrixXd& r = qr.matrixQR();
  for (Eigen::Index j = 0; j < small; ++j) {
    if (r(j, j) < 0) q.col(j) = -q.col(j);
  }
  if (rows >= cols) {
    *weight = (gain * q).template cast<T>();
  } else {
    *weight = (gain * q.transpose()).template cast<T>();
  }
}

// N(0, gain^2 * 2 / (fan_in + fan_out)).
template <typename T>
void XavierNormalInit(double gain, Rng* rng, Matrix<T>* weight) {
  const double std = gain * std::sqrt(2.0 / static_cast<double>(weight->rows() + weight->cols()));
  std::normal_distribution<double> normal(0.0, std);
  for (Eigen::Index i = 0; i < weight->size(); ++i)
    weight->data()[i] = static_cast<T>(normal(*rng));
}

// U(-bound, bound).
template <typename T>
void UniformInit(double bound, Rng* rng, Matrix<T>* m) {
  std::uniform_real_distribution<double> uniform(-bound, bound);
  for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = static_cast<T>(uniform(*rng));
}

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_INIT_H_
