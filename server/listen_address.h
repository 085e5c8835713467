// Copyright 2026 The Lunar Lander Service Authors.
//
// What a --listen address means for exposure: whether only this machine can reach it
// (loopback, unix sockets), and the address a client dials once the server is bound.
//
// Thread-safety: pure functions.

#ifndef LANDER_SERVER_LISTEN_ADDRESS_H_
#define LANDER_SERVER_LISTEN_ADDRESS_H_

#include <string>
#include <string_view>

#include "server/sim/status.h"

namespace lander::server {

struct ListenAddress {
  std::string text;  // as given
  bool unix_socket = false;
  bool loopback = false;  // unix sockets, 127.0.0.0/8, ::1, "localhost"
  std::string host;       // empty for unix sockets
  int port = 0;           // 0: any free port
};

// INVALID_ARGUMENT, naming --listen, for what cli::CheckHostPort refuses (a port that is not
// a number from 0 to 65535, no port, no or a malformed host).
Status ParseListenAddress(std::string_view text, ListenAddress* out);

// The address to print for clients: the unix target as given, else host:bound_port.
std::string DialAddress(const ListenAddress& address, int bound_port);

}  // namespace lander::server

#endif  // LANDER_SERVER_LISTEN_ADDRESS_H_
