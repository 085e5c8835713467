// Copyright 2026 The Lunar Lander Service Authors.
//
// Security against real lander-server processes (docs/security.md): TLS and mutual TLS with
// certificates made by scripts/make-test-pki.sh, certificate rotation without a restart, bearer
// tokens (identity, scope, quota, SIGHUP reloads that revoke live sessions), the rule that a
// non-loopback listener needs TLS and tokens or --insecure, and lander-train over TLS with a
// token.

#include <gtest/gtest.h>
#include <openssl/sha.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "client/channel.h"
#include "client/lander_client.h"
#include "client/session.h"
#include "server/auth/token_file.h"
#include "tests/support/metrics_scrape.h"
#include "tests/support/server_process.h"

namespace lander::testing {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Writes by rename, as an operator should (a reader never sees half a file).
void WriteFileAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  std::ofstream(tmp) << text;
  fs::rename(tmp, path);
}

std::string Sha256Hex(const std::string& text) {
  server::TokenDigest digest;
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest.data());
  return server::DigestHex(digest);
}

// Each channel gets its own connection, so a test sees a fresh TLS handshake every time.
std::shared_ptr<grpc::Channel> ChannelTo(const std::string& address, ChannelSecurity security,
                                         const std::string& client_id = "") {
  static std::atomic<int> next_connection{1};
  ChannelConfig config;
  config.target = address;
  config.client_id = client_id;
  config.security = std::move(security);
  config.connection_index = next_connection++;
  return CreateLanderChannel(config);
}

VectorEnvSpec Envs(int n, uint64_t seed = 0) {
  VectorEnvSpec spec;
  spec.num_envs = n;
  spec.seed = seed;
  return spec;
}

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/lander-security-test-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    tokens_ = dir_ / "tokens";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A fresh CA with a server certificate (localhost, 127.0.0.1) and a client certificate.
  fs::path MakePki(const std::string& name) {
    const fs::path out = dir_ / name;
    const std::string command =
        "bash " LANDER_SOURCE_DIR "/scripts/make-test-pki.sh " + out.string() + " >/dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return out;
  }
  static std::string Pem(const fs::path& pki, const char* file) { return ReadFile(pki / file); }

  ChannelSecurity TrustOnly(const fs::path& pki, const std::string& token = "") const {
    ChannelSecurity security;
    security.tls = true;
    security.root_certs = Pem(pki, "ca.pem");
    security.token = token;
    return security;
  }
  static ChannelSecurity Token(const std::string& token) {
    ChannelSecurity security;
    security.token = token;
    return security;
  }

  // The line of --auth-tokens for `token`.
  static std::string Line(const std::string& token, const std::string& client,
                          const std::string& options = "") {
    return Sha256Hex(token) + " " + client + (options.empty() ? "" : " " + options) + "\n";
  }

  std::unique_ptr<ServerProcess> Start(std::vector<std::string> args, Status* status = nullptr) {
    ServerProcessOptions options;
    options.args = std::move(args);
    options.stderr_path = (dir_ / "server.err").string();
    std::unique_ptr<ServerProcess> server;
    Status s = ServerProcess::Start(options, &server);
    if (status != nullptr) {
      *status = s;
    } else {
      EXPECT_TRUE(s.ok()) << s.ToString() << "\n" << ServerLog();
    }
    return server;
  }
  std::vector<std::string> TlsArgs(const fs::path& pki) const {
    return {"--tls-cert", (pki / "server.pem").string(), "--tls-key",
            (pki / "server.key").string()};
  }
  std::string ServerLog() const { return ReadFile(dir_ / "server.err"); }

  fs::path dir_;
  fs::path tokens_;
};

Status GetSpec(const std::shared_ptr<grpc::Channel>& channel) {
  LanderClient client(channel, std::chrono::seconds(5));
  v1::Spec spec;
  return client.GetSpec(&spec);
}

// ---- TLS ----------------------------------------------------------------------------------

