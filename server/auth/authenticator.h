// Copyright 2026 The Lunar Lander Service Authors.
//
// Authenticator answers "who is this call?" from its `authorization: Bearer <token>`
// metadata against the --auth-tokens file (server/auth/token_file.h), and ends the Session
// streams of tokens that a reload removed.
//
// Tokens are never stored: a presented token is hashed with SHA-256 and its digest compared
// with every entry's in constant time (CRYPTO_memcmp, no early exit), so neither the timing
// nor a leaked file reveals a token. Failures are counted in
// lander_auth_failures_total{reason="missing"|"malformed"|"unknown"|"scope"} and logged (at
// most one line a second) with the peer's address, never with what it sent.
//
// Thread-safety: all methods may be called from any thread. Reload swaps the whole token set
// at once: a call sees either the old set or the new one.

#ifndef LANDER_SERVER_AUTH_AUTHENTICATOR_H_
#define LANDER_SERVER_AUTH_AUTHENTICATOR_H_

#include <prometheus/counter.h>
#include <prometheus/registry.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "server/auth/token_file.h"
#include "server/sim/status.h"

namespace lander::server {

inline constexpr char kAuthorizationMetadataKey[] = "authorization";

class Authenticator {
 public:
  // Reads and parses `path`. The message names the file and, for a bad line, its number.
  static Status ReadTokenFile(const std::string& path, std::vector<TokenEntry>* out);

  // `registry` may be null (no metrics); otherwise it must outlive the authenticator.
  Authenticator(std::string path, std::vector<TokenEntry> entries, prometheus::Registry* registry);

  // The identity a call's `authorization` value stands for. UNAUTHENTICATED when it is
  // missing (`value` null), not "Bearer <token>", or not a known token; `peer` and `method`
  // only go into the log line.
  Status Authenticate(const std::string_view* value, std::string_view peer, std::string_view method,
                      TokenEntry* identity);
  // PERMISSION_DENIED (counted, logged) when a read-only identity calls anything but GetSpec.
  Status Authorize(const TokenEntry& identity, bool read_only_call, std::string_view peer,
                   std::string_view method);

  // Re-reads the file. On error the current tokens stay in force and the error is returned.
  // On success Session streams whose token is gone, or now stands for another identity,
  // are cancelled (one log line each).
  Status Reload();

  // Live Session streams, so that Reload can end those of revoked tokens. `cancel` must be
  // safe to call until Unregister returns (it is never called after that).
  void RegisterSession(uint64_t session_id, const TokenEntry& identity,
                       std::function<void()> cancel);
  void UnregisterSession(uint64_t session_id);

  size_t token_count() const;

 private:
  struct LiveSession {
    TokenEntry identity;
    std::function<void()> cancel;
  };
  void Fail(std::string_view reason, std::string_view peer, std::string_view method);
  std::shared_ptr<const std::vector<TokenEntry>> Snapshot() const;

  const std::string path_;
  prometheus::Family<prometheus::Counter>* failures_ = nullptr;
  std::atomic<int64_t> last_log_ns_{INT64_MIN / 2};  // steady_clock of the last refusal logged
  std::atomic<int64_t> suppressed_{0};               // refusals not logged since

  mutable std::mutex mu_;
  std::shared_ptr<const std::vector<TokenEntry>> entries_;  // guarded by mu_
  std::map<uint64_t, LiveSession> sessions_;                // guarded by mu_
};

}  // namespace lander::server

#endif  // LANDER_SERVER_AUTH_AUTHENTICATOR_H_
