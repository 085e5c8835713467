// Copyright 2026 The Lunar Lander Service Authors.
//
// Sequential: a stack of layers, built from a list of LayerSpec (so a checkpoint can rebuild
// it). Its activations live in a Tape owned by the caller; keep one Tape per batch shape
// (e.g. one for acting on N envs, one for minibatches) and nothing is allocated once the
// shapes have been seen.
//
// Thread-safety: as Layer. Forward on distinct tapes may run concurrently.

#ifndef LANDER_TRAINER_NN_SEQUENTIAL_H_
#define LANDER_TRAINER_NN_SEQUENTIAL_H_

#include <memory>
#include <utility>
#include <vector>

#include "trainer/nn/layers.h"

namespace lander::nn {

template <typename T>
struct Tape {
  std::vector<Matrix<T>> activations;  // [0] = input, [i + 1] = output of layer i
  std::vector<Matrix<T>> aux;          // per layer
  Matrix<T> grad_a, grad_b;            // ping-pong buffers for Backward
  const Matrix<T>& output() const { return activations.back(); }
};

template <typename T>
class Sequential {
 public:
  Sequential() = default;
  Sequential(int input_size, const std::vector<LayerSpec>& specs) : input_size_(input_size) {
    for (const LayerSpec& spec : specs) layers_.push_back(MakeLayer<T>(spec));
    int size = input_size;
    for (const auto& layer : layers_) size = layer->OutputSize(size);
    output_size_ = size;
  }

  int input_size() const { return input_size_; }
  int output_size() const { return output_size_; }
  int num_layers() const { return static_cast<int>(layers_.size()); }
  Layer<T>& layer(int i) { return *layers_[i]; }
  const Layer<T>& layer(int i) const { return *layers_[i]; }

  std::vector<LayerSpec> specs() const {
    std::vector<LayerSpec> out;
    for (const auto& layer : layers_) out.push_back(layer->spec());
    return out;
  }

  // Runs the stack on x (input_size x batch); returns tape->output().
  const Matrix<T>& Forward(const Matrix<T>& x, Mode mode, Rng* rng, Tape<T>* tape) const {
    Prepare(tape);
    tape->activations[0] = x;
    return ForwardFromTape(mode, rng, tape);
  }

  // As Forward, for an input already written into tape->activations[0] (call Prepare
  // first); saves a copy when the caller gathers a minibatch straight into the tape.
  const Matrix<T>& ForwardFromTape(Mode mode, Rng* rng, Tape<T>* tape) const {
    for (size_t i = 0; i < layers_.size(); ++i) {
      layers_[i]->Forward(tape->activations[i], mode, rng, &tape->activations[i + 1],
                          &tape->aux[i]);
    }
    return tape->activations.back();
  }

  void Prepare(Tape<T>* tape) const {
    tape->activations.resize(layers_.size() + 1);
    tape->aux.resize(layers_.size());
  }

  // Back-propagates dL/dy of the last Forward on `tape`, accumulating parameter gradients.
  // dx (may be null, which skips the first layer's input gradient) receives dL/dx.
  // REQUIRES: dy is not one of the tape's own gradient buffers.
  void Backward(Tape<T>* tape, const Matrix<T>& dy, Matrix<T>* dx) {
    const Matrix<T>* upstream = &dy;
    Matrix<T>* buffers[2] = {&tape->grad_a, &tape->grad_b};
    for (int i = num_layers() - 1; i >= 0; --i) {
      Matrix<T>* target = i == 0 ? dx : buffers[i % 2];
      layers_[i]->Backward(tape->activations[i], tape->activations[i + 1], tape->aux[i], *upstream,
                           target);
      upstream = target;
    }
  }

  std::vector<Parameter<T>*> parameters() {
    std::vector<Parameter<T>*> out;
    for (auto& layer : layers_) {
      for (Parameter<T>& p : layer->parameters()) out.push_back(&p);
    }
    return out;
  }

  void ZeroGrad() {
    for (Parameter<T>* p : parameters()) p->grad.setZero();
  }

 private:
  int input_size_ = 0;
  int output_size_ = 0;
  std::vector<std::unique_ptr<Layer<T>>> layers_;
};

}  // namespace lander::nn

#endif  // LANDER_TRAINER_NN_SEQUENTIAL_H_
