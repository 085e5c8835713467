// Copyright 2026 The Lunar Lander Service Authors.
//
// The basic types of the trainer's networks. Activations are column-major matrices laid out
// features x batch, so that a dense layer is one GEMM (W * X) over the whole batch. Everything
// is templated on the scalar: the trainer runs in float, the gradient checks in double.

#ifndef LANDER_TRAINER_NN_TYPES_H_
#define LANDER_TRAINER_NN_TYPES_H_

#include <Eigen/Core>
#include <random>
#include <string>

namespace lander::nn {

template <typename T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;  // column-major
template <typename T>
using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using RowVector = Eigen::Matrix<T, 1, Eigen::Dynamic>;

// The one random engine of the trainer (initialisation, dropout, sampling, shuffling). Its
// distributions are implementation-defined, so runs repeat exactly on the same build only.
using Rng = std::mt19937_64;

// A learnable tensor and the gradient accumulated for it since the last ZeroGrad.
template <typename T>
struct Parameter {
  std::string name;
  Matrix<T> value;
  Matrix<T> grad;

  void Resize(int rows, int cols) {
    value.setZero(rows, cols);
    grad.setZero(rows, cols);
  }
};

// Dropout is the only layer that behaves differently: active in kTrain, identity in kEval.
enum class Mode { kEval, kTrain };

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_TYPES_H_
