// Copyright 2026 The Lunar Lander Service Authors.

#include "server/listen_address.h"

#include <arpa/inet.h>

#include <charconv>

#include "server/sim/host_port.h"

namespace lander::server {
namespace {

bool IsLoopbackHost(const std::string& host) {
  if (host == "localhost") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  std::string bare = host;
  if (bare.size() >= 2 && bare.front() == '[' && bare.back() == ']') {
    bare = bare.substr(1, bare.size() - 2);
  }
  in6_addr v6{};
  return inet_pton(AF_INET6, bare.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

}  // namespace

Status ParseListenAddress(std::string_view text, ListenAddress* out) {
  *out = ListenAddress{};
  out->text = std::string(text);
  if (text.rfind("unix:", 0) == 0 || text.rfind("unix-abstract:", 0) == 0) {
    out->unix_socket = true;
    out->loopback = true;
    return Status::Ok();
  }
  if (const std::string why = cli::CheckHostPort(text, /*min_port=*/0); !why.empty()) {
    return Status::InvalidArgument("--listen: " + why);
  }
  const size_t colon = text.rfind(':');
  const std::string_view port = text.substr(colon + 1);
  int value = 0;
  std::from_chars(port.data(), port.data() + port.size(), value);  // checked above
  out->host = std::string(text.substr(0, colon));
  out->port = value;
  out->loopback = IsLoopbackHost(out->host);
  return Status::Ok();
}

std::string DialAddress(const ListenAddress& address, int bound_port) {
  if (address.unix_socket) return address.text;
  return address.host + ":" + std::to_string(bound_port);
}

}  // namespace lander::server
