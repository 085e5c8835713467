// Copyright 2026 The Lunar Lander Service Authors.
//
// Finite-difference gradient checks (in double) for every layer, head and loss of the trainer's
// networks, plus the behaviour of dropout, orthogonal init, Adam and gradient clipping.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "trainer/nn/distributions.h"
#include "trainer/nn/init.h"
#include "trainer/nn/layers.h"
#include "trainer/nn/losses.h"
#include "trainer/nn/optim.h"
#include "trainer/nn/sequential.h"

namespace lander::nn {
namespace {

using Mat = Matrix<double>;

Mat RandomMatrix(int rows, int cols, Rng* rng, double scale = 1.0) {
  std::normal_distribution<double> normal(0.0, scale);
  Mat m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = normal(*rng);
  return m;
}

// Compares `analytic` with the central difference of `loss` with respect to each entry of
// `*x` (perturbed in place and restored).
void ExpectGradientMatches(const std::function<double()>& loss, Mat* x, const Mat& analytic,
                           const char* what, double tolerance = 1e-6) {
  ASSERT_EQ(x->rows(), analytic.rows()) << what;
  ASSERT_EQ(x->cols(), analytic.cols()) << what;
  const double h = 1e-6;
  double worst = 0;
  for (Eigen::Index i = 0; i < x->size(); ++i) {
    const double saved = x->data()[i];
    x->data()[i] = saved + h;
    const double up = loss();
    x->data()[i] = saved - h;
    const double down = loss();
    x->data()[i] = saved;
    const double numeric = (up - down) / (2 * h);
    const double error = std::abs(numeric - analytic.data()[i]) / std::max(1.0, std::abs(numeric));
    worst = std::max(worst, error);
  }
  EXPECT_LT(worst, tolerance) << what;
}

// Checks dL/dx and dL/dparameters of one layer for L = sum(G .* layer(x)).
void CheckLayer(Layer<double>* layer, Mat x, Mode mode, uint64_t dropout_seed = 7) {
  Rng rng(3);
  Mat y, aux;
  Rng forward_rng(dropout_seed);
  layer->Forward(x, mode, &forward_rng, &y, &aux);
  const Mat g = RandomMatrix(static_cast<int>(y.rows()), static_cast<int>(y.cols()), &rng);
  auto loss = [&] {
    Rng r(dropout_seed);  // the same dropout mask at every evaluation
    Mat out, scratch;
    layer->Forward(x, mode, &r, &out, &scratch);
    return (g.array() * out.array()).sum();
  };
  for (Parameter<double>& p : layer->parameters()) p.grad.setZero();
  Mat dx;
  layer->Backward(x, y, aux, g, &dx);
  ExpectGradientMatches(loss, &x, dx, "input");
  for (Parameter<double>& p : layer->parameters()) {
    ExpectGradientMatches(loss, &p.value, p.grad, p.name.c_str());
  }
}

TEST(LayerGradientTest, Dense) {
  Rng rng(1);
  Dense<double> dense(5, 3);
  dense.weight() = RandomMatrix(3, 5, &rng);
  dense.bias() = RandomMatrix(3, 1, &rng);
  CheckLayer(&dense, RandomMatrix(5, 4, &rng), Mode::kTrain);
}

TEST(LayerGradientTest, Tanh) {
  Rng rng(2);
  Tanh<double> tanh_layer;
  CheckLayer(&tanh_layer, RandomMatrix(6, 5, &rng, 1.5), Mode::kTrain);
}

TEST(LayerGradientTest, Relu) {
  Rng rng(3);
  Relu<double> relu;
  Mat x = RandomMatrix(6, 5, &rng);
  // Keep entries away from the kink, where the finite difference is meaningless.
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (std::abs(x.data()[i]) < 1e-3) x.data()[i] = 0.5;
  }
  CheckLayer(&relu, x, Mode::kTrain);
}

TEST(LayerGradientTest, PreluIncludingSlope) {
  Rng rng(4);
  Prelu<double> prelu(0.25);
  prelu.parameters()[0].value(0, 0) = 0.3;
  Mat x = RandomMatrix(6, 5, &rng);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (std::abs(x.data()[i]) < 1e-3) x.data()[i] = -0.5;
  }
  CheckLayer(&prelu, x, Mode::kTrain);
}

TEST(LayerGradientTest, DropoutTrainAndEval) {
  Rng rng(5);
  Dropout<double> dropout(0.3);
  CheckLayer(&dropout, RandomMatrix(7, 6, &rng), Mode::kTrain);
  CheckLayer(&dropout, RandomMatrix(7, 6, &rng), Mode::kEval);
}

