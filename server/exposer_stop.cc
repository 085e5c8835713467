// Copyright 2026 The Lunar Lander Service Authors.

#include "server/exposer_stop.h"

#include <netdb.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace lander::server {
namespace {

// The host to connect to for an Exposer bound to `bind_address` ("host:port", "[v6]:port").
std::string ReachableHost(const std::string& bind_address) {
  const auto colon = bind_address.rfind(':');
  std::string host = colon == std::string::npos ? std::string() : bind_address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host.empty() || host == "0.0.0.0") return "127.0.0.1";
  if (host == "::") return "::1";
  return host;
}

// One TCP connection opened and closed at once; failures are ignored (the poke is a hint).
void Poke(const addrinfo& address) {
  const int fd = socket(address.ai_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return;
  const timeval timeout{0, 100'000};  // bounds connect() on a local address that drops SYNs
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof(timeout));
  (void)connect(fd, address.ai_addr, address.ai_addrlen);
  close(fd);
}

}  // namespace

void StopExposer(std::unique_ptr<prometheus::Exposer> exposer, const std::string& bind_address) {
  if (exposer == nullptr) return;
  const std::vector<int> ports = exposer->GetListeningPorts();
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (ports.empty() || getaddrinfo(ReachableHost(bind_address).c_str(),
                                   std::to_string(ports[0]).c_str(), &hints, &found) != 0) {
    exposer.reset();  // cannot reach it: pay civetweb's quantum
    return;
  }
  std::atomic<bool> stopped{false};
  std::thread poker([&] {
    while (!stopped.load(std::memory_order_acquire)) {
      Poke(*found);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  exposer.reset();
  stopped.store(true, std::memory_order_release);
  poker.join();
  freeaddrinfo(found);
}

}  // namespace lander::server
