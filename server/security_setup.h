// Copyright 2026 The Lunar Lander Service Authors.
//
// lander-server's security flags and what they set up: TLS credentials (server/tls_server.h),
// token authentication (server/auth/authenticator.h), and the secure-by-default rule: a
// listener that other machines can reach (anything but loopback and unix sockets) needs both
// TLS and tokens, unless the operator passes --insecure.
//
// Thread-safety: used by main's thread only.

#ifndef LANDER_SERVER_SECURITY_SETUP_H_
#define LANDER_SERVER_SECURITY_SETUP_H_

#include <prometheus/exposer.h>
#include <prometheus/registry.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "server/auth/authenticator.h"
#include "server/listen_address.h"
#include "server/tls_server.h"

namespace lander::server {

struct SecurityFlags {
  TlsFiles tls;
  std::string auth_tokens;  // token file; empty = no authentication
  bool insecure = false;
  // HTTP basic auth for /metrics: lines '<sha256-hex-of-password> <user>'; empty = open.
  std::string metrics_auth;
};

void AddSecurityFlags(CLI::App* app, SecurityFlags* flags);

struct ServerSecurity {
  ListenAddress listen;
  std::shared_ptr<grpc::ServerCredentials> credentials;
  std::unique_ptr<Authenticator> auth;  // null without --auth-tokens
};

// Parses --listen, checks the TLS files, loads the token file (metrics on `registry`, may be
// null) and applies the secure-by-default rule (one WARN line when --insecure lifts it).
// INVALID_ARGUMENT, saying what to change, if anything is wrong.
Status SetUpSecurity(const std::string& listen, const SecurityFlags& flags,
                     prometheus::Registry* registry, ServerSecurity* out);

// Makes `exposer` ask for HTTP basic auth with a user and password from the --metrics-auth
// file (same format as --auth-tokens: the password's SHA-256, then the user name). The file is
// read once, at start. INVALID_ARGUMENT for a bad file.
Status ProtectMetrics(const std::string& path, prometheus::Exposer* exposer);

// SIGHUP: re-reads the token file (if any); on error keeps the old tokens and logs why.
void ReloadOnHangup(Authenticator* auth);

}  // namespace lander::server

#endif  // LANDER_SERVER_SECURITY_SETUP_H_