TEST(LayerGradientTest, SequentialStack) {
  Rng rng(6);
  Sequential<double> net(4, {{.kind = LayerKind::kDense, .in = 4, .out = 6},
                             {.kind = LayerKind::kTanh},
                             {.kind = LayerKind::kDense, .in = 6, .out = 5},
                             {.kind = LayerKind::kDropout, .probability = 0.2},
                             {.kind = LayerKind::kPrelu},
                             {.kind = LayerKind::kDense, .in = 5, .out = 2}});
  for (Parameter<double>* p : net.parameters()) {
    if (p->name != "slope") p->value = RandomMatrix(p->value.rows(), p->value.cols(), &rng, 0.7);
  }
  Mat x = RandomMatrix(4, 3, &rng);
  const Mat g = RandomMatrix(2, 3, &rng);
  auto loss = [&] {
    Rng r(11);
    Tape<double> tape;
    return (g.array() * net.Forward(x, Mode::kTrain, &r, &tape).array()).sum();
  };
  Tape<double> tape;
  Rng r(11);
  net.Forward(x, Mode::kTrain, &r, &tape);
  net.ZeroGrad();
  Mat dx;
  net.Backward(&tape, g, &dx);
  ExpectGradientMatches(loss, &x, dx, "input");
  for (Parameter<double>* p : net.parameters()) {
    ExpectGradientMatches(loss, &p->value, p->grad, p->name.c_str());
  }
  EXPECT_EQ(net.output_size(), 2);
}

TEST(SequentialTest, BackwardWithoutInputGradientGivesSameParameterGradients) {
  Rng rng(8);
  Sequential<double> net(3, {{.kind = LayerKind::kDense, .in = 3, .out = 4},
                             {.kind = LayerKind::kTanh},
                             {.kind = LayerKind::kDense, .in = 4, .out = 1}});
  for (Parameter<double>* p : net.parameters()) {
    p->value = RandomMatrix(p->value.rows(), p->value.cols(), &rng);
  }
  const Mat x = RandomMatrix(3, 5, &rng), g = RandomMatrix(1, 5, &rng);
  Tape<double> tape;
  net.Forward(x, Mode::kEval, &rng, &tape);
  net.ZeroGrad();
  Mat dx;
  net.Backward(&tape, g, &dx);
  std::vector<Mat> with_dx;
  for (Parameter<double>* p : net.parameters()) with_dx.push_back(p->grad);
  net.ZeroGrad();
  net.Backward(&tape, g, nullptr);
  auto params = net.parameters();
  for (size_t i = 0; i < params.size(); ++i) EXPECT_TRUE(params[i]->grad.isApprox(with_dx[i]));
}

// ---- Heads ----------------------------------------------------------------------------------

TEST(CategoricalTest, LogProbAndEntropyGradients) {
  Rng rng(9);
  Mat logits = RandomMatrix(4, 6, &rng, 2.0);
  const std::vector<int32_t> actions = {0, 3, 2, 1, 1, 0};
  const Mat w_lp = RandomMatrix(1, 6, &rng), w_h = RandomMatrix(1, 6, &rng);
  auto loss = [&] {
    Mat lp, logp, h;
    LogSoftmax(logits, &lp);
    CategoricalEvaluate(lp, actions, &logp, &h);
    return (w_lp.array() * logp.array()).sum() + (w_h.array() * h.array()).sum();
  };
  Mat lp, d_logits;
  LogSoftmax(logits, &lp);
  CategoricalBackward(lp, actions, w_lp, w_h, &d_logits);
  ExpectGradientMatches(loss, &logits, d_logits, "logits");
}

TEST(CategoricalTest, LogSoftmaxIsStableAndNormalised) {
  Mat logits(3, 2);
  logits << 1000, -1000, 1001, -1001, 999, -999;
  Mat lp;
  LogSoftmax(logits, &lp);
  ASSERT_TRUE(lp.allFinite());
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(lp.col(j).array().exp().sum(), 1.0, 1e-12);
  Mat logp, h;
  CategoricalEvaluate(lp, std::vector<int32_t>{1, 1}, &logp, &h);
  EXPECT_NEAR(logp(0, 0), lp(1, 0), 0);
  EXPECT_EQ(CategoricalMode(lp, 0), 1);
  EXPECT_EQ(CategoricalMode(lp, 1), 2);
}

