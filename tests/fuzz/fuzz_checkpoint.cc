// Copyright 2026 The Lunar Lander Service Authors.
//
// Fuzzes what `lander-train train --resume FILE` and `lander-train eval --checkpoint FILE`
// read: the input is written to a file and handed to Train (resuming) and to Evaluate,
// exactly as the command line does, with an env factory that refuses to make envs, so each
// call returns right after everything the checkpoint decides (settings, networks, tensors,
// optimiser state, RNG, counters, history) has been parsed and restored. Half the inputs get
// their CRC-32 recomputed first, so the fuzzer also reaches the parsing behind the checksum.
//
// Checks: no crash, no sanitizer report, no allocation beyond libFuzzer's limit (-rss_limit_mb,
// -malloc_limit_mb), and every refusal is a Status with a code other than OK and a message.

#include <spdlog/spdlog.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "tests/fuzz/fuzz_util.h"
#include "trainer/envs.h"
#include "trainer/evaluate.h"
#include "trainer/train.h"

namespace lander::trainer {
namespace {

// Stands in for the env server: the checkpoint has been fully read when envs are asked for.
class NoEnvs final : public EnvFactory {
 public:
  Status Make(const EnvOptions&, int, std::unique_ptr<VectorEnv>*) override {
    return Status::FailedPrecondition("fuzz: no envs");
  }
  std::string Describe() const override { return "no envs"; }
};

const std::string& InputPath() {
  static const std::string path = "/tmp/lander_fuzz_checkpoint." + std::to_string(::getpid());
  return path;
}

void CheckRefusal(const Status& status) {
  FUZZ_CHECK(!status.ok(), "an env factory that refuses everything let the call succeed");
  FUZZ_CHECK(!status.message().empty(), "refused with code %d and no message",
             static_cast<int>(status.code()));
}

}  // namespace
}  // namespace lander::trainer

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);  // "resuming ..." per input would drown the output
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lander::trainer;
  std::string bytes(reinterpret_cast<const char*>(data), size);
  // The first byte chooses whether the CRC is made right (it is not part of the file).
  const bool fix_crc = !bytes.empty() && (bytes[0] & 1) != 0;
  if (!bytes.empty()) bytes.erase(0, 1);
  if (fix_crc && bytes.size() >= 4) {
    const uint32_t crc = static_cast<uint32_t>(crc32(
        0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size() - 4)));
    std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
  }
  {
    std::ofstream file(InputPath(), std::ios::binary | std::ios::trunc);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  NoEnvs envs;
  std::ostringstream sink;

  TrainOptions train;
  train.resume_from = InputPath();
  train.retry_timeout_seconds = 0;
  train.plot = false;
  train.out = &sink;
  TrainResult trained;
  CheckRefusal(Train(train, &envs, /*metrics=*/nullptr, /*stop=*/nullptr, &trained));

  EvalOptions eval;
  eval.checkpoint = InputPath();
  eval.episodes = 1;
  eval.out = &sink;
  EvalResult evaluated;
  CheckRefusal(Evaluate(eval, &envs, &evaluated));
  return 0;
}
