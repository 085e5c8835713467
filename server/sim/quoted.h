// Copyright 2026 The Lunar Lander Service Authors.
//
// How every refusal shows a value somebody gave (a flag's argument, an address, a field of the
// token file): between single quotes, so that an empty value or one with spaces is seen as
// what it is.
//
// Thread-safety: a pure function.

#ifndef LANDER_SIM_QUOTED_H_
#define LANDER_SIM_QUOTED_H_

#include <string>
#include <string_view>

namespace lander {

inline std::string Quoted(std::string_view text) {
  // Appended, not "'" + std::string(text) + "'": that trips GCC 12's -Wrestrict false positive
  // at -O2 (GCC bug 105329).
  return std::string("'").append(text).append("'");
}

}  // namespace lander

#endif  // LANDER_SIM_QUOTED_H_
