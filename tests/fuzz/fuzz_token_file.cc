// Copyright 2026 The Lunar Lander Service Authors.
//
// Fuzzes the parser of lander-server's --auth-tokens file (ParseTokenFile, a pure function of
// the text). Checks: no crash or sanitizer report; a refusal leaves no entries and names the
// line ("line N: ..."); an accepted file has unique digests, non-empty client ids without
// blanks, quotas in range, and reads back to the same entries when written out again in the
// documented format; a refusal never quotes a digest back (no run of 32 or more hex digits:
// it used to quote a malformed option verbatim, corpus/token_file/seed-option-like-a-digest).

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "server/auth/token_file.h"
#include "tests/fuzz/fuzz_util.h"

namespace lander::server {
namespace {

std::string Write(const std::vector<TokenEntry>& entries) {
  std::string text = "# written back by fuzz_token_file\n";
  for (const TokenEntry& e : entries) {
    text += DigestHex(e.digest) + " " + e.client_id;
    if (e.max_envs > 0) text += " max_envs=" + std::to_string(e.max_envs);
    if (e.read_only) text += " scope=read-only";
    text += "\n";
  }
  return text;
}

size_t LongestHexRun(std::string_view text) {
  size_t longest = 0, run = 0;
  for (char c : text) {
    run = std::isxdigit(static_cast<unsigned char>(c)) ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  return longest;
}

void Check(std::string_view text) {
  std::vector<TokenEntry> entries;
  const Status status = ParseTokenFile(text, &entries);
  if (!status.ok()) {
    FUZZ_CHECK(entries.empty(), "a refused file left %zu entries", entries.size());
    FUZZ_CHECK(status.message().starts_with("line "), "refusal names no line: %s",
               status.message().c_str());
    FUZZ_CHECK(LongestHexRun(status.message()) < 32, "refusal quotes a digest: %s",
               status.message().c_str());
    return;
  }
  std::set<std::string> digests;
  for (const TokenEntry& e : entries) {
    FUZZ_CHECK(digests.insert(DigestHex(e.digest)).second, "digest accepted twice");
    FUZZ_CHECK(!e.client_id.empty(), "empty client id");
    for (char c : e.client_id) {
      FUZZ_CHECK(c != ' ' && c != '\t' && c != '\n' && c != '\r' && c != '#',
                 "client id '%s' holds a separator", e.client_id.c_str());
    }
    FUZZ_CHECK(e.max_envs >= 0 && e.max_envs <= (1 << 24), "max_envs %d", e.max_envs);
  }
  std::vector<TokenEntry> again;
  const Status reread = ParseTokenFile(Write(entries), &again);
  FUZZ_CHECK(reread.ok(), "written-back file refused: %s", reread.message().c_str());
  FUZZ_CHECK(again == entries, "written-back file reads differently");
}

}  // namespace
}  // namespace lander::server

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  lander::server::Check(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
