// Copyright 2026 The Lunar Lander Service Authors.
//
// The generator against NumPy's own streams (recorded with NumPy 1.24): bit-exact.

#include "server/sim/numpy_random.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace lander {
namespace {

TEST(NumpyRandomTest, MatchesNumpyStreamsBitForBit) {
  std::ifstream in(std::string(LANDER_TEST_DATA_DIR) + "/numpy_pcg64_streams.jsonl");
  ASSERT_TRUE(in) << "missing tests/data/numpy_pcg64_streams.jsonl";
  std::string line;
  int seeds = 0;
  while (std::getline(in, line)) {
    const nlohmann::json c = nlohmann::json::parse(line);
    const uint64_t seed = c["seed"].get<uint64_t>();
    NumpyGenerator uniform(seed);
    for (const auto& want : c["uniform01"]) {
      // Python's repr round-trips, so the parsed double is NumPy's exact value.
      EXPECT_EQ(uniform.Random(), std::stod(want.get<std::string>())) << "seed " << seed;
    }
    NumpyGenerator integers(seed);
    for (const auto& want : c["integers_m9999_9999"]) {
      EXPECT_EQ(integers.Integers(-9999, 9999), want.get<int64_t>()) << "seed " << seed;
    }
    ++seeds;
  }
  EXPECT_GE(seeds, 3);
}

TEST(NumpyRandomTest, UniformScalesTheUnitDraw) {
  NumpyGenerator a(42), b(42);
  for (int i = 0; i < 100; ++i) {
    const double u = a.Random();
    EXPECT_EQ(b.Uniform(-1.0, 1.0), -1.0 + 2.0 * u);
  }
}

TEST(NumpyRandomTest, Uint32BufferHandsOutBothHalves) {
  Pcg64 a(7), b(7);
  const uint64_t full = a.NextUint64();
  EXPECT_EQ(b.NextUint32(), static_cast<uint32_t>(full));
  EXPECT_EQ(b.NextUint32(), static_cast<uint32_t>(full >> 32));
  // A 64-bit draw does not consume the buffer.
  Pcg64 c(7);
  (void)c.NextUint32();
  EXPECT_EQ(c.NextUint64(), a.NextUint64());
}

TEST(NumpyRandomTest, LargeSeedsUseTwoEntropyWords) {
  // 2^32 + 1 and 1 differ only in the high word; they must give different streams.
  NumpyGenerator lo(1), hi((uint64_t{1} << 32) + 1);
  EXPECT_NE(lo.Random(), hi.Random());
}

TEST(NumpyRandomTest, EntropySeedsDiffer) {
  NumpyGenerator a = NumpyGenerator::FromEntropy();
  NumpyGenerator b = NumpyGenerator::FromEntropy();
  EXPECT_NE(a.Random(), b.Random());
}

TEST(NumpyRandomTest, IntegersStayInRange) {
  NumpyGenerator g(3);
  for (int i = 0; i < 10000; ++i) {
    const int64_t v = g.Integers(-9999, 9999);
    ASSERT_GE(v, -9999);
    ASSERT_LT(v, 9999);
  }
  EXPECT_EQ(g.Integers(5, 6), 5);
}

}  // namespace
}  // namespace lander
