// Copyright 2026 The Lunar Lander Service Authors.
//
// Resumable envs (issue 17, docs/server.md "Resumable envs"): the bytes of
// lander.v1.EpisodeStart, and the checks a Make with resume entries passes before any replay.
//
// An env's episode is a function of its RNG state where the episode began, its options and
// the actions since. EpisodeStart.state carries that RNG state, bound to this server build
// and to the vector's spec, in a versioned layout (all integers little-endian):
//   byte  0       format version (kEpisodeStartFormat)
//   bytes 1..8    FNV-1a 64 of BuildId()
//   bytes 9..16   SpecFingerprint of the vector (options that shape physics, autoreset mode)
//   bytes 17..48  PCG64 state (low, high 64 bits), then its increment (low, high)
//   byte  49      has_uint32 (0 or 1)
//   bytes 50..53  uinteger (the buffered high half of the last 64-bit draw)
// A reader refuses any other length or version, so a later layout gets a new version.
//
// Thread-safety: pure functions; BuildId() is computed once, thread-safely.

#ifndef LANDER_SERVER_RESUME_H_
#define LANDER_SERVER_RESUME_H_

#include <google/protobuf/repeated_ptr_field.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/sim/numpy_random.h"
#include "server/sim/status.h"
#include "server/sim/vector_env.h"

namespace lander::server {

inline constexpr uint8_t kEpisodeStartFormat = 1;
inline constexpr size_t kEpisodeStartSize = 54;

// What may change the physics between two builds: the server version, the compiler and its
// version, the target processor and -march level, the build type (optimisation changes
// floating-point contraction), and the Box2D version linked at run time. E.g.
// "lander-server 0.1.0; GCC 12.2.0; x86_64 -march=x86-64-v3; Release; box2d 2.4.1".
// Reported as Spec.build_id.
const std::string& BuildId();

// What shapes an episode besides its RNG state and actions (render does not).
uint64_t SpecFingerprint(const VectorEnvSpec& spec);

struct EpisodeStartRecord {
  Pcg64State rng;
  uint64_t spec_fingerprint = 0;
};

// Overwrites *out with the bytes (reusing its capacity).
void EncodeEpisodeStart(const EpisodeStartRecord& record, std::string* out);
// INVALID_ARGUMENT for a wrong length or version, bytes of another build, or an invalid
// PCG64 state (even increment, has_uint32 not 0/1).
Status DecodeEpisodeStart(std::string_view bytes, EpisodeStartRecord* out);

// Checks the resume entries of a Make for `spec`: one per env, each decodable, of this build
// and spec, with at most max_episode_steps actions of the vector's kind and valid values, and
// an expected observation of 8 floats. INVALID_ARGUMENT naming the env otherwise. On success
// (*starts)[i] is env i's RNG state.
Status ValidateResume(const VectorEnvSpec& spec,
                      const google::protobuf::RepeatedPtrField<v1::EnvResume>& resume,
                      std::vector<Pcg64State>* starts);

}  // namespace lander::server

#endif  // LANDER_SERVER_RESUME_H_
