// Copyright 2026 The Lunar Lander Service Authors.
//
// The one check of a HOST:PORT address, shared by the command-line validators
// (server/sim/cli_checks.h) and the server's own parsing of --listen (server/listen_address.h),
// so a port is judged the same way wherever it is read. gRPC would wrap a port above 65535
// (99999 listens on 34463) without a word, hence the explicit range.
//
// Thread-safety: pure functions.

#ifndef LANDER_SIM_HOST_PORT_H_
#define LANDER_SIM_HOST_PORT_H_

#include <charconv>
#include <string>
#include <string_view>

#include "server/sim/quoted.h"

namespace lander::cli {

// "" if `port` is a decimal port number in [min_port, 65535], else why not.
inline std::string CheckPort(std::string_view port, int min_port) {
  int value = -1;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value < min_port ||
      value > 65535) {
    return "port " + Quoted(port) + " is not a number in " + std::to_string(min_port) + "..65535";
  }
  return "";
}

// "" if `address` is HOST:PORT or [IPV6]:PORT with a port in [min_port, 65535], else why not.
inline std::string CheckHostPort(std::string_view address, int min_port) {
  const std::string hint = " (expected HOST:PORT, e.g. 127.0.0.1:50051 or [::1]:50051)";
  const std::string quoted = Quoted(address);
  const size_t colon = address.rfind(':');
  if (colon == std::string_view::npos) return quoted + " has no port" + hint;
  const std::string_view host = address.substr(0, colon);
  if (host.empty()) return quoted + " has no host" + hint;
  if (host.front() == '[' ? host.back() != ']' || host.size() < 3
                          : host.find_first_of("[]: \t") != std::string_view::npos) {
    return quoted + " has a malformed host" + hint;
  }
  const std::string port = CheckPort(address.substr(colon + 1), min_port);
  return port.empty() ? "" : quoted + ": " + port + hint;
}

}  // namespace lander::cli

#endif  // LANDER_SIM_HOST_PORT_H_
