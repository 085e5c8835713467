// Copyright 2026 The Lunar Lander Service Authors.
//
// Stopping a prometheus::Exposer promptly. civetweb (under prometheus-cpp 1.0.1) notices that
// it is being stopped only when its accept thread's poll on the listening socket returns,
// and that poll waits up to 2 s (a compile-time quantum). Destroying an Exposer therefore
// costs up to 2 s, which every SIGTERM of lander-server and every end of lander-train would pay.

#ifndef LANDER_SERVER_EXPOSER_STOP_H_
#define LANDER_SERVER_EXPOSER_STOP_H_

#include <prometheus/exposer.h>

#include <memory>
#include <string>

namespace lander::server {

// Destroys `exposer` (frees everything, joins civetweb's threads) in milliseconds: while its
// destructor runs, a helper thread connects to the endpoint every few ms, which wakes the
// accept poll so it sees the stop flag. `bind_address` is the host:port the Exposer was made
// with (a wildcard host is reached through loopback). A null exposer is a no-op. Not
// thread-safe with other uses of the same Exposer (it is being destroyed).
void StopExposer(std::unique_ptr<prometheus::Exposer> exposer, const std::string& bind_address);

}  // namespace lander::server

#endif  // LANDER_SERVER_EXPOSER_STOP_H_
