// Copyright 2026 The Lunar Lander Service Authors.

#include "client/tools/bench_support.h"

#include <algorithm>
#include <cmath>

namespace lander::bench {

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double MicrosSince(Clock::time_point start) {
  return std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

ActionSource::ActionSource(uint64_t seed, int num_envs, bool continuous)
    : state_(seed * 0x9E3779B97F4A7C15ull + 1),
      continuous_(continuous),
      discrete_(continuous ? 0 : num_envs),
      floats_(continuous ? num_envs * kContinuousActionSize : 0) {}

void ActionSource::Next() {
  for (int32_t& a : discrete_) a = static_cast<int32_t>(Draw() >> 62);
  for (float& a : floats_) a = static_cast<float>(Draw() >> 40) / 8388608.0f - 1.0f;
}

uint64_t ActionSource::Draw() {
  state_ ^= state_ >> 12;
  state_ ^= state_ << 25;
  state_ ^= state_ >> 27;
  return state_ * 0x2545F4914F6CDD1Dull;
}

Status StepOnce(VectorEnv* env, ActionSource* actions, VectorStep* out) {
  actions->Next();
  return actions->continuous() ? env->StepContinuous(actions->floats(), out)
                               : env->StepDiscrete(actions->discrete(), out);
}

Percentiles Summarize(std::vector<double> micros) {
  Percentiles p;
  p.n = micros.size();
  if (micros.empty()) return p;
  std::sort(micros.begin(), micros.end());
  auto rank = [&](double q) {
    const size_t i = static_cast<size_t>(std::ceil(q * static_cast<double>(p.n)));
    return micros[std::clamp<size_t>(i, 1, p.n) - 1];
  };
  p.p50 = rank(0.50);
  p.p90 = rank(0.90);
  p.p99 = rank(0.99);
  for (double m : micros) p.mean += m / static_cast<double>(p.n);
  return p;
}

}  // namespace lander::bench
