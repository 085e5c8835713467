// Copyright 2026 The Lunar Lander Service Authors.
//
// The --auth-tokens file: one entry per line,
//
//   <sha256-hex-of-token> <client-id> [max_envs=N] [scope=read-only]
//
// with `#` comments (whole-line or trailing) and blank lines allowed. The file holds the
// SHA-256 of each token, never the token: a leaked file does not let anyone call the server.
// ParseTokenFile is a pure function of the text (no I/O, no server), so tests and a fuzz
// target can drive it directly.
//
// Thread-safety: stateless; TokenEntry is a value.

#ifndef LANDER_SERVER_AUTH_TOKEN_FILE_H_
#define LANDER_SERVER_AUTH_TOKEN_FILE_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "server/sim/status.h"

namespace lander::server {

using TokenDigest = std::array<uint8_t, 32>;  // SHA-256

struct TokenEntry {
  TokenDigest digest{};
  std::string client_id;
  // Most envs this client may hold; 0 = the server's --max-envs-per-client.
  int max_envs = 0;
  // read-only: GetSpec (and health, reflection) only.
  bool read_only = false;

  bool operator==(const TokenEntry&) const = default;
};

// Parses the whole file. On success `out` holds one entry per non-comment line, in file order.
// On failure `out` is left empty and the INVALID_ARGUMENT message names the first bad line
// ("line 3: ..."); it never quotes a digest back. Two lines with the same digest are an error
// (the token would stand for two identities).
Status ParseTokenFile(std::string_view text, std::vector<TokenEntry>* out);

// Lower-case hex of a digest (64 characters).
std::string DigestHex(const TokenDigest& digest);

}  // namespace lander::server

#endif  // LANDER_SERVER_AUTH_TOKEN_FILE_H_
