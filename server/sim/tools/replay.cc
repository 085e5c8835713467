// Copyright 2026 The Lunar Lander Service Authors.

#include "server/sim/tools/replay.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "server/sim/lunar_lander.h"

namespace lander {
namespace {

using nlohmann::json;

// The recorder wrote floats with Python's repr as strings, so strtod round-trips them exactly.
// A malformed file throws (json::exception, or std::logic_error from stod); ReplayReferenceFile
// turns that into DATA_LOSS naming the line.
double Num(const json& v) {
  return v.is_string() ? std::stod(v.get<std::string>()) : v.get<double>();
}

// Integers must be JSON integers in range: converting an arbitrary double to an integer type
// is undefined behaviour.
template <typename Int>
Int Integer(const json& v, const char* what) {
  if (v.is_number_unsigned() && std::in_range<Int>(v.get<uint64_t>())) return v.get<Int>();
  if (v.is_number_integer() && !v.is_number_unsigned() && std::in_range<Int>(v.get<int64_t>())) {
    return v.get<Int>();
  }
  throw std::invalid_argument(std::string(what) + " is not an integer in range");
}

EnvOptions ParseOptions(const json& o) {
  EnvOptions options;
  if (o.contains("continuous")) options.continuous = o["continuous"].get<bool>();
  if (o.contains("gravity")) options.gravity = Num(o["gravity"]);
  if (o.contains("enable_wind")) options.enable_wind = o["enable_wind"].get<bool>();
  if (o.contains("wind_power")) options.wind_power = Num(o["wind_power"]);
  if (o.contains("turbulence_power")) options.turbulence_power = Num(o["turbulence_power"]);
  return options;
}

double ObsDiff(const Observation& ours, const json& ref) {
  double d = 0.0;
  for (int k = 0; k < kObservationSize; ++k) {
    d = std::max(d, std::fabs(static_cast<double>(ours[k]) - Num(ref.at(k))));
  }
  return d;
}

EpisodeReplay ReplayEpisode(LunarLander& env, const json& episode, std::optional<uint64_t> seed) {
  EpisodeReplay r;
  const Observation first = env.Reset(seed);

  const json& terrain = episode.at("terrain_y");
  r.terrain_match = terrain.size() == env.terrain_y().size();
  for (size_t i = 0; i < terrain.size() && i < env.terrain_y().size(); ++i) {
    r.terrain_max_diff =
        std::max(r.terrain_max_diff, std::fabs(env.terrain_y()[i] - Num(terrain[i])));
  }
  r.terrain_match = r.terrain_match && r.terrain_max_diff <= 1e-9;
  if (episode.contains("wind_idx_after_reset")) {
    r.wind_match =
        env.wind_idx() == Integer<int64_t>(episode.at("wind_idx_after_reset"), "wind_idx") &&
        env.torque_idx() == Integer<int64_t>(episode.at("torque_idx_after_reset"), "torque_idx");
  }
  r.reset_obs_diff = ObsDiff(first, episode.at("reset_obs"));
  r.ref_return = Num(episode.at("return"));

  const json& steps = episode.at("steps");
  r.steps = static_cast<int>(steps.size());
  r.ref_end_step = r.steps;
  if (!steps.empty()) {
    r.ref_terminated = steps.back().at("term").get<bool>();
    r.ref_truncated = steps.back().at("trunc").get<bool>();
  }
  // Every recorded action is replayed, also past our own end, so the RNG stream stays in step
  // with the reference for the unseeded episode that follows.
  for (int t = 0; t < r.steps; ++t) {
    const json& s = steps.at(t);
    StepResult out;
    Status status = env.options().continuous
                        ? env.StepContinuous(Num(s.at("a").at(0)), Num(s.at("a").at(1)), &out)
                        : env.StepDiscrete(Integer<int>(s.at("a"), "a discrete action"), &out);
    if (!status.ok()) break;
    const double d = ObsDiff(out.observation, s.at("obs"));
    const int step = t + 1;
    if (step <= 10) {
      r.max_obs_diff_10 = std::max(r.max_obs_diff_10, d);
      r.max_reward_diff_10 = std::max(r.max_reward_diff_10, std::fabs(out.reward - Num(s.at("r"))));
    }
    if (step <= 50) r.max_obs_diff_50 = std::max(r.max_obs_diff_50, d);
    r.max_obs_diff_all = std::max(r.max_obs_diff_all, d);
    if (d > 2e-4 && r.first_step_over_2e4 < 0) r.first_step_over_2e4 = step;
    if (r.our_end_step < 0) {
      r.our_return += out.reward;
      if (out.terminated || out.truncated) {
        r.our_end_step = step;
        r.our_terminated = out.terminated;
        r.our_truncated = out.truncated;
      }
    }
  }
  r.end_agrees = r.our_end_step == r.ref_end_step && r.our_terminated == r.ref_terminated &&
                 r.our_truncated == r.ref_truncated;
  return r;
}

// Replays one line of the file (a case). Throws on a malformed case; see Num.
Status ReplayCase(const json& c, CaseReplay* result) {
  result->options = ParseOptions(c.value("options", json::object()));
  const uint64_t seed = Integer<uint64_t>(c.at("seed"), "seed");
  std::unique_ptr<LunarLander> env;
  LANDER_RETURN_IF_ERROR(LunarLander::Create(result->options, &env));  // validates the options
  result->label = "seed " + std::to_string(seed) + " " + c.value("policy", std::string("?")) +
                  (result->options.continuous ? " continuous" : " discrete");
  if (result->options.enable_wind) result->label += " wind";
  if (result->options.gravity != -10.0) {
    result->label += " gravity " + std::to_string(static_cast<int>(result->options.gravity));
  }
  bool first = true;
  for (const json& episode : c.at("episodes")) {
    result->episodes.push_back(
        ReplayEpisode(*env, episode, first ? std::optional<uint64_t>(seed) : std::nullopt));
    first = false;
  }
  return Status::Ok();
}

}  // namespace

Status ReplayReferenceFile(const std::string& path, std::vector<CaseReplay>* out) {
  std::ifstream in(path);
  if (!in) return Status::NotFound("cannot open reference file " + path);
  out->clear();
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_no);
    const json c = json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (c.is_discarded() || !c.is_object() || !c.contains("episodes")) {
      return Status::DataLoss(where + " is not a reference case");
    }
    CaseReplay result;
    try {
      const Status status = ReplayCase(c, &result);
      if (!status.ok()) return Status(status.code(), where + ": " + status.message());
    } catch (const std::exception& e) {  // json::exception, or stod's logic_error
      return Status::DataLoss(where + " is not a well-formed reference case: " + e.what());
    }
    out->push_back(std::move(result));
  }
  return Status::Ok();
}

}  // namespace lander
