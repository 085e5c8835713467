// Copyright 2026 The Lunar Lander Service Authors.
//
// The security options every lander client takes (--tls-ca, --tls-cert, --tls-key,
// --token-file, and the LANDER_TOKEN environment variable), turned into a ChannelSecurity.
// Tokens come from a file or the environment, never from the command line, so they stay out
// of `ps` and shell history.
//
// Thread-safety: LoadChannelSecurity reads the environment; call it before starting threads
// that change it.

#ifndef LANDER_CLIENT_SECURITY_H_
#define LANDER_CLIENT_SECURITY_H_

#include <string>

#include "client/channel.h"
#include "server/sim/status.h"

namespace lander {

inline constexpr char kTokenEnvironmentVariable[] = "LANDER_TOKEN";

// The {} initialisers let designated initialisers name only the files they set.
struct SecurityFiles {
  std::string tls_ca{};      // PEM CA bundle to trust; setting any tls_* turns TLS on
  std::string tls_cert{};    // PEM client certificate, for mutual TLS
  std::string tls_key{};     // its private key
  std::string token_file{};  // first line = the token; empty: $LANDER_TOKEN, if set
};

// Reads the files. INVALID_ARGUMENT (naming the file or flag) for an unreadable or empty file,
// a certificate without its key (or the reverse), or a token with whitespace inside.
Status LoadChannelSecurity(const SecurityFiles& files, ChannelSecurity* out);

}  // namespace lander

#endif  // LANDER_CLIENT_SECURITY_H_
