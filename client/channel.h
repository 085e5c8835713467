// Copyright 2026 The Lunar Lander Service Authors.
//
// Channels to lander-server. Every call made on a channel from CreateLanderChannel carries the
// client's identity in the `x-lander-client-id` metadata (the server keys quotas and vector
// ownership on it; without it the server falls back to the peer address, which changes with
// every connection).
//
// Security: with ChannelSecurity::tls the channel speaks TLS (gRPC's SslCredentials; the
// server's certificate must name the target's host, e.g. localhost or 127.0.0.1), and with a
// token every call carries `authorization: Bearer <token>` (sent on plaintext channels too,
// where gRPC would refuse call credentials: fine on loopback, see docs/security.md).
// LoadChannelSecurity (client/security.h) fills ChannelSecurity from files and LANDER_TOKEN.
//
// Scale-out: with `round_robin` set and a target whose name resolves to every replica (e.g.
// "dns:///lander-server:50051" behind a headless service), each new call picks the next ready
// replica. A Session stream is one call, so a RemoteVectorEnv is pinned to one replica for its
// life and several of them spread across the replicas.
//
// Thread-safety: channels are thread-safe; CreateLanderChannel may be called from any thread.

#ifndef LANDER_CLIENT_CHANNEL_H_
#define LANDER_CLIENT_CHANNEL_H_

#include <grpcpp/channel.h>

#include <memory>
#include <string>
#include <vector>

namespace lander {

inline constexpr char kClientIdMetadataKey[] = "x-lander-client-id";
inline constexpr char kDefaultServerAddress[] = "127.0.0.1:50051";

// PEM text, not file names: a config is copied for every channel a program opens.
struct ChannelSecurity {
  bool tls = false;
  std::string root_certs;   // CAs that may sign the server's certificate; empty: the system's
  std::string cert_chain;   // the client's certificate, for mutual TLS (with private_key)
  std::string private_key;  // its key
  std::string token;        // bearer token; empty: none sent
};

struct ChannelConfig {
  // A gRPC target: "host:port", "dns:///name:port", "unix:///path", "ipv4:a:p,b:p".
  std::string target = kDefaultServerAddress;
  // Sent as x-lander-client-id on every call. Empty: no metadata (the server uses the peer).
  std::string client_id;
  // Spread calls (and so sessions) over every address the target resolves to, instead of
  // gRPC's default pick_first, which sends everything to the first reachable one.
  bool round_robin = false;
  // HTTP/2 keepalive pings; 0 = off (gRPC's client default). When on, the server must permit
  // pings at this rate or it answers GOAWAY "too_many_pings".
  int keepalive_ms = 0;
  // Channels with different values never share a TCP connection. Several connections let
  // several sessions of one process use several server-side I/O threads.
  int connection_index = 0;
  ChannelSecurity security;
  // With TLS: the name the server's certificate must carry. Empty: the target's host, as gRPC
  // derives it. Needed for an address list from SpreadTargets, whose "host" is the list
  // itself: give it TargetHostName() of the name that was spread.
  std::string tls_server_name;
  // For the RemoteVectorEnvs a program makes on this config's channels: journal them and
  // rebuild them on a fault (ResumeOptions::enabled, client/remote_vector_env.h). Not a
  // property of the channel itself; lander-client's --no-resume clears it.
  bool resume = true;
};

// Never fails: a bad target gives a channel whose calls fail with UNAVAILABLE.
std::shared_ptr<grpc::Channel> CreateLanderChannel(const ChannelConfig& config);

// Targets that spread `count` sessions over the replicas behind `target` deterministically.
// A round_robin channel opened cold sends its first calls to whichever replica connects
// first, so several sessions made at once can all land on one replica; instead, a name
// ("dns:///host:port" or "host:port") is resolved now, its addresses sorted, and target k is
// the gRPC address list "ipv4:a_k,a_k+1,..." (rotated to start at replica k mod n), meant for
// a pick_first channel: session k goes to replica k mod n and fails over to the next one if
// that replica is down. Other targets (unix:, ipv4:/ipv6: lists) and names that do not
// resolve are returned unchanged, `count` times.
std::vector<std::string> SpreadTargets(const std::string& target, int count);

// The host a name target stands for ("dns:///host:port" or "host:port" -> "host"); empty for
// other targets (unix:, ipv4:/ipv6: address lists, other schemes).
std::string TargetHostName(const std::string& target);

// "<hostname>-<pid>": distinct per process, stable for its life.
std::string DefaultClientId();

}  // namespace lander

#endif  // LANDER_CLIENT_CHANNEL_H_
