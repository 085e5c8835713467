// Copyright 2026 The Lunar Lander Service Authors.

#include "server/auth/authenticator.h"

#include <openssl/crypto.h>
#include <openssl/sha.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <sstream>

#include "server/sim/quoted.h"

namespace lander::server {
namespace {

constexpr std::string_view kBearerPrefix = "Bearer ";

Status Unauthenticated(std::string message) {
  return Status(StatusCode::kUnauthenticated, std::move(message));
}

TokenDigest Sha256(std::string_view text) {
  TokenDigest digest;
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest.data());
  return digest;
}

// The entry whose digest equals `digest`, or null. Compares with every entry without
// stopping early, so the time depends on the number of entries only.
const TokenEntry* FindConstantTime(const std::vector<TokenEntry>& entries,
                                   const TokenDigest& digest) {
  const TokenEntry* found = nullptr;
  for (const TokenEntry& entry : entries) {
    const bool equal = CRYPTO_memcmp(entry.digest.data(), digest.data(), digest.size()) == 0;
    found = equal ? &entry : found;
  }
  return found;
}

}  // namespace

Status Authenticator::ReadTokenFile(const std::string& path, std::vector<TokenEntry>* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument("cannot read the token file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  const Status status = ParseTokenFile(text.str(), out);
  if (!status.ok()) return Status::InvalidArgument(path + ": " + status.message());
  return Status::Ok();
}

Authenticator::Authenticator(std::string path, std::vector<TokenEntry> entries,
                             prometheus::Registry* registry)
    : path_(std::move(path)),
      entries_(std::make_shared<const std::vector<TokenEntry>>(std::move(entries))) {
  if (registry != nullptr) {
    failures_ = &prometheus::BuildCounter()
                     .Name("lander_auth_failures_total")
                     .Help(
                         "Calls refused by token authentication, by reason (missing, "
                         "malformed, unknown token; scope: a read-only token off its scope)")
                     .Register(*registry);
    for (const char* reason : {"missing", "malformed", "unknown", "scope"}) {
      failures_->Add({{"reason", reason}});  // every series exists from the start
    }
  }
}

std::shared_ptr<const std::vector<TokenEntry>> Authenticator::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return entries_;
}

size_t Authenticator::token_count() const { return Snapshot()->size(); }

void Authenticator::Fail(std::string_view reason, std::string_view peer, std::string_view method) {
  if (failures_ != nullptr) failures_->Add({{"reason", std::string(reason)}}).Increment();
  // At most one line per second, so a client hammering with a bad token cannot flood the log;
  // the metric counts every refusal.
  const int64_t now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
  int64_t last = last_log_ns_.load(std::memory_order_relaxed);
  if (now - last < 1'000'000'000 || !last_log_ns_.compare_exchange_strong(last, now)) {
    suppressed_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const int64_t more = suppressed_.exchange(0, std::memory_order_relaxed);
  spdlog::warn(
      "refused {} from {}: {}{}", method, peer,
      reason == "scope" ? "read-only token" : std::string(reason) + " token",
      more > 0 ? " (and " + std::to_string(more) + " refusals not logged in the last second)" : "");
}

Status Authenticator::Authenticate(const std::string_view* value, std::string_view peer,
                                   std::string_view method, TokenEntry* identity) {
  if (value == nullptr) {
    Fail("missing", peer, method);
    return Unauthenticated(
        "this server needs a token: send 'authorization: Bearer <token>' "
        "(lander clients: --token-file FILE or LANDER_TOKEN)");
  }
  if (value->size() <= kBearerPrefix.size() ||
      value->substr(0, kBearerPrefix.size()) != kBearerPrefix) {
    Fail("malformed", peer, method);
    return Unauthenticated("the authorization metadata must be 'Bearer <token>'");
  }
  const auto entries = Snapshot();
  const TokenEntry* entry = FindConstantTime(*entries, Sha256(value->substr(kBearerPrefix.size())));
  if (entry == nullptr) {
    Fail("unknown", peer, method);
    return Unauthenticated("unknown or revoked token; ask the server's operator for a valid one");
  }
  *identity = *entry;
  return Status::Ok();
}

Status Authenticator::Authorize(const TokenEntry& identity, bool read_only_call,
                                std::string_view peer, std::string_view method) {
  if (!identity.read_only || read_only_call) return Status::Ok();
  Fail("scope", peer, method);
  return Status(StatusCode::kPermissionDenied,
                "the token of client " + Quoted(identity.client_id) +
                    " is read-only: it may call GetSpec and health checks only");
}

Status Authenticator::Reload() {
  std::vector<TokenEntry> fresh;
  LANDER_RETURN_IF_ERROR(ReadTokenFile(path_, &fresh));
  auto next = std::make_shared<const std::vector<TokenEntry>>(std::move(fresh));
  std::lock_guard<std::mutex> lock(mu_);
  entries_ = next;
  for (auto& [id, session] : sessions_) {
    const TokenEntry* now = FindConstantTime(*next, session.identity.digest);
    if (now != nullptr && *now == session.identity) continue;
    spdlog::warn("ending session {} of client '{}': its token was {} by the reload", id,
                 session.identity.client_id, now == nullptr ? "revoked" : "changed");
    session.cancel();
  }
  return Status::Ok();
}

void Authenticator::RegisterSession(uint64_t session_id, const TokenEntry& identity,
                                    std::function<void()> cancel) {
  std::lock_guard<std::mutex> lock(mu_);
  sessions_[session_id] = LiveSession{identity, std::move(cancel)};
}

void Authenticator::UnregisterSession(uint64_t session_id) {
  std::lock_guard<std::mutex> lock(mu_);
  sessions_.erase(session_id);
}

}  // namespace lander::server