TEST(CategoricalTest, SamplingFollowsTheProbabilities) {
  Mat logits(4, 1);
  logits << std::log(0.1), std::log(0.2), std::log(0.3), std::log(0.4);
  Mat lp;
  LogSoftmax(logits, &lp);
  Rng rng(10);
  std::vector<int> counts(4, 0);
  const int n = 100000;
  for (int i = 0; i < n; ++i) ++counts[CategoricalSample(lp, 0, &rng)];
  for (int k = 0; k < 4; ++k) {
    const double p = 0.1 * (k + 1);
    // Five standard deviations of a binomial count.
    EXPECT_NEAR(counts[k], n * p, 5 * std::sqrt(n * p * (1 - p))) << "action " << k;
  }
}

TEST(GaussianTest, LogProbAndEntropyGradients) {
  Rng rng(12);
  Mat mean = RandomMatrix(2, 5, &rng);
  Mat log_std = RandomMatrix(2, 1, &rng, 0.3);
  const Mat actions = RandomMatrix(2, 5, &rng);
  const Mat w_lp = RandomMatrix(1, 5, &rng), w_h = RandomMatrix(1, 5, &rng);
  auto loss = [&] {
    Mat logp;
    GaussianLogProb(mean, log_std, actions, &logp);
    return (w_lp.array() * logp.array()).sum() + w_h.sum() * GaussianEntropy(log_std);
  };
  Mat d_mean, d_log_std = Mat::Zero(2, 1);
  GaussianBackward(mean, log_std, actions, w_lp, w_h, &d_mean, &d_log_std);
  ExpectGradientMatches(loss, &mean, d_mean, "mean");
  ExpectGradientMatches(loss, &log_std, d_log_std, "log_std");
}

TEST(GaussianTest, LogProbMatchesTheDensity) {
  Mat mean(2, 1), log_std(2, 1), a(2, 1), lp;
  mean << 0.5, -1.0;
  log_std << std::log(2.0), std::log(0.5);
  a << 1.5, -1.25;
  GaussianLogProb(mean, log_std, a, &lp);
  auto normal_pdf = [](double x, double mu, double sigma) {
    return std::exp(-0.5 * std::pow((x - mu) / sigma, 2)) / (sigma * std::sqrt(2 * M_PI));
  };
  EXPECT_NEAR(lp(0, 0), std::log(normal_pdf(1.5, 0.5, 2.0) * normal_pdf(-1.25, -1.0, 0.5)), 1e-12);
  // Entropy of N(mu, sigma^2) is 0.5 log(2 pi e sigma^2).
  EXPECT_NEAR(GaussianEntropy(log_std),
              0.5 * std::log(2 * M_PI * M_E * 4.0) + 0.5 * std::log(2 * M_PI * M_E * 0.25), 1e-12);
}

// The density of a = tanh(u), u ~ N(mu, sigma^2), against probability mass over a small
// interval of a (the Gaussian CDF at atanh of its ends) divided by its width: a closed form
// independent of the log-determinant formula, checked near 0 and near the saturated ends.
TEST(GaussianTest, TanhSquashedLogProbMatchesTheMassOfSmallIntervals) {
  const double mu = 0.4, sigma = 0.8;
  // P(lo < u < hi), from the tail it lies in (so that tiny masses keep their digits).
  auto mass_between = [&](double lo, double hi) {
    auto tail = [&](double x) { return 0.5 * std::erfc(x / (sigma * std::sqrt(2.0))); };
    return lo > mu ? tail(lo - mu) - tail(hi - mu) : tail(mu - hi) - tail(mu - lo);
  };
  Mat mean(1, 1), log_std(1, 1);
  mean << mu;
  log_std << std::log(sigma);
  for (const double a : {-0.999, -0.9, -0.3, 0.0, 0.5, 0.95, 0.9999}) {
    Mat u(1, 1), log_det, lp;
    u << std::atanh(a);
    GaussianLogProb(mean, log_std, u, &lp);
    TanhLogDetJacobian(u, &log_det);
    const double h = 1e-6 * (1 - std::abs(a));
    const double mass = mass_between(std::atanh(a - h), std::atanh(a + h));
    EXPECT_NEAR(lp(0, 0) - log_det(0, 0), std::log(mass / (2 * h)), 1e-5) << "a = " << a;
    EXPECT_NEAR(log_det(0, 0), std::log(1 - a * a), 1e-9) << "a = " << a;
  }
  // Stable where 1 - tanh(u)^2 underflows in double: log(4) - 2|u| asymptotically.
  Mat far(2, 1), log_det;
  far << 400.0, -400.0;
  TanhLogDetJacobian(far, &log_det);
  EXPECT_NEAR(log_det(0, 0), 2 * (std::log(4.0) - 2 * 400.0), 1e-9);
}

// ---- Losses ---------------------------------------------------------------------------------