TEST_F(SecurityTest, TlsServesClientsThatTrustItsCaAndNoOthers) {
  const fs::path pki = MakePki("pki");
  const fs::path other = MakePki("other");
  auto server = Start(TlsArgs(pki));
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(GetSpec(ChannelTo(server->grpc_address(), TrustOnly(pki))).ok());
  // The certificate names localhost too.
  const std::string port = server->grpc_address().substr(server->grpc_address().rfind(':'));
  EXPECT_TRUE(GetSpec(ChannelTo("localhost" + port, TrustOnly(pki))).ok());

  const Status wrong_ca = GetSpec(ChannelTo(server->grpc_address(), TrustOnly(other)));
  EXPECT_EQ(wrong_ca.code(), StatusCode::kUnavailable) << wrong_ca.ToString();
  const Status plaintext = GetSpec(ChannelTo(server->grpc_address(), {}));
  EXPECT_EQ(plaintext.code(), StatusCode::kUnavailable) << plaintext.ToString();
  // The server survives both and still serves.
  EXPECT_TRUE(GetSpec(ChannelTo(server->grpc_address(), TrustOnly(pki))).ok());
}

TEST_F(SecurityTest, MutualTlsRefusesClientsWithoutACertificateFromItsCa) {
  const fs::path pki = MakePki("pki");
  const fs::path other = MakePki("other");
  std::vector<std::string> args = TlsArgs(pki);
  args.insert(args.end(), {"--tls-client-ca", (pki / "ca.pem").string()});
  auto server = Start(args);
  ASSERT_NE(server, nullptr);

  const Status anonymous = GetSpec(ChannelTo(server->grpc_address(), TrustOnly(pki)));
  EXPECT_EQ(anonymous.code(), StatusCode::kUnavailable) << anonymous.ToString();
  ChannelSecurity foreign = TrustOnly(pki);
  foreign.cert_chain = Pem(other, "client.pem");
  foreign.private_key = Pem(other, "client.key");
  const Status stranger = GetSpec(ChannelTo(server->grpc_address(), foreign));
  EXPECT_EQ(stranger.code(), StatusCode::kUnavailable) << stranger.ToString();
  ChannelSecurity mine = TrustOnly(pki);
  mine.cert_chain = Pem(pki, "client.pem");
  mine.private_key = Pem(pki, "client.key");
  EXPECT_TRUE(GetSpec(ChannelTo(server->grpc_address(), mine)).ok());
}

TEST_F(SecurityTest, ReplacedCertificatesAreServedWithoutARestart) {
  const fs::path old_pki = MakePki("old");
  const fs::path new_pki = MakePki("new");
  const fs::path live = dir_ / "live";
  fs::create_directories(live);
  fs::copy_file(old_pki / "server.pem", live / "server.pem");
  fs::copy_file(old_pki / "server.key", live / "server.key");
  std::vector<std::string> args = TlsArgs(live);
  args.insert(args.end(), {"--tls-refresh-seconds", "1"});
  auto server = Start(args);
  ASSERT_NE(server, nullptr);
  ASSERT_TRUE(GetSpec(ChannelTo(server->grpc_address(), TrustOnly(old_pki))).ok());
  ASSERT_FALSE(GetSpec(ChannelTo(server->grpc_address(), TrustOnly(new_pki))).ok());

  // Rotate: a certificate signed by a new CA (key first, each by rename).
  WriteFileAtomically(live / "server.key", Pem(new_pki, "server.key"));
  WriteFileAtomically(live / "server.pem", Pem(new_pki, "server.pem"));
  const auto deadline = Clock::now() + std::chrono::seconds(15);
  Status rotated = Status::Unavailable("not tried");
  while (Clock::now() < deadline) {
    rotated = GetSpec(ChannelTo(server->grpc_address(), TrustOnly(new_pki)));
    if (rotated.ok()) break;
    std::this_thread::sleep_for(milliseconds(200));
  }
  EXPECT_TRUE(rotated.ok()) << "a client trusting only the new CA: " << rotated.ToString();
  EXPECT_FALSE(GetSpec(ChannelTo(server->grpc_address(), TrustOnly(old_pki))).ok())
      << "new connections must get the new certificate";
  EXPECT_TRUE(server->running());
}

TEST_F(SecurityTest, BadTlsFilesStopTheServerAtStart) {
  const fs::path pki = MakePki("pki");
  Status status;
  auto server = Start(
      {"--tls-cert", (pki / "server.pem").string(), "--tls-key", (pki / "client.key").string()},
      &status);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(ServerLog().find("is not the key of --tls-cert"), std::string::npos) << ServerLog();
  server = Start({"--tls-cert", (pki / "server.pem").string()}, &status);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(ServerLog().find("--tls-cert and --tls-key go together"), std::string::npos)
      << ServerLog();
}

