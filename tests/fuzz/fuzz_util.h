// Copyright 2026 The Lunar Lander Service Authors.
//
// What the fuzz targets share. A failed FUZZ_CHECK prints what broke and aborts, which
// libFuzzer reports as a crash and saves the input as a reproducer; unlike assert() it holds
// whatever NDEBUG says, since the build type of a fuzz build is the caller's choice.

#ifndef LANDER_TESTS_FUZZ_FUZZ_UTIL_H_
#define LANDER_TESTS_FUZZ_FUZZ_UTIL_H_

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <span>

#define FUZZ_CHECK(cond, ...)                                                             \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n  ", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                                  \
      std::fprintf(stderr, "\n");                                                         \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)

namespace lander::fuzz {

// Any range of floating-point values (std::vector, std::span, protobuf RepeatedField).
template <typename Range>
bool AllFinite(const Range& values) {
  for (auto v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// Mostly `usual`, sometimes NaN, infinity, any double, or a value near the usual ranges.
inline double PickDouble(FuzzedDataProvider& in, double usual) {
  switch (in.ConsumeIntegralInRange(0, 6)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return in.ConsumeBool() ? std::numeric_limits<double>::infinity()
                              : -std::numeric_limits<double>::infinity();
    case 2:
      return in.ConsumeFloatingPoint<double>();
    case 3:
      return in.ConsumeFloatingPointInRange(-20.0, 40.0);
    default:
      return usual;
  }
}

}  // namespace lander::fuzz

#endif  // LANDER_TESTS_FUZZ_FUZZ_UTIL_H_
