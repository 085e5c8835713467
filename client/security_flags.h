// Copyright 2026 The Lunar Lander Service Authors.
//
// The command-line flags of client/security.h, shared by lander-client and lander-train so
// both spell and explain them the same way.

#ifndef LANDER_CLIENT_SECURITY_FLAGS_H_
#define LANDER_CLIENT_SECURITY_FLAGS_H_

#include <CLI/CLI.hpp>

#include "client/security.h"

namespace lander {

inline void AddSecurityFlags(CLI::App* app, SecurityFiles* files) {
  app->add_option("--tls-ca", files->tls_ca,
                  "Speak TLS, trusting the CAs in this PEM file (the server's --tls-cert)");
  app->add_option("--tls-cert", files->tls_cert,
                  "PEM client certificate for mutual TLS (with --tls-key); implies TLS");
  app->add_option("--tls-key", files->tls_key, "PEM private key of --tls-cert");
  app->add_option("--token-file", files->token_file,
                  "File holding the bearer token the server's --auth-tokens knows (default: "
                  "$LANDER_TOKEN)");
}

}  // namespace lander

#endif  // LANDER_CLIENT_SECURITY_FLAGS_H_