// ---- Tokens -------------------------------------------------------------------------------

// A client without a valid token, and the codes the server must answer it with.
struct Intruder {
  std::string name;
  ChannelSecurity security;
  StatusCode code;  // of everything but GetSpec
  StatusCode spec_code;
};

// Every RPC `who` can make, unary and on a Session, on `vector` (another client's) or new,
// claiming to be that client by x-lander-client-id; each must end with `who`'s code.
void ExpectEveryCallRefused(const std::string& address, const Intruder& who,
                            const VectorHandle& vector) {
  SCOPED_TRACE(who.name);
  // Impersonation does not help: x-lander-client-id is ignored with tokens on.
  LanderClient client(ChannelTo(address, who.security, "alice"), std::chrono::seconds(5));
  v1::Spec spec;
  EXPECT_EQ(client.GetSpec(&spec).code(), who.spec_code);
  VectorHandle made;
  EXPECT_EQ(client.Make(Envs(1), &made).code(), who.code);
  VectorStep step;
  EXPECT_EQ(client.Reset(vector, ResetArgs{}, &step).code(), who.code);
  const std::vector<int32_t> actions = {2, 2};
  EXPECT_EQ(client.StepDiscrete(vector, actions, &step).code(), who.code);
  v1::RenderResponse frame;
  EXPECT_EQ(client.Render(vector, 0, v1::IMAGE_FORMAT_PNG, &frame).code(), who.code);
  EXPECT_EQ(client.Close(vector).code(), who.code);

  Session session(client.channel());
  v1::SessionRequest make;
  make.mutable_make()->set_num_envs(1);
  v1::SessionResponse reply;
  const Status sent = session.Send(make);
  const Status received = sent.ok() ? session.Receive(&reply) : sent;
  EXPECT_EQ(received.code(), who.code) << received.ToString();
}

// Every way in without a valid token, on a server holding one env vector of a valid client:
// unary calls and Session streams are refused with UNAUTHENTICATED (or PERMISSION_DENIED for a
// read-only token off its scope), and the vector is exactly as it was.
TEST_F(SecurityTest, CallsWithoutAValidTokenAreRefusedAndChangeNothing) {
  WriteFileAtomically(
      tokens_, Line("good-token", "alice") + Line("reader-token", "dash", "scope=read-only"));
  auto server = Start({"--auth-tokens", tokens_.string()});
  ASSERT_NE(server, nullptr);
  const std::string address = server->grpc_address();
  LanderClient good(ChannelTo(address, Token("good-token")));
  VectorHandle vector;
  ASSERT_TRUE(good.Make(Envs(2, 7), &vector).ok());
  VectorStep step;
  ASSERT_TRUE(good.Reset(vector, ResetArgs{}, &step).ok());

  const std::vector<Intruder> intruders = {
      {"no token", {}, StatusCode::kUnauthenticated, StatusCode::kUnauthenticated},
      {"wrong token", Token("guessed-token"), StatusCode::kUnauthenticated,
       StatusCode::kUnauthenticated},
      {"read-only token", Token("reader-token"), StatusCode::kPermissionDenied, StatusCode::kOk},
  };
  for (const Intruder& who : intruders) ExpectEveryCallRefused(address, who, vector);
  // Nothing was made, and alice's vector was neither stepped, reset nor closed: its next step
  // matches a fresh twin's first step.
  std::string metrics;
  ASSERT_TRUE(ScrapeMetrics(server->metrics_address(), &metrics).ok());
  EXPECT_EQ(FindSample(metrics, "lander_envs_live"), 2.0);
  EXPECT_EQ(FindSample(metrics, "lander_env_steps_total"), 0.0);
  EXPECT_GE(FindSample(metrics, "lander_auth_failures_total{reason=\"missing\"}").value_or(0), 7.0);
  EXPECT_GE(FindSample(metrics, "lander_auth_failures_total{reason=\"unknown\"}").value_or(0), 7.0);
  EXPECT_GE(FindSample(metrics, "lander_auth_failures_total{reason=\"scope\"}").value_or(0), 6.0);
  VectorHandle twin;
  ASSERT_TRUE(good.Make(Envs(2, 7), &twin).ok());
  VectorStep twin_step;
  ASSERT_TRUE(good.Reset(twin, ResetArgs{}, &twin_step).ok());
  const std::vector<int32_t> actions = {0, 0};
  ASSERT_TRUE(good.StepDiscrete(vector, actions, &step).ok());
  ASSERT_TRUE(good.StepDiscrete(twin, actions, &twin_step).ok());
  EXPECT_EQ(step.observations, twin_step.observations);
  // Failures are logged with the peer, never with the token.
  const std::string log = ServerLog();
  EXPECT_NE(log.find("refused GetSpec from ipv4:127.0.0.1:"), std::string::npos) << log;
  EXPECT_EQ(log.find("guessed-token"), std::string::npos) << log;
}

