// Copyright 2026 The Lunar Lander Service Authors.
//
// Constants and formulas follow NumPy 1.24's bit_generator.pyx (SeedSequence), pcg64.h and
// distributions.c (Lemire's bounded integers); checked against NumPy's own streams in
// tests/sim/numpy_random_test.cc.

#include "server/sim/numpy_random.h"

#include <random>
#include <vector>

namespace lander {
namespace {

constexpr uint32_t kInitA = 0x43b0d7e5;
constexpr uint32_t kMultA = 0x931e8875;
constexpr uint32_t kInitB = 0x8b51f9dd;
constexpr uint32_t kMultB = 0x58f38ded;
constexpr uint32_t kMixMultL = 0xca01f9dd;
constexpr uint32_t kMixMultR = 0x4973f715;
constexpr int kXShift = 16;
constexpr int kPoolSize = 4;

// hashmix() advances the running hash constant it shares with later calls.
uint32_t HashMix(uint32_t value, uint32_t& hash_const) {
  value ^= hash_const;
  hash_const *= kMultA;
  value *= hash_const;
  value ^= value >> kXShift;
  return value;
}

uint32_t Mix(uint32_t x, uint32_t y) {
  uint32_t r = kMixMultL * x - kMixMultR * y;
  r ^= r >> kXShift;
  return r;
}

constexpr Uint128 kPcgMultiplier =
    (static_cast<Uint128>(0x2360ED051FC65DA4ULL) << 64) | 0x4385DF649FCCF645ULL;

}  // namespace

std::array<uint32_t, 8> SeedSequenceState8(std::span<const uint32_t> entropy) {
  std::array<uint32_t, kPoolSize> pool{};
  uint32_t hash_const = kInitA;
  for (int i = 0; i < kPoolSize; ++i) {
    pool[i] = HashMix(i < static_cast<int>(entropy.size()) ? entropy[i] : 0u, hash_const);
  }
  for (int src = 0; src < kPoolSize; ++src) {
    for (int dst = 0; dst < kPoolSize; ++dst) {
      if (src != dst) pool[dst] = Mix(pool[dst], HashMix(pool[src], hash_const));
    }
  }
  for (size_t src = kPoolSize; src < entropy.size(); ++src) {
    for (int dst = 0; dst < kPoolSize; ++dst) {
      pool[dst] = Mix(pool[dst], HashMix(entropy[src], hash_const));
    }
  }
  std::array<uint32_t, 8> state{};
  uint32_t c = kInitB;
  for (size_t i = 0; i < state.size(); ++i) {
    uint32_t d = pool[i % kPoolSize];
    d ^= c;
    c *= kMultB;
    d *= c;
    d ^= d >> kXShift;
    state[i] = d;
  }
  return state;
}

Pcg64::Pcg64(uint64_t seed) {
  // NumPy splits a non-negative int into 32-bit words, least significant first, at least one.
  std::array<uint32_t, 2> words = {static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)};
  Seed(std::span<const uint32_t>(words.data(), (seed >> 32) != 0 ? 2 : 1));
}

Pcg64::Pcg64(std::span<const uint32_t> entropy) { Seed(entropy); }

void Pcg64::Seed(std::span<const uint32_t> entropy) {
  const std::array<uint32_t, 8> s = SeedSequenceState8(entropy);
  auto u64 = [&](int k) { return (static_cast<uint64_t>(s[2 * k + 1]) << 32) | s[2 * k]; };
  const Uint128 initstate = (static_cast<Uint128>(u64(0)) << 64) | u64(1);
  const Uint128 initseq = (static_cast<Uint128>(u64(2)) << 64) | u64(3);
  inc_ = (initseq << 1) | 1;
  state_ = 0;
  state_ = state_ * kPcgMultiplier + inc_;
  state_ += initstate;
  state_ = state_ * kPcgMultiplier + inc_;
  has_uint32_ = false;
  uinteger_ = 0;
}

uint64_t Pcg64::NextUint64() {
  state_ = state_ * kPcgMultiplier + inc_;
  const uint64_t x = static_cast<uint64_t>(state_ >> 64) ^ static_cast<uint64_t>(state_);
  const unsigned rot = static_cast<unsigned>(state_ >> 122);
  return (x >> rot) | (x << ((64 - rot) & 63));
}

uint32_t Pcg64::NextUint32() {
  if (has_uint32_) {
    has_uint32_ = false;
    return uinteger_;
  }
  const uint64_t next = NextUint64();
  has_uint32_ = true;
  uinteger_ = static_cast<uint32_t>(next >> 32);
  return static_cast<uint32_t>(next);
}

double Pcg64::NextDouble() { return static_cast<double>(NextUint64() >> 11) * 0x1.0p-53; }

NumpyGenerator NumpyGenerator::FromEntropy() {
  std::random_device device;
  std::array<uint32_t, 4> entropy{};
  for (uint32_t& word : entropy) word = device();
  return NumpyGenerator(std::span<const uint32_t>(entropy));
}

int64_t NumpyGenerator::Integers(int64_t lo, int64_t hi) {
  const uint32_t range_incl = static_cast<uint32_t>(hi - lo - 1);
  if (range_incl == 0) return lo;
  const uint32_t range_excl = range_incl + 1;
  uint64_t m = static_cast<uint64_t>(bits_.NextUint32()) * range_excl;
  uint32_t leftover = static_cast<uint32_t>(m);
  if (leftover < range_excl) {
    const uint32_t threshold = (UINT32_MAX - range_incl) % range_excl;
    while (leftover < threshold) {
      m = static_cast<uint64_t>(bits_.NextUint32()) * range_excl;
      leftover = static_cast<uint32_t>(m);
    }
  }
  return lo + static_cast<int64_t>(m >> 32);
}

}  // namespace lander