TEST(LossTest, ClippedSurrogateGradientBothReductions) {
  Rng rng(13);
  const int n = 40;
  const Mat old_lp = RandomMatrix(1, n, &rng);
  const Mat adv = RandomMatrix(1, n, &rng);
  Mat lp = old_lp + RandomMatrix(1, n, &rng, 0.3);
  const double clip = 0.2;
  // Move ratios off the clip edges, where the loss has kinks.
  for (int j = 0; j < n; ++j) {
    const double r = std::exp(lp(0, j) - old_lp(0, j));
    if (std::abs(std::abs(r - 1.0) - clip) < 1e-3) lp(0, j) += 0.01;
  }
  for (Reduction reduction : {Reduction::kMean, Reduction::kSum}) {
    auto loss = [&] {
      Mat g;
      return ClippedSurrogateLoss(lp, old_lp, adv, clip, reduction, &g).loss;
    };
    Mat grad;
    const SurrogateStats stats = ClippedSurrogateLoss(lp, old_lp, adv, clip, reduction, &grad);
    ExpectGradientMatches(loss, &lp, grad, "log_prob");
    EXPECT_GT(stats.clip_fraction, 0.0);  // the 0.3 spread puts some ratios outside the band
    EXPECT_LT(stats.clip_fraction, 1.0);
    EXPECT_GT(stats.approx_kl, 0.0);
  }
}

TEST(LossTest, ClippedSurrogateAtTheOldPolicyIsMinusMeanAdvantage) {
  Mat lp(1, 3), adv(1, 3), grad;
  lp << -1.0, -2.0, -0.5;
  adv << 1.0, -2.0, 4.0;
  const SurrogateStats stats = ClippedSurrogateLoss(lp, lp, adv, 0.2, Reduction::kMean, &grad);
  EXPECT_NEAR(stats.loss, -1.0, 1e-12);
  EXPECT_EQ(stats.clip_fraction, 0.0);
  EXPECT_NEAR(stats.approx_kl, 0.0, 1e-15);
  EXPECT_NEAR(grad(0, 2), -4.0 / 3.0, 1e-12);
}

TEST(LossTest, ClippedSurrogateStopsTheGradientOutsideTheBand) {
  Mat lp(1, 2), old_lp(1, 2), adv(1, 2), grad;
  old_lp << 0.0, 0.0;
  lp << std::log(1.5), std::log(0.5);  // both ratios outside [0.8, 1.2]
  adv << 1.0, -1.0;                    // and moved in the direction the advantage rewards
  ClippedSurrogateLoss(lp, old_lp, adv, 0.2, Reduction::kSum, &grad);
  EXPECT_EQ(grad(0, 0), 0.0);
  EXPECT_EQ(grad(0, 1), 0.0);
  adv << -1.0, 1.0;  // moved against the advantage: the unclipped term is the minimum
  ClippedSurrogateLoss(lp, old_lp, adv, 0.2, Reduction::kSum, &grad);
  EXPECT_NEAR(grad(0, 0), 1.5, 1e-12);
  EXPECT_NEAR(grad(0, 1), -0.5, 1e-12);
}

TEST(LossTest, HalfMeanSquaredErrorGradient) {
  Rng rng(14);
  Mat v = RandomMatrix(1, 9, &rng);
  const Mat target = RandomMatrix(1, 9, &rng);
  auto loss = [&] {
    Mat g;
    return HalfMeanSquaredError(v, target, &g);
  };
  Mat grad;
  HalfMeanSquaredError(v, target, &grad);
  ExpectGradientMatches(loss, &v, grad, "value");
}

TEST(LossTest, SmoothL1GradientOnBothBranches) {
  Rng rng(15);
  Mat v = RandomMatrix(1, 12, &rng, 2.0);
  const Mat target = RandomMatrix(1, 12, &rng);
  for (int j = 0; j < 12; ++j) {
    if (std::abs(std::abs(v(0, j) - target(0, j)) - 1.0) < 1e-3) v(0, j) += 0.1;
  }
  auto loss = [&] {
    Mat g;
    return SmoothL1Loss(v, target, &g);
  };
  Mat grad;
  SmoothL1Loss(v, target, &grad);
  ExpectGradientMatches(loss, &v, grad, "value");
  Mat a(1, 2), b(1, 2), g;
  a << 0.5, 3.0;
  b << 0.0, 0.0;
  EXPECT_NEAR(SmoothL1Loss(a, b, &g), (0.125 + 2.5) / 2, 1e-12);
}

// ---- Dropout, init, optimiser -----------------------------------------------------------------