TEST_F(SecurityTest, TwoTokensAreTwoIdentitiesWhateverTheClientIdHeaderSays) {
  WriteFileAtomically(tokens_,
                      Line("alice-token", "alice", "max_envs=4") + Line("bob-token", "bob"));
  auto server = Start({"--auth-tokens", tokens_.string(), "--max-envs-per-client", "16"});
  ASSERT_NE(server, nullptr);
  LanderClient alice(ChannelTo(server->grpc_address(), Token("alice-token"), "shared-name"));
  LanderClient bob(ChannelTo(server->grpc_address(), Token("bob-token"), "shared-name"));

  VectorHandle hers;
  ASSERT_TRUE(alice.Make(Envs(3), &hers).ok());
  VectorStep step;
  EXPECT_EQ(bob.Reset(hers, ResetArgs{}, &step).code(), StatusCode::kNotFound);
  EXPECT_EQ(bob.Close(hers).code(), StatusCode::kNotFound);
  EXPECT_TRUE(alice.Reset(hers, ResetArgs{}, &step).ok());

  // alice's token caps her at 4 envs; bob has the server's 16.
  VectorHandle more;
  const Status over = alice.Make(Envs(2), &more);
  EXPECT_EQ(over.code(), StatusCode::kResourceExhausted) << over.ToString();
  EXPECT_NE(over.message().find("of its 4 envs"), std::string::npos) << over.message();
  EXPECT_TRUE(bob.Make(Envs(10), &more).ok());
  EXPECT_EQ(bob.Make(Envs(7), &more).code(), StatusCode::kResourceExhausted);
  EXPECT_TRUE(alice.Make(Envs(1), &more).ok());
}

// Opens a Session stream and makes a vector on it.
std::unique_ptr<Session> OpenSessionWithEnvs(const std::shared_ptr<grpc::Channel>& channel,
                                             uint64_t* vector_id) {
  auto session = Session::Open(channel);
  v1::SessionRequest make;
  make.mutable_make()->set_num_envs(1);
  v1::SessionResponse reply;
  EXPECT_TRUE(session->Send(make).ok());
  EXPECT_TRUE(session->Receive(&reply).ok());
  *vector_id = reply.make().vector_id();
  return session;
}

Status SessionReset(Session* session, uint64_t vector_id) {
  v1::SessionRequest reset;
  reset.mutable_reset()->set_vector_id(vector_id);
  v1::SessionResponse reply;
  LANDER_RETURN_IF_ERROR(session->Send(reset));
  return session->Receive(&reply);
}

