// Copyright 2026 The Lunar Lander Service Authors.

#include "client/channel.h"

#include <arpa/inet.h>
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>
#include <grpcpp/support/client_interceptor.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <utility>
#include <vector>

namespace lander {
namespace {

using grpc::experimental::ClientInterceptorFactoryInterface;
using grpc::experimental::ClientRpcInfo;
using grpc::experimental::InterceptionHookPoints;
using grpc::experimental::Interceptor;
using grpc::experimental::InterceptorBatchMethods;

// Adds the client id to the initial metadata of every call, so that stubs made by any part of
// a program (trainer, tools, tests) identify the same client without each call site knowing.
class ClientIdInterceptor final : public Interceptor {
 public:
  explicit ClientIdInterceptor(const std::string* client_id) : client_id_(client_id) {}

  void Intercept(InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->emplace(kClientIdMetadataKey, *client_id_);
    }
    methods->Proceed();
  }

 private:
  const std::string* client_id_;  // owned by the factory, which outlives the channel's calls
};

class ClientIdInterceptorFactory final : public ClientInterceptorFactoryInterface {
 public:
  explicit ClientIdInterceptorFactory(std::string client_id) : client_id_(std::move(client_id)) {}

  // gRPC takes ownership of the returned interceptor and deletes it when the call ends.
  Interceptor* CreateClientInterceptor(ClientRpcInfo* info) override {
    return std::make_unique<ClientIdInterceptor>(&client_id_).release();
  }

 private:
  const std::string client_id_;
};

}  // namespace

std::shared_ptr<grpc::Channel> CreateLanderChannel(const ChannelConfig& config) {
  grpc::ChannelArguments args;
  if (config.round_robin) args.SetLoadBalancingPolicyName("round_robin");
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, config.keepalive_ms > 0 ? config.keepalive_ms : INT_MAX);
  // Big vectors make big messages (1024 envs x 8 floats is 32 KiB; a PNG frame more); the
  // server enforces its own limits, so the client never refuses a reply for size.
  args.SetMaxReceiveMessageSize(-1);
  args.SetInt("lander.connection_index", config.connection_index);
  std::vector<std::unique_ptr<ClientInterceptorFactoryInterface>> interceptors;
  if (!config.client_id.empty()) {
    interceptors.push_back(std::make_unique<ClientIdInterceptorFactory>(config.client_id));
  }
  return grpc::experimental::CreateCustomChannelWithInterceptors(
      config.target, grpc::InsecureChannelCredentials(), args, std::move(interceptors));
}

std::vector<std::string> SpreadTargets(const std::string& target, int count) {
  std::vector<std::string> out(std::max(count, 0), target);
  std::string name = target;
  if (name.rfind("dns:///", 0) == 0) {
    name = name.substr(7);
  } else if (name.find("://") != std::string::npos || name.rfind("unix:", 0) == 0 ||
             name.rfind("ipv4:", 0) == 0 || name.rfind("ipv6:", 0) == 0) {
    return out;
  }
  const size_t colon = name.rfind(':');
  if (colon == std::string::npos || name.front() == '[') return out;
  const std::string host = name.substr(0, colon), port = name.substr(colon + 1);

  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &found) != 0) return out;
  std::vector<std::string> addresses;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    char text[INET_ADDRSTRLEN] = {};
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ai_addr);
    if (inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text)) != nullptr) {
      addresses.push_back(std::string(text) + ":" + port);
    }
  }
  freeaddrinfo(found);
  std::sort(addresses.begin(), addresses.end());
  addresses.erase(std::unique(addresses.begin(), addresses.end()), addresses.end());
  if (addresses.empty()) return out;
  for (int k = 0; k < count; ++k) {
    std::string list = "ipv4:";
    for (size_t j = 0; j < addresses.size(); ++j) {
      if (j > 0) list += ",";
      list += addresses[(k + j) % addresses.size()];
    }
    out[k] = list;
  }
  return out;
}

std::string DefaultClientId() {
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  return std::string(host[0] != '\0' ? host : "client") + "-" + std::to_string(getpid());
}

}  // namespace lander
