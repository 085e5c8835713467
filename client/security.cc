// Copyright 2026 The Lunar Lander Service Authors.

#include "client/security.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace lander {
namespace {

Status ReadFile(const std::string& flag, const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::InvalidArgument(flag + ": cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  *out = text.str();
  if (out->empty()) return Status::InvalidArgument(flag + ": " + path + " is empty");
  return Status::Ok();
}

// The token without surrounding whitespace (files usually end in a newline).
Status CleanToken(const std::string& where, std::string raw, std::string* out) {
  const char* space = " \t\r\n";
  const size_t first = raw.find_first_not_of(space);
  if (first == std::string::npos) return Status::InvalidArgument(where + " holds no token");
  const size_t last = raw.find_last_not_of(space);
  raw = raw.substr(first, last - first + 1);
  if (raw.find_first_of(space) != std::string::npos) {
    return Status::InvalidArgument(where + " must hold one token on one line");
  }
  *out = std::move(raw);
  return Status::Ok();
}

}  // namespace

Status LoadChannelSecurity(const SecurityFiles& files, ChannelSecurity* out) {
  *out = ChannelSecurity{};
  if (files.tls_cert.empty() != files.tls_key.empty()) {
    return Status::InvalidArgument("--tls-cert and --tls-key go together: give both or neither");
  }
  out->tls = !files.tls_ca.empty() || !files.tls_cert.empty();
  if (!files.tls_ca.empty())
    LANDER_RETURN_IF_ERROR(ReadFile("--tls-ca", files.tls_ca, &out->root_certs));
  if (!files.tls_cert.empty()) {
    LANDER_RETURN_IF_ERROR(ReadFile("--tls-cert", files.tls_cert, &out->cert_chain));
    LANDER_RETURN_IF_ERROR(ReadFile("--tls-key", files.tls_key, &out->private_key));
  }
  if (!files.token_file.empty()) {
    std::string raw;
    LANDER_RETURN_IF_ERROR(ReadFile("--token-file", files.token_file, &raw));
    return CleanToken("--token-file " + files.token_file, std::move(raw), &out->token);
  }
  if (const char* env = std::getenv(kTokenEnvironmentVariable); env != nullptr && *env != '\0') {
    return CleanToken(std::string("$") + kTokenEnvironmentVariable, env, &out->token);
  }
  return Status::Ok();
}

}  // namespace lander