TEST_F(SecurityTest, SighupReloadAddsAndRevokesTokensWithSessionsLive) {
  WriteFileAtomically(tokens_, Line("alice-token", "alice") + Line("bob-token", "bob"));
  auto server = Start({"--auth-tokens", tokens_.string()});
  ASSERT_NE(server, nullptr);
  const std::string address = server->grpc_address();
  uint64_t alice_vector = 0, bob_vector = 0;
  auto alice = OpenSessionWithEnvs(ChannelTo(address, Token("alice-token")), &alice_vector);
  auto bob = OpenSessionWithEnvs(ChannelTo(address, Token("bob-token")), &bob_vector);
  ASSERT_TRUE(SessionReset(alice.get(), alice_vector).ok());
  ASSERT_TRUE(SessionReset(bob.get(), bob_vector).ok());
  EXPECT_EQ(GetSpec(ChannelTo(address, Token("carol-token"))).code(), StatusCode::kUnauthenticated);

  // A broken file is refused and the old tokens stay.
  WriteFileAtomically(tokens_, "not a token line\n");
  server->Signal(SIGHUP);
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (ServerLog().find("SIGHUP: keeping the 2 token(s)") == std::string::npos &&
         Clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(50));
  }
  EXPECT_NE(ServerLog().find("line 1: the first field must be"), std::string::npos) << ServerLog();
  EXPECT_TRUE(SessionReset(alice.get(), alice_vector).ok());
  EXPECT_TRUE(GetSpec(ChannelTo(address, Token("alice-token"))).ok());

  // Revoke alice, add carol.
  WriteFileAtomically(tokens_, Line("bob-token", "bob") + Line("carol-token", "carol"));
  server->Signal(SIGHUP);
  Status carol = Status::Unavailable("not tried");
  while (Clock::now() < deadline &&
         !(carol = GetSpec(ChannelTo(address, Token("carol-token")))).ok()) {
    std::this_thread::sleep_for(milliseconds(50));
  }
  EXPECT_TRUE(carol.ok()) << carol.ToString();
  EXPECT_EQ(GetSpec(ChannelTo(address, Token("alice-token"))).code(), StatusCode::kUnauthenticated);
  // alice's live session was ended by the server; bob's goes on with its envs.
  const Status ended = SessionReset(alice.get(), alice_vector);
  EXPECT_FALSE(ended.ok());
  EXPECT_FALSE(alice->stream_status().ok()) << "the stream itself must be over";
  EXPECT_NE(ServerLog().find("of client 'alice': its token was revoked"), std::string::npos)
      << ServerLog();
  EXPECT_TRUE(SessionReset(bob.get(), bob_vector).ok());
  EXPECT_TRUE(bob->Finish().ok());
  EXPECT_TRUE(server->running());
}

TEST_F(SecurityTest, ABadTokenFileStopsTheServerAtStart) {
  WriteFileAtomically(tokens_, Line("t", "alice") + Line("u", "bob", "max_envs=lots"));
  const std::string log = (dir_ / "server.err").string();
  auto run = [&](const fs::path& file) {
    const std::string command = DefaultServerBinary() + " --metrics '' --auth-tokens " +
                                file.string() + " >/dev/null 2>" + log;
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run(tokens_), 2);
  EXPECT_NE(ServerLog().find(tokens_.string() + ": line 2: max_envs wants a whole number"),
            std::string::npos)
      << ServerLog();
  EXPECT_EQ(run(dir_ / "missing"), 2);
  EXPECT_NE(ServerLog().find("cannot read the token file"), std::string::npos) << ServerLog();
}

// ---- Secure by default ---------------------------------------------------------------------

TEST_F(SecurityTest, NonLoopbackListenersNeedTlsAndTokensOrInsecure) {
  Status status;
  Start({"--listen", "0.0.0.0:0"}, &status);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(ServerLog().find("needs TLS (--tls-cert, --tls-key) and tokens (--auth-tokens); both "
                             "are missing"),
            std::string::npos)
      << ServerLog();
  WriteFileAtomically(tokens_, Line("t", "alice"));
  Start({"--listen", "0.0.0.0:0", "--auth-tokens", tokens_.string()}, &status);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(ServerLog().find("TLS is missing"), std::string::npos) << ServerLog();

  auto insecure = Start({"--listen", "0.0.0.0:0", "--insecure"});
  ASSERT_NE(insecure, nullptr);
  EXPECT_NE(ServerLog().find("--insecure: listening on 0.0.0.0:0 without TLS or tokens"),
            std::string::npos)
      << ServerLog();
  const std::string port = insecure->grpc_address().substr(insecure->grpc_address().rfind(':'));
  EXPECT_TRUE(GetSpec(ChannelTo("127.0.0.1" + port, {})).ok());

  const fs::path pki = MakePki("pki");
  std::vector<std::string> args = TlsArgs(pki);
  args.insert(args.end(), {"--listen", "0.0.0.0:0", "--auth-tokens", tokens_.string()});
  auto secure = Start(args);
  ASSERT_NE(secure, nullptr);
  EXPECT_EQ(ServerLog().find("--insecure"), std::string::npos) << ServerLog();
  const std::string secure_port = secure->grpc_address().substr(secure->grpc_address().rfind(':'));
  EXPECT_TRUE(GetSpec(ChannelTo("127.0.0.1" + secure_port, TrustOnly(pki, "t"))).ok());
}

