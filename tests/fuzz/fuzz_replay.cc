// Copyright 2026 The Lunar Lander Service Authors.
//
// Fuzzes what `lander-sim replay --reference FILE` reads: the input is written to a file and
// replayed by ReplayReferenceFile, as the command does. A recorded-episodes file is JSONL
// whose cases carry options, a seed and per-step actions, so arbitrary files reach the JSON
// parser, the option checks and the simulator. Checks: no crash, no sanitizer report, no
// uncaught exception, and a refusal always has a message.

#include <unistd.h>

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "server/sim/tools/replay.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/lander_fuzz_replay." + std::to_string(::getpid());
  {
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  std::vector<lander::CaseReplay> cases;
  const lander::Status status = lander::ReplayReferenceFile(path, &cases);
  FUZZ_CHECK(status.ok() || !status.message().empty(), "refused with code %d and no message",
             static_cast<int>(status.code()));
  return 0;
}
