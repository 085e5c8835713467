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

using Metadata = std::vector<std::pair<std::string, std::string>>;

// Adds the client id and the token to the initial metadata of every call, so that stubs made
// by any part of a program (trainer, tools, tests) identify the same client without each call
// site knowing.
class MetadataInterceptor final : public Interceptor {
 public:
  explicit MetadataInterceptor(const Metadata* metadata) : metadata_(metadata) {}

  void Intercept(InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_INITIAL_METADATA)) {
      for (const auto& [key, value] : *metadata_) {
        methods->GetSendInitialMetadata()->emplace(key, value);
      }
    }
    methods->Proceed();
  }

 private:
  const Metadata* metadata_;  // owned by the factory, which outlives the channel's calls
};

class MetadataInterceptorFactory final : public ClientInterceptorFactoryInterface {
 public:
  explicit MetadataInterceptorFactory(Metadata metadata) : metadata_(std::move(metadata)) {}

  // gRPC takes ownership of the returned interceptor and deletes it when the call ends.
  Interceptor* CreateClientInterceptor(ClientRpcInfo* info) override {
    return std::make_unique<MetadataInterceptor>(&metadata_).release();
  }

 private:
  const Metadata metadata_;
};

std::shared_ptr<grpc::ChannelCredentials> CredentialsFor(const ChannelSecurity& security) {
  if (!security.tls) return grpc::InsecureChannelCredentials();
  grpc::SslCredentialsOptions options;
  options.pem_root_certs = security.root_certs;
  options.pem_cert_chain = security.cert_chain;
  options.pem_private_key = security.private_key;
  return grpc::SslCredentials(options);
}

}  // namespace

std::shared_ptr<grpc::Channel> CreateLanderChannel(const ChannelConfig& config) {
  grpc::ChannelArguments args;
  if (config.round_robin) args.SetLoadBalancingPolicyName("round_robin");
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, config.keepalive_ms > 0 ? config.keepalive_ms : INT_MAX);
  // Big vectors make big messages (1024 envs x 8 floats is 32 KiB; a PNG frame more); the
  // server enforces its own limits, so the client never refuses a reply for size.
  args.SetMaxReceiveMessageSize(-1);
  args.SetInt("lander.connection_index", config.connection_index);
  Metadata metadata;
  if (!config.client_id.empty()) metadata.emplace_back(kClientIdMetadataKey, config.client_id);
  if (!config.security.token.empty()) {
    metadata.emplace_back("authorization", "Bearer " + config.security.token);
  }
  std::vector<std::unique_ptr<ClientInterceptorFactoryInterface>> interceptors;
  if (!metadata.empty()) {
    interceptors.push_back(std::make_unique<MetadataInterceptorFactory>(std::move(metadata)));
  }
  if (config.security.tls && !config.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(config.tls_server_name);
  }
  return grpc::experimental::CreateCustomChannelWithInterceptors(
      config.target, CredentialsFor(config.security), args, std::move(interceptors));
}

namespace {

// "dns:///host:port" or "host:port" split into host and port; false for any other target.
bool SplitNameTarget(const std::string& target, std::string* host, std::string* port) {
  std::string name = target;
  if (name.rfind("dns:///", 0) == 0) {
    name = name.substr(7);
  } else if (name.find("://") != std::string::npos || name.rfind("unix:", 0) == 0 ||
             name.rfind("ipv4:", 0) == 0 || name.rfind("ipv6:", 0) == 0) {
    return false;
  }
  const size_t colon = name.rfind(':');
  if (colon == std::string::npos || colon == 0 || name.front() == '[') return false;
  *host = name.substr(0, colon);
  *port = name.substr(colon + 1);
  return true;
}

}  // namespace

std::string TargetHostName(const std::string& target) {
  std::string host, port;
  return SplitNameTarget(target, &host, &port) ? host : std::string();
}

std::vector<std::string> SpreadTargets(const std::string& target, int count) {
  std::vector<std::string> out(std::max(count, 0), target);
  std::string host, port;
  if (!SplitNameTarget(target, &host, &port)) return out;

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
