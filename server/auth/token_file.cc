// Copyright 2026 The Lunar Lander Service Authors.

#include "server/auth/token_file.h"

#include <charconv>
#include <set>

#include "server/sim/quoted.h"

namespace lander::server {
namespace {

constexpr int kMaxEnvsLimit = 1 << 24;  // far above any server's capacity; keeps int math safe

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool ParseDigest(std::string_view hex, TokenDigest* out) {
  if (hex.size() != 2 * out->size()) return false;
  for (size_t i = 0; i < out->size(); ++i) {
    const int hi = HexValue(hex[2 * i]), lo = HexValue(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    (*out)[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  return true;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) fields.push_back(line.substr(i, j - i));
    i = j;
  }
  return fields;
}

// How a refusal shows a field of the file: quoted when short, else only its length, so that a
// digest (or a token pasted by mistake) in a malformed field never reaches the log.
std::string Shown(std::string_view field) {
  constexpr size_t kLongest = 24;  // far shorter than a digest (64) or a token make-token.sh makes
  if (field.size() <= kLongest) return Quoted(field);
  return "a " + std::to_string(field.size()) + "-character value";
}

// Applies one `key=value` option to `entry`. Returns an error message, empty when fine.
std::string ApplyOption(std::string_view option, TokenEntry* entry, std::set<std::string>* seen) {
  const size_t eq = option.find('=');
  if (eq == std::string_view::npos) {
    return "option " + Shown(option) + " is not key=value (max_envs=N, scope=read-only)";
  }
  const std::string key(option.substr(0, eq));
  const std::string_view value = option.substr(eq + 1);
  if (!seen->insert(key).second) return "option " + Shown(key) + " given twice";
  if (key == "max_envs") {
    int n = 0;
    const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
    if (ec != std::errc() || end != value.data() + value.size() || n < 1 || n > kMaxEnvsLimit) {
      return "max_envs wants a whole number from 1 to " + std::to_string(kMaxEnvsLimit) + ", got " +
             Shown(value);
    }
    entry->max_envs = n;
    return "";
  }
  if (key == "scope") {
    if (value == "read-only") {
      entry->read_only = true;
    } else if (value == "read-write") {
      entry->read_only = false;
    } else {
      return "scope is read-only or read-write, got " + Shown(value);
    }
    return "";
  }
  return "unknown option " + Shown(key) + " (known: max_envs, scope)";
}

// Parses one line without its comment; `*blank` when it holds nothing.
std::string ParseLine(std::string_view line, TokenEntry* entry, bool* blank) {
  const std::vector<std::string_view> fields = SplitFields(line);
  *blank = fields.empty();
  if (fields.empty()) return "";
  if (!ParseDigest(fields[0], &entry->digest)) {
    return "the first field must be the token's SHA-256 as 64 hex digits (sha256sum of the "
           "token), got " +
           std::to_string(fields[0].size()) + " characters";
  }
  if (fields.size() < 2) return "the digest must be followed by a client id";
  entry->client_id = std::string(fields[1]);
  std::set<std::string> seen;
  for (size_t i = 2; i < fields.size(); ++i) {
    if (std::string error = ApplyOption(fields[i], entry, &seen); !error.empty()) return error;
  }
  return "";
}

}  // namespace

Status ParseTokenFile(std::string_view text, std::vector<TokenEntry>* out) {
  out->clear();
  std::vector<TokenEntry> entries;
  std::set<TokenDigest> digests;
  int line_number = 0;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    TokenEntry entry;
    bool blank = false;
    std::string error = ParseLine(line, &entry, &blank);
    if (error.empty() && !blank && !digests.insert(entry.digest).second) {
      error = "this digest already appears on an earlier line; one token, one client";
    }
    if (!error.empty()) {
      return Status::InvalidArgument("line " + std::to_string(line_number) + ": " + error);
    }
    if (!blank) entries.push_back(std::move(entry));
  }
  *out = std::move(entries);
  return Status::Ok();
}

std::string DigestHex(const TokenDigest& digest) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * digest.size());
  for (uint8_t b : digest) {
    hex.push_back(kHex[b >> 4]);
    hex.push_back(kHex[b & 15]);
  }
  return hex;
}

}  // namespace lander::server