TEST_F(SecurityTest, PortsAboveTheRangeAreRefusedAndUnixSocketsPrintADialableAddress) {
  Status status;
  Start({"--listen", "127.0.0.1:99999"}, &status);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(ServerLog().find("port '99999' is not a number in 0..65535"), std::string::npos)
      << ServerLog();

  const std::string target = "unix://" + (dir_ / "lander.sock").string();
  auto server = Start({"--listen", target});
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(server->grpc_address(), target);
  EXPECT_TRUE(GetSpec(ChannelTo(server->grpc_address(), {})).ok());
}

// A second server on a port the first holds must not start and share it (gRPC's default
// SO_REUSEPORT would let it, and the kernel would split clients between the two).
TEST_F(SecurityTest, ATakenPortIsRefusedNotShared) {
  auto first = Start({});
  ASSERT_NE(first, nullptr);
  Status status;
  EXPECT_EQ(Start({"--listen", first->grpc_address()}, &status), nullptr);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(ServerLog().find("cannot listen for gRPC on " + first->grpc_address()),
            std::string::npos)
      << ServerLog();
  EXPECT_TRUE(GetSpec(ChannelTo(first->grpc_address(), {})).ok());
}

// The HTTP status curl gets for /metrics with `user_password` ("" = no credentials).
std::string CurlStatus(const std::string& address, const std::string& user_password) {
  const std::string command = "curl -s -o /dev/null -w '%{http_code}' " +
                              (user_password.empty() ? "" : "-u '" + user_password + "' ") +
                              "http://" + address + "/metrics";
  std::string out;
  if (FILE* pipe = popen(command.c_str(), "r"); pipe != nullptr) {
    char buffer[64];
    while (fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
    pclose(pipe);
  }
  return out;
}

TEST_F(SecurityTest, MetricsAuthAsksForBasicAuth) {
  WriteFileAtomically(dir_ / "metrics-users", Line("scrape-password", "prometheus"));
  auto server = Start({"--metrics-auth", (dir_ / "metrics-users").string()});
  ASSERT_NE(server, nullptr);
  EXPECT_EQ(CurlStatus(server->metrics_address(), ""), "401");
  EXPECT_EQ(CurlStatus(server->metrics_address(), "prometheus:wrong"), "401");
  EXPECT_EQ(CurlStatus(server->metrics_address(), "someone:scrape-password"), "401");
  EXPECT_EQ(CurlStatus(server->metrics_address(), "prometheus:scrape-password"), "200");
}

// ---- The trainer ---------------------------------------------------------------------------

TEST_F(SecurityTest, TrainerTrainsOverTlsWithAToken) {
  const fs::path pki = MakePki("pki");
  WriteFileAtomically(tokens_, Line("trainer-token", "trainer", "max_envs=4"));
  WriteFileAtomically(dir_ / "trainer.token", "trainer-token\n");
  std::vector<std::string> args = TlsArgs(pki);
  args.insert(args.end(), {"--auth-tokens", tokens_.string()});
  auto server = Start(args);
  ASSERT_NE(server, nullptr);
  const fs::path run = dir_ / "run";
  const std::string command =
      std::string(LANDER_TRAIN_BINARY_PATH) + " train --server " + server->grpc_address() +
      " --tls-ca " + (pki / "ca.pem").string() + " --token-file " +
      (dir_ / "trainer.token").string() +
      " --steps 512 --envs 4 --rollout-steps 64 --minibatches 2 --epochs 1 --hidden 16,16"
      " --metrics off --no-plot --progress-every 0 --output " +
      run.string() + " >" + (dir_ / "train.out").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << ReadFile(dir_ / "train.out");
  EXPECT_NE(ReadFile(run / "summary.txt").find("env_steps=512"), std::string::npos)
      << ReadFile(dir_ / "train.out");
  // The same run without the token is refused, and says why.
  const std::string refused = std::string(LANDER_TRAIN_BINARY_PATH) + " train --server " +
                              server->grpc_address() + " --tls-ca " + (pki / "ca.pem").string() +
                              " --steps 256 --envs 4 --metrics off --no-plot --retry-timeout 0 "
                              "--output " +
                              (dir_ / "run2").string() + " >" + (dir_ / "refused.out").string() +
                              " 2>&1";
  EXPECT_NE(std::system(refused.c_str()), 0);
  EXPECT_NE(ReadFile(dir_ / "refused.out").find("UNAUTHENTICATED"), std::string::npos)
      << ReadFile(dir_ / "refused.out");
}

}  // namespace
}  // namespace lander::testing
