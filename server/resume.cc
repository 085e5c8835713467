// Copyright 2026 The Lunar Lander Service Authors.

#include "server/resume.h"

#include <box2d/box2d.h>

#include <bit>
#include <cmath>

#include "server/server_config.h"

#ifndef LANDER_BUILD_ARCH
#define LANDER_BUILD_ARCH "unknown"
#endif
#ifndef LANDER_BUILD_TYPE
#define LANDER_BUILD_TYPE "unknown"
#endif

namespace lander::server {
namespace {

#if defined(__clang__)
constexpr std::string_view kCompiler = "clang " __clang_version__;
#elif defined(__GNUC__)
constexpr std::string_view kCompiler = "GCC " __VERSION__;
#else
constexpr std::string_view kCompiler = "unknown compiler";
#endif

class Fnv1a {
 public:
  void Add(uint64_t v) {
    for (int k = 0; k < 8; ++k) AddByte(static_cast<uint8_t>(v >> (8 * k)));
  }
  void Add(std::string_view s) {
    for (char c : s) AddByte(static_cast<uint8_t>(c));
  }
  void Add(double d) { Add(std::bit_cast<uint64_t>(d)); }
  uint64_t value() const { return h_; }

 private:
  void AddByte(uint8_t b) { h_ = (h_ ^ b) * 1099511628211ull; }
  uint64_t h_ = 14695981039346656037ull;
};

uint64_t BuildHash() {
  static const uint64_t hash = [] {
    Fnv1a h;
    h.Add(BuildId());
    return h.value();
  }();
  return hash;
}

void PutU64(uint64_t v, std::string* out) {
  for (int k = 0; k < 8; ++k) out->push_back(static_cast<char>(v >> (8 * k)));
}

uint64_t GetU64(const unsigned char* p) {
  uint64_t v = 0;
  for (int k = 0; k < 8; ++k) v |= static_cast<uint64_t>(p[k]) << (8 * k);
  return v;
}

void PutU128(Uint128 v, std::string* out) {
  PutU64(static_cast<uint64_t>(v), out);
  PutU64(static_cast<uint64_t>(v >> 64), out);
}

Uint128 GetU128(const unsigned char* p) {
  return (static_cast<Uint128>(GetU64(p + 8)) << 64) | GetU64(p);
}

std::string EnvName(int i) { return "resume[" + std::to_string(i) + "]"; }

Status ValidateActions(const VectorEnvSpec& spec, int i, const v1::EnvResume& entry) {
  const bool continuous = spec.options.continuous;
  if (continuous ? entry.discrete_actions_size() > 0 : entry.continuous_actions_size() > 0) {
    return Status::InvalidArgument(EnvName(i) + " carries " +
                                   (continuous ? "discrete" : "continuous") + " actions for a " +
                                   (continuous ? "continuous" : "discrete") + " vector");
  }
  if (continuous && entry.continuous_actions_size() % kContinuousActionSize != 0) {
    return Status::InvalidArgument(EnvName(i) +
                                   " has an odd number of continuous action values: send "
                                   "[main, lateral] per step");
  }
  const int steps = continuous ? entry.continuous_actions_size() / kContinuousActionSize
                               : entry.discrete_actions_size();
  if (steps > spec.options.max_episode_steps) {
    return Status::InvalidArgument(
        EnvName(i) + " has " + std::to_string(steps) + " actions, more than an episode of " +
        std::to_string(spec.options.max_episode_steps) + " steps (max_episode_steps) can have");
  }
  for (int a : entry.discrete_actions()) {
    if (a < 0 || a >= kNumDiscreteActions) {
      return Status::InvalidArgument(EnvName(i) + " has the discrete action " + std::to_string(a) +
                                     ", outside 0..3");
    }
  }
  for (float a : entry.continuous_actions()) {
    if (!std::isfinite(a)) {
      return Status::InvalidArgument(EnvName(i) + " has a continuous action that is not finite");
    }
  }
  return Status::Ok();
}

}  // namespace

const std::string& BuildId() {
  static const std::string id = [] {
    std::string s = "lander-server " + std::string(kServerVersion) + "; " + std::string(kCompiler) +
                    "; " LANDER_BUILD_ARCH "; " LANDER_BUILD_TYPE;
    s += "; box2d " + std::to_string(b2_version.major) + "." + std::to_string(b2_version.minor) +
         "." + std::to_string(b2_version.revision);
    return s;
  }();
  return id;
}

uint64_t SpecFingerprint(const VectorEnvSpec& spec) {
  const EnvOptions& o = spec.options;
  Fnv1a h;
  h.Add(static_cast<uint64_t>(o.continuous));
  h.Add(o.gravity);
  h.Add(static_cast<uint64_t>(o.enable_wind));
  h.Add(o.wind_power);
  h.Add(o.turbulence_power);
  h.Add(static_cast<uint64_t>(o.max_episode_steps));
  h.Add(static_cast<uint64_t>(spec.autoreset));
  return h.value();
}

void EncodeEpisodeStart(const EpisodeStartRecord& record, std::string* out) {
  out->clear();
  out->push_back(static_cast<char>(kEpisodeStartFormat));
  PutU64(BuildHash(), out);
  PutU64(record.spec_fingerprint, out);
  PutU128(record.rng.state, out);
  PutU128(record.rng.inc, out);
  out->push_back(static_cast<char>(record.rng.has_uint32 ? 1 : 0));
  for (int k = 0; k < 4; ++k) out->push_back(static_cast<char>(record.rng.uinteger >> (8 * k)));
}

Status DecodeEpisodeStart(std::string_view bytes, EpisodeStartRecord* out) {
  if (bytes.empty() || static_cast<uint8_t>(bytes[0]) != kEpisodeStartFormat) {
    return Status::InvalidArgument(
        "episode_start is not in a format this server reads (version " +
        (bytes.empty() ? std::string("missing") : std::to_string(static_cast<uint8_t>(bytes[0]))) +
        ", this server reads " + std::to_string(kEpisodeStartFormat) +
        "): send the bytes exactly as an EpisodeStart gave them");
  }
  if (bytes.size() != kEpisodeStartSize) {
    return Status::InvalidArgument("episode_start has " + std::to_string(bytes.size()) +
                                   " bytes, not " + std::to_string(kEpisodeStartSize) +
                                   ": send the bytes exactly as an EpisodeStart gave them");
  }
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  if (GetU64(p + 1) != BuildHash()) {
    return Status::InvalidArgument(
        "episode_start was written by another server build (this one is '" + BuildId() +
        "'): start new episodes");
  }
  out->spec_fingerprint = GetU64(p + 9);
  out->rng.state = GetU128(p + 17);
  out->rng.inc = GetU128(p + 33);
  out->rng.uinteger = static_cast<uint32_t>(p[50]) | static_cast<uint32_t>(p[51]) << 8 |
                      static_cast<uint32_t>(p[52]) << 16 | static_cast<uint32_t>(p[53]) << 24;
  if (p[49] > 1 || (out->rng.inc & 1) == 0) {
    return Status::InvalidArgument("episode_start holds no valid PCG64 state: it was altered");
  }
  out->rng.has_uint32 = p[49] == 1;
  return Status::Ok();
}

Status ValidateResume(const VectorEnvSpec& spec,
                      const google::protobuf::RepeatedPtrField<v1::EnvResume>& resume,
                      std::vector<Pcg64State>* starts) {
  if (resume.size() != spec.num_envs) {
    return Status::InvalidArgument("got " + std::to_string(resume.size()) +
                                   " resume entries for num_envs = " +
                                   std::to_string(spec.num_envs) + ": send exactly one per env");
  }
  const uint64_t fingerprint = SpecFingerprint(spec);
  starts->resize(resume.size());
  for (int i = 0; i < resume.size(); ++i) {
    const v1::EnvResume& entry = resume[i];
    EpisodeStartRecord record;
    if (Status s = DecodeEpisodeStart(entry.episode_start(), &record); !s.ok()) {
      return Status::InvalidArgument(EnvName(i) + ": " + s.message());
    }
    if (record.spec_fingerprint != fingerprint) {
      return Status::InvalidArgument(
          EnvName(i) +
          ": episode_start belongs to a vector with other options or another autoreset mode: "
          "make with the original vector's options and mode");
    }
    LANDER_RETURN_IF_ERROR(ValidateActions(spec, i, entry));
    if (entry.expected_observation_size() != kObservationSize) {
      return Status::InvalidArgument(EnvName(i) + " has " +
                                     std::to_string(entry.expected_observation_size()) +
                                     " expected_observation values, not 8");
    }
    (*starts)[i] = record.rng;
  }
  return Status::Ok();
}

}  // namespace lander::server
