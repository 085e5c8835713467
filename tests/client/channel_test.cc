// Copyright 2026 The Lunar Lander Service Authors.
//
// SpreadTargets: how sessions are spread over the replicas behind one name, and how the
// address lists it makes still verify TLS against that name (tls_server_name).

#include "client/channel.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/server_process.h"

namespace lander {
namespace {

namespace fs = std::filesystem;
using testing::ServerProcess;

TEST(SpreadTargetsTest, ResolvesANameIntoAddressLists) {
  const std::vector<std::string> t = SpreadTargets("dns:///localhost:50051", 3);
  ASSERT_EQ(t.size(), 3u);
  for (const std::string& target : t) EXPECT_EQ(target, "ipv4:127.0.0.1:50051");
  EXPECT_EQ(SpreadTargets("localhost:7000", 1), std::vector<std::string>{"ipv4:127.0.0.1:7000"});
}

TEST(SpreadTargetsTest, LeavesExplicitTargetsAlone) {
  for (const std::string target : {"unix:///tmp/lander.sock", "ipv4:127.0.0.1:1,127.0.0.2:1",
                                   "[::1]:50051", "no-such-host.invalid:50051"}) {
    EXPECT_EQ(SpreadTargets(target, 2), std::vector<std::string>(2, target)) << target;
  }
}

TEST(TargetHostNameTest, NamesTheHostOfNameTargetsOnly) {
  EXPECT_EQ(TargetHostName("dns:///lander-server:50051"), "lander-server");
  EXPECT_EQ(TargetHostName("server:50051"), "server");
  for (const std::string target : {"unix:///tmp/lander.sock", "ipv4:127.0.0.1:1,127.0.0.2:1",
                                   "[::1]:50051", "dns://8.8.8.8/server:50051", "server"}) {
    EXPECT_EQ(TargetHostName(target), "") << target;
  }
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A TLS server whose certificate names localhost, 127.0.0.1 and lander.test (make-test-pki.sh),
// dialed through a two-address list like the ones SpreadTargets makes for the trainer.
class TlsServerNameTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/lander-tls-name-test-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    const std::string make = "bash " LANDER_SOURCE_DIR "/scripts/make-test-pki.sh " +
                             dir_.string() + " lander.test >/dev/null";
    ASSERT_EQ(std::system(make.c_str()), 0) << make;
    ASSERT_TRUE(ServerProcess::Start({"--tls-cert", (dir_ / "server.pem").string(), "--tls-key",
                                      (dir_ / "server.key").string()},
                                     &server_)
                    .ok());
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }

  // Whether a TLS channel to the address list completes its handshake.
  bool Connects(const std::string& tls_server_name, std::chrono::seconds patience) {
    static int connection = 1;
    ChannelConfig config;
    config.target = "ipv4:" + server_->grpc_address() + "," + server_->grpc_address();
    config.security.tls = true;
    config.security.root_certs = ReadFile(dir_ / "ca.pem");
    config.tls_server_name = tls_server_name;
    config.connection_index = connection++;
    return CreateLanderChannel(config)->WaitForConnected(std::chrono::system_clock::now() +
                                                         patience);
  }

  fs::path dir_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(TlsServerNameTest, AnAddressListVerifiesAgainstTheGivenName) {
  EXPECT_TRUE(Connects("lander.test", std::chrono::seconds(10)));
  EXPECT_TRUE(Connects("localhost", std::chrono::seconds(10)));
}

TEST_F(TlsServerNameTest, WithoutTheNameOrWithAnotherTheHandshakeFails) {
  // The list itself would be the name to verify, which no certificate carries.
  EXPECT_FALSE(Connects("", std::chrono::seconds(3)));
  EXPECT_FALSE(Connects("elsewhere.test", std::chrono::seconds(3)));
}

}  // namespace
}  // namespace lander
