// Copyright 2026 The Lunar Lander Service Authors.
//
// The checkpoint file of lander-train: a versioned header, a JSON document (preset, settings,
// network description, counters, RNG state, history) and named float tensors (weights and
// optimiser moments), closed by a CRC-32 of everything before it.
//
//   bytes  0..7   magic "LANDERCK"
//          8..11  format version (uint32, little-endian), kCheckpointFormatVersion
//         12..19  JSON length n (uint64), then n bytes of JSON
//                 tensor count (uint32), then per tensor: name length (uint32), name,
//                 rows (uint32), cols (uint32), rows*cols float32 in column-major order
//   last 4 bytes  CRC-32 (zlib) of all bytes before it
//
// Writes are atomic: the file is written under a temporary name in the same directory,
// flushed to disk, and renamed over the target, so a crash leaves the old checkpoint or the
// new one, never a torn file.
//
// Thread-safety: free functions; concurrent writers of one path race on the rename.

#ifndef LANDER_TRAINER_CHECKPOINT_H_
#define LANDER_TRAINER_CHECKPOINT_H_

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "server/sim/status.h"
#include "trainer/nn/types.h"

namespace lander::trainer {

inline constexpr uint32_t kCheckpointFormatVersion = 1;

struct Checkpoint {
  nlohmann::json header;
  std::map<std::string, nn::Matrix<float>> tensors;
};

// INTERNAL if the file cannot be written (the message names the path and the OS error).
Status WriteCheckpoint(const std::string& path, const Checkpoint& checkpoint);

// NOT_FOUND if the file cannot be opened; INVALID_ARGUMENT if it is not a lander-train
// checkpoint; FAILED_PRECONDITION if its format version is not the one this build reads;
// DATA_LOSS if it is truncated or damaged (CRC mismatch, bad lengths, bad JSON).
Status ReadCheckpoint(const std::string& path, Checkpoint* checkpoint);

// Copies tensor `name` into `out`, which must already have the shape the network expects:
// NOT_FOUND if it is missing, FAILED_PRECONDITION on a shape mismatch.
Status RestoreTensor(const Checkpoint& checkpoint, const std::string& name, nn::Matrix<float>* out);

// Compares two checkpoints for `lander-train compare`: every tensor bit for bit and the JSON
// header with its wall-clock fields (counters.wall_seconds, counters.solved_at_wall_seconds)
// left out. OK if they match; FAILED_PRECONDITION naming the first difference otherwise.
Status CompareCheckpoints(const Checkpoint& a, const Checkpoint& b);

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_CHECKPOINT_H_
