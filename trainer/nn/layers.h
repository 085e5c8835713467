// Copyright 2026 The Lunar Lander Service Authors.
//
// The layers of the trainer's networks. A layer maps X (in x batch) to Y (out x batch). Forward
// is const and keeps no state of its own: what Backward needs (the input, the output, and an
// optional per-call `aux` matrix such as a dropout mask) lives in the caller's Tape (see
// sequential.h), so one network can serve a rollout batch and a minibatch with separate,
// preallocated buffers. Backward adds the parameter gradients into Parameter::grad and writes
// dL/dX.
//
// All outputs are written into caller-provided matrices that are resized only when the batch
// size changes, so a steady training loop does not allocate.
//
// Thread-safety: Forward may run concurrently on distinct tapes; Backward mutates gradients and
// must not run concurrently with anything else on the same layer.

#ifndef LANDER_TRAINER_NN_LAYERS_H_
#define LANDER_TRAINER_NN_LAYERS_H_

#include <cmath>
#include <memory>
#include <span>
#include <string>

#include "trainer/nn/types.h"

namespace lander::nn {

enum class LayerKind { kDense, kTanh, kRelu, kPrelu, kDropout };

// Plain description of a layer, enough to rebuild it (checkpoints store these).
struct LayerSpec {
  LayerKind kind = LayerKind::kDense;
  int in = 0;                // kDense: input features
  int out = 0;               // kDense: output features
  double probability = 0;    // kDropout: probability of zeroing an element
  double prelu_init = 0.25;  // kPrelu: initial slope (PyTorch's default)
};

template <typename T>
class Layer {
 public:
  virtual ~Layer() = default;

  virtual LayerSpec spec() const = 0;
  // Output features for `in` input features.
  virtual int OutputSize(int in) const { return in; }

  // y = f(x). `rng` is used only by dropout in kTrain; `aux` receives what Backward needs
  // beyond x and y.
  virtual void Forward(const Matrix<T>& x, Mode mode, Rng* rng, Matrix<T>* y,
                       Matrix<T>* aux) const = 0;

  // Given the x, y and aux of a Forward and dL/dy: adds dL/dparameters into the gradients and,
  // if dx is not null, writes dL/dx.
  virtual void Backward(const Matrix<T>& x, const Matrix<T>& y, const Matrix<T>& aux,
                        const Matrix<T>& dy, Matrix<T>* dx) = 0;

  virtual std::span<Parameter<T>> parameters() { return {}; }
};

// y = W x + b.
template <typename T>
class Dense final : public Layer<T> {
 public:
  Dense(int in, int out) : in_(in), out_(out) {
    params_[0].name = "weight";
    params_[0].Resize(out, in);
    params_[1].name = "bias";
    params_[1].Resize(out, 1);
  }

  LayerSpec spec() const override { return {.kind = LayerKind::kDense, .in = in_, .out = out_}; }
  int OutputSize(int) const override { return out_; }
  Matrix<T>& weight() { return params_[0].value; }
  Matrix<T>& bias() { return params_[1].value; }

  void Forward(const Matrix<T>& x, Mode, Rng*, Matrix<T>* y, Matrix<T>*) const override {
    y->resize(out_, x.cols());
    y->noalias() = params_[0].value * x;
    // A separate statement: fused with the product or an activation, Eigen does not vectorise.
    y->colwise() += params_[1].value.col(0);
  }

  void Backward(const Matrix<T>& x, const Matrix<T>&, const Matrix<T>&, const Matrix<T>& dy,
                Matrix<T>* dx) override {
    params_[0].grad.noalias() += dy * x.transpose();
    params_[1].grad.col(0) += dy.rowwise().sum().transpose();
    if (dx != nullptr) {
      dx->resize(in_, dy.cols());
      dx->noalias() = params_[0].value.transpose() * dy;
    }
  }

  std::span<Parameter<T>> parameters() override { return params_; }