TEST(DropoutTest, TrainZeroesAboutPAndRescalesEvalIsIdentity) {
  Dropout<double> dropout(0.25);
  const Mat x = Mat::Ones(100, 200);
  Mat y, mask;
  Rng rng(16);
  dropout.Forward(x, Mode::kTrain, &rng, &y, &mask);
  const double zero_share = (y.array() == 0).cast<double>().mean();
  EXPECT_NEAR(zero_share, 0.25, 0.01);
  EXPECT_NEAR(y.maxCoeff(), 1.0 / 0.75, 1e-12);
  EXPECT_NEAR(y.mean(), 1.0, 0.02);  // inverted dropout keeps the expectation
  dropout.Forward(x, Mode::kEval, &rng, &y, &mask);
  EXPECT_EQ(y, x);
}

TEST(InitTest, OrthogonalRowsOrColumnsAreOrthonormalTimesGain) {
  Rng rng(17);
  for (auto [rows, cols] : {std::pair{64, 8}, std::pair{4, 64}, std::pair{64, 64}}) {
    Mat w(rows, cols);
    OrthogonalInit(std::sqrt(2.0), &rng, &w);
    const Mat gram = rows >= cols ? Mat(w.transpose() * w) : Mat(w * w.transpose());
    const int k = std::min(rows, cols);
    EXPECT_TRUE(gram.isApprox(2.0 * Mat::Identity(k, k), 1e-10)) << rows << "x" << cols;
  }
  Mat a(8, 8), b(8, 8);
  OrthogonalInit(1.0, &rng, &a);
  OrthogonalInit(1.0, &rng, &b);
  EXPECT_FALSE(a.isApprox(b));  // draws, not a fixed matrix
}

TEST(AdamTest, MatchesTheReferenceUpdate) {
  Parameter<double> p;
  p.Resize(1, 2);
  p.value << 1.0, -2.0;
  Adam<double> adam({&p}, {.learning_rate = 0.1, .beta1 = 0.9, .beta2 = 0.999, .eps = 1e-8});
  // Step 1 with g: m = 0.1 g, v = 0.001 g^2; bias-corrected m/sqrt(v) = sign(g).
  p.grad << 3.0, -0.5;
  adam.Step();
  EXPECT_NEAR(p.value(0, 0), 1.0 - 0.1 * 3.0 / (3.0 + 1e-8), 1e-15);
  EXPECT_NEAR(p.value(0, 1), -2.0 + 0.1 * 0.5 / (0.5 + 1e-8), 1e-15);
  const Mat after_first = p.value;
  // Step 2 with g2, computed by hand from the same recurrences.
  p.grad << 1.0, 1.0;
  adam.Step();
  for (int i = 0; i < 2; ++i) {
    const double g1 = i == 0 ? 3.0 : -0.5, g2 = 1.0;
    const double m = 0.9 * (0.1 * g1) + 0.1 * g2;
    const double v = 0.999 * (0.001 * g1 * g1) + 0.001 * g2 * g2;
    const double m_hat = m / (1 - 0.81), v_hat = v / (1 - 0.999 * 0.999);
    EXPECT_NEAR(p.value(0, i), after_first(0, i) - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8), 1e-12);
  }
  EXPECT_EQ(adam.steps(), 2);
}

TEST(AdamTest, EpsilonIsConfigurable) {
  Parameter<double> p;
  p.Resize(1, 1);
  p.grad(0, 0) = 1e-3;
  Adam<double> adam({&p}, {.learning_rate = 1.0, .eps = 1e-3});
  adam.Step();
  EXPECT_NEAR(p.value(0, 0), -1e-3 / (1e-3 + 1e-3), 1e-9);
}

TEST(ClipGradNormTest, ScalesOnlyAboveTheLimit) {
  Parameter<double> a, b;
  a.Resize(1, 2);
  b.Resize(1, 1);
  a.grad << 3.0, 0.0;
  b.grad << 4.0;
  EXPECT_NEAR(ClipGradNorm<double>({&a, &b}, 10.0), 5.0, 1e-12);
  EXPECT_EQ(a.grad(0, 0), 3.0);  // below the limit: untouched
  EXPECT_NEAR(ClipGradNorm<double>({&a, &b}, 1.0), 5.0, 1e-12);
  const double norm_after = std::sqrt(a.grad.squaredNorm() + b.grad.squaredNorm());
  EXPECT_NEAR(norm_after, 1.0, 1e-6);
  EXPECT_NEAR(a.grad(0, 0) / b.grad(0, 0), 0.75, 1e-12);  // direction kept
}

}  // namespace
}  // namespace lander::nn
