// Copyright 2026 The Lunar Lander Service Authors.

#include "server/security_setup.h"

#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <spdlog/spdlog.h>

#include "server/sim/cli_checks.h"

namespace lander::server {

void AddSecurityFlags(CLI::App* app, SecurityFlags* flags) {
  app->add_option("--tls-cert", flags->tls.cert,
                  "PEM certificate chain of the gRPC port (with --tls-key: serve TLS; the files "
                  "are re-read when they change)");
  app->add_option("--tls-key", flags->tls.key, "PEM private key of --tls-cert");
  app->add_option("--tls-client-ca", flags->tls.client_ca,
                  "PEM CA bundle: clients must present a certificate it signed (mutual TLS)");
  app->add_option("--tls-refresh-seconds", flags->tls.refresh_seconds,
                  "How often the TLS files are checked for changes")
      ->check(lander::cli::Between(1u, 86400u))
      ->capture_default_str();
  app->add_option("--auth-tokens", flags->auth_tokens,
                  "Token file: lines '<sha256-hex-of-token> <client-id> [max_envs=N] "
                  "[scope=read-only]'; clients send 'authorization: Bearer <token>'. SIGHUP "
                  "re-reads it");
  app->add_flag("--insecure", flags->insecure,
                "Allow a non-loopback --listen without TLS and tokens (anyone who can reach the "
                "port can use and spy on the service)");
  app->add_option("--metrics-auth", flags->metrics_auth,
                  "Require HTTP basic auth on /metrics: lines '<sha256-hex-of-password> <user>'");
}

Status SetUpSecurity(const std::string& listen, const SecurityFlags& flags,
                     prometheus::Registry* registry, ServerSecurity* out) {
  LANDER_RETURN_IF_ERROR(ParseListenAddress(listen, &out->listen));
  LANDER_RETURN_IF_ERROR(CheckTlsFiles(flags.tls));
  const bool tls = !flags.tls.cert.empty();
  const bool tokens = !flags.auth_tokens.empty();
  if (!out->listen.loopback && !(tls && tokens)) {
    if (!flags.insecure) {
      const char* missing = !tls && !tokens ? "both are missing"
                            : !tls          ? "TLS is missing"
                                            : "tokens are missing";
      return Status::InvalidArgument("--listen " + listen +
                                     " can be reached from other machines, so it needs TLS "
                                     "(--tls-cert, --tls-key) and tokens (--auth-tokens); " +
                                     missing +
                                     ". Listen on 127.0.0.1 or a unix socket instead, or pass "
                                     "--insecure to accept the risk");
    }
    spdlog::warn(
        "--insecure: listening on {} without {}; anyone who can reach this port can {}", listen,
        tls ? "tokens" : (tokens ? "TLS" : "TLS or tokens"),
        tokens ? "read the traffic, including tokens" : "use the service under any client id");
  }
  out->credentials = MakeServerCredentials(flags.tls);
  if (tokens) {
    std::vector<TokenEntry> entries;
    if (const Status s = Authenticator::ReadTokenFile(flags.auth_tokens, &entries); !s.ok()) {
      return Status::InvalidArgument("--auth-tokens: " + s.message());
    }
    if (entries.empty()) {
      spdlog::warn("{} holds no tokens: every call will be refused until it has some (SIGHUP)",
                   flags.auth_tokens);
    }
    out->auth = std::make_unique<Authenticator>(flags.auth_tokens, std::move(entries), registry);
  }
  return Status::Ok();
}

Status ProtectMetrics(const std::string& path, prometheus::Exposer* exposer) {
  std::vector<TokenEntry> users;
  if (const Status s = Authenticator::ReadTokenFile(path, &users); !s.ok()) {
    return Status::InvalidArgument("--metrics-auth: " + s.message());
  }
  if (users.empty()) return Status::InvalidArgument("--metrics-auth " + path + " holds no user");
  exposer->RegisterAuth(
      [users = std::move(users)](const std::string& user, const std::string& password) {
        TokenDigest digest;
        SHA256(reinterpret_cast<const unsigned char*>(password.data()), password.size(),
               digest.data());
        bool ok = false;
        for (const TokenEntry& entry : users) {
          const bool same = CRYPTO_memcmp(entry.digest.data(), digest.data(), digest.size()) == 0;
          ok |= same && entry.client_id == user;
        }
        return ok;
      },
      "lander-server metrics");
  return Status::Ok();
}

void ReloadOnHangup(Authenticator* auth) {
  if (auth == nullptr) {
    spdlog::info("SIGHUP: no --auth-tokens to reload (TLS files are re-read on their own)");
    return;
  }
  if (const Status status = auth->Reload(); !status.ok()) {
    spdlog::error("SIGHUP: keeping the {} token(s) in force: {}", auth->token_count(),
                  status.message());
    return;
  }
  spdlog::info("SIGHUP: token file reloaded, {} token(s)", auth->token_count());
}

}  // namespace lander::server