 private:
  int in_;
  int out_;
  Parameter<T> params_[2];
};

template <typename T>
class Tanh final : public Layer<T> {
 public:
  LayerSpec spec() const override { return {.kind = LayerKind::kTanh}; }
  void Forward(const Matrix<T>& x, Mode, Rng*, Matrix<T>* y, Matrix<T>*) const override {
    y->resize(x.rows(), x.cols());
    y->array() = x.array().tanh();
  }
  void Backward(const Matrix<T>&, const Matrix<T>& y, const Matrix<T>&, const Matrix<T>& dy,
                Matrix<T>* dx) override {
    if (dx == nullptr) return;
    dx->resize(dy.rows(), dy.cols());
    dx->array() = dy.array() * (T(1) - y.array().square());
  }
};

template <typename T>
class Relu final : public Layer<T> {
 public:
  LayerSpec spec() const override { return {.kind = LayerKind::kRelu}; }
  void Forward(const Matrix<T>& x, Mode, Rng*, Matrix<T>* y, Matrix<T>*) const override {
    y->resize(x.rows(), x.cols());
    y->noalias() = x.cwiseMax(T(0));
  }
  void Backward(const Matrix<T>& x, const Matrix<T>&, const Matrix<T>&, const Matrix<T>& dy,
                Matrix<T>* dx) override {
    if (dx == nullptr) return;
    dx->resize(dy.rows(), dy.cols());
    dx->array() = (x.array() > T(0)).select(dy.array(), T(0));
  }
};

// PyTorch's nn.PReLU(): y = x for x > 0, a * x otherwise, with one learnable slope `a` shared
// by all features.
template <typename T>
class Prelu final : public Layer<T> {
 public:
  explicit Prelu(double init = 0.25) : init_(init) {
    slope_[0].name = "slope";
    slope_[0].Resize(1, 1);
    slope_[0].value(0, 0) = static_cast<T>(init);
  }
  LayerSpec spec() const override { return {.kind = LayerKind::kPrelu, .prelu_init = init_}; }
  T slope() const { return slope_[0].value(0, 0); }

  void Forward(const Matrix<T>& x, Mode, Rng*, Matrix<T>* y, Matrix<T>*) const override {
    const T a = slope();
    y->resize(x.rows(), x.cols());
    y->array() = (x.array() > T(0)).select(x.array(), a * x.array());
  }
  void Backward(const Matrix<T>& x, const Matrix<T>&, const Matrix<T>&, const Matrix<T>& dy,
                Matrix<T>* dx) override {
    const T a = slope();
    slope_[0].grad(0, 0) += (dy.array() * x.array().min(T(0))).sum();
    if (dx == nullptr) return;
    dx->resize(dy.rows(), dy.cols());
    dx->array() = (x.array() > T(0)).select(dy.array(), a * dy.array());
  }
  std::span<Parameter<T>> parameters() override { return slope_; }

 private:
  double init_;
  Parameter<T> slope_[1];
};

// Inverted dropout (PyTorch's nn.Dropout): in kTrain each element is zeroed with probability p
// and the survivors are scaled by 1 / (1 - p); in kEval it is the identity.
template <typename T>
class Dropout final : public Layer<T> {
 public:
  explicit Dropout(double p) : p_(p) {}
  LayerSpec spec() const override { return {.kind = LayerKind::kDropout, .probability = p_}; }

  void Forward(const Matrix<T>& x, Mode mode, Rng* rng, Matrix<T>* y,
               Matrix<T>* mask) const override {
    y->resize(x.rows(), x.cols());
    if (mode == Mode::kEval || p_ <= 0) {
      mask->resize(0, 0);  // empty mask: Backward passes gradients through unchanged
      *y = x;
      return;
    }
    mask->resize(x.rows(), x.cols());
    const T keep_scale = static_cast<T>(1.0 / (1.0 - p_));
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    T* m = mask->data();
    for (Eigen::Index i = 0; i < mask->size(); ++i) {
      m[i] = uniform(*rng) < p_ ? T(0) : keep_scale;
    }
    y->array() = x.array() * mask->array();
  }

  void Backward(const Matrix<T>&, const Matrix<T>&, const Matrix<T>& mask, const Matrix<T>& dy,
                Matrix<T>* dx) override {
    if (dx == nullptr) return;
    dx->resize(dy.rows(), dy.cols());
    if (mask.size() == 0) {
      *dx = dy;
    } else {
      dx->array() = dy.array() * mask.array();
    }
  }

 private:
  double p_;
};

template <typename T>
std::unique_ptr<Layer<T>> MakeLayer(const LayerSpec& spec) {
  switch (spec.kind) {
    case LayerKind::kDense:
      return std::make_unique<Dense<T>>(spec.in, spec.out);
    case LayerKind::kTanh:
      return std::make_unique<Tanh<T>>();
    case LayerKind::kRelu:
      return std::make_unique<Relu<T>>();
    case LayerKind::kPrelu:
      return std::make_unique<Prelu<T>>(spec.prelu_init);
    case LayerKind::kDropout:
      return std::make_unique<Dropout<T>>(spec.probability);
  }
  return nullptr;
}

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_LAYERS_H_
