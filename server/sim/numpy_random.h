// Copyright 2026 The Lunar Lander Service Authors.
//
// A bit-exact port of the part of NumPy's random module that Gymnasium's LunarLander uses:
// SeedSequence -> PCG64 -> Generator.{random, uniform, integers}. With the same seed it yields
// exactly the numbers `np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))`
// yields, so terrain, initial push, wind offsets and engine dispersion match Gymnasium.
//
// Thread-safety: none; a generator belongs to one env, which one thread steps at a time.

#ifndef LANDER_SIM_NUMPY_RANDOM_H_
#define LANDER_SIM_NUMPY_RANDOM_H_

#include <array>
#include <cstdint>
#include <span>

namespace lander {

// PCG64's 128-bit state; GCC's extension (the `__extension__` keeps -Wpedantic quiet).
__extension__ typedef unsigned __int128 Uint128;

// NumPy's SeedSequence: hashes the entropy words into a pool of four 32-bit words and
// generates state words from it. `entropy` is the seed split into 32-bit words, least
// significant first.
std::array<uint32_t, 8> SeedSequenceState8(std::span<const uint32_t> entropy);

// Everything PCG64 carries between draws, as NumPy's bit_generator.state has it: the LCG
// state and increment, and the buffered high half of the last 64-bit output.
struct Pcg64State {
  Uint128 state = 0;
  Uint128 inc = 1;  // always odd
  bool has_uint32 = false;
  uint32_t uinteger = 0;

  friend bool operator==(const Pcg64State&, const Pcg64State&) = default;
};

// NumPy's PCG64 (XSL-RR 128/64) bit generator, including its 32-bit output buffer.
class Pcg64 {
 public:
  // Seeds as NumPy does from SeedSequence(seed); seed >= 0 of any size up to 64 bits.
  explicit Pcg64(uint64_t seed);
  // Seeds from arbitrary entropy words (NumPy's SeedSequence() uses 128 bits of OS entropy).
  explicit Pcg64(std::span<const uint32_t> entropy);
  // Continues exactly where the generator whose state() this was left off.
  explicit Pcg64(const Pcg64State& state)
      : state_(state.state),
        inc_(state.inc),
        has_uint32_(state.has_uint32),
        uinteger_(state.uinteger) {}

  Pcg64State state() const { return {state_, inc_, has_uint32_, uinteger_}; }

  uint64_t NextUint64();
  // Low half of a fresh 64-bit output, then its buffered high half on the next call.
  uint32_t NextUint32();
  // (next_uint64 >> 11) * 2^-53, in [0, 1).
  double NextDouble();

 private:
  void Seed(std::span<const uint32_t> entropy);

  Uint128 state_ = 0;
  Uint128 inc_ = 0;
  bool has_uint32_ = false;
  uint32_t uinteger_ = 0;
};

// The Generator methods the env draws from.
class NumpyGenerator {
 public:
  explicit NumpyGenerator(uint64_t seed) : bits_(seed) {}
  // 128 bits from std::random_device, as NumPy takes from the OS when given no seed.
  static NumpyGenerator FromEntropy();
  // The generator whose state() this was, to draw its stream again.
  explicit NumpyGenerator(const Pcg64State& state) : bits_(state) {}
  Pcg64State state() const { return bits_.state(); }

  // Generator.random(): [0, 1).
  double Random() { return bits_.NextDouble(); }
  // Generator.uniform(lo, hi) = lo + (hi - lo) * random().
  double Uniform(double lo, double hi) { return lo + (hi - lo) * bits_.NextDouble(); }
  // Generator.integers(lo, hi) for int64 with hi exclusive and hi - lo - 1 < 2^32 - 1:
  // Lemire's bounded rejection on the 32-bit stream. REQUIRES: lo < hi, hi - lo <= 2^32 - 1.
  int64_t Integers(int64_t lo, int64_t hi);

 private:
  explicit NumpyGenerator(std::span<const uint32_t> entropy) : bits_(entropy) {}
  Pcg64 bits_;
};

}  // namespace lander

#endif  // LANDER_SIM_NUMPY_RANDOM_H_
