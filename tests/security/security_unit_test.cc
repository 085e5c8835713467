// Copyright 2026 The Lunar Lander Service Authors.
//
// The pure parts of security: the --auth-tokens parser, what a --listen address exposes, and
// how clients load their TLS files and token.

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "client/security.h"
#include "server/auth/token_file.h"
#include "server/listen_address.h"

namespace lander::server {
namespace {

const std::string kDigestA(64, 'a');
const std::string kDigestB = "0123456789ABCDEF0123456789abcdef0123456789abcdef0123456789abcdef";

TEST(TokenFileTest, ParsesEntriesOptionsCommentsAndBlankLines) {
  std::vector<TokenEntry> entries;
  const std::string text = "# issued 2026-12-16\n\n" + kDigestA + " alice max_envs=8  # trainer\n" +
                           "\t" + kDigestB + "\tdash scope=read-only\r\n";
  ASSERT_TRUE(ParseTokenFile(text, &entries).ok());
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].client_id, "alice");
  EXPECT_EQ(entries[0].max_envs, 8);
  EXPECT_FALSE(entries[0].read_only);
  EXPECT_EQ(DigestHex(entries[0].digest), kDigestA);
  EXPECT_EQ(entries[1].client_id, "dash");
  EXPECT_EQ(entries[1].max_envs, 0);
  EXPECT_TRUE(entries[1].read_only);
  EXPECT_EQ(DigestHex(entries[1].digest),
            "0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef");
}

TEST(TokenFileTest, EmptyFileIsNoTokens) {
  std::vector<TokenEntry> entries(1);
  ASSERT_TRUE(ParseTokenFile("", &entries).ok());
  EXPECT_TRUE(entries.empty());
  ASSERT_TRUE(ParseTokenFile("# nobody yet\n\n", &entries).ok());
  EXPECT_TRUE(entries.empty());
}

TEST(TokenFileTest, ErrorsNameTheLineAndLeaveNothing) {
  struct Case {
    std::string text;
    std::string want;  // in the message
  };
  const std::vector<Case> cases = {
      {"# ok\n" + kDigestA.substr(1) + " alice\n", "line 2: the first field must be"},
      {std::string(63, 'a') + "g alice\n", "line 1: the first field must be"},
      {kDigestA + "\n", "line 1: the digest must be followed by a client id"},
      {kDigestA + " alice max_envs=0\n", "line 1: max_envs wants a whole number"},
      {kDigestA + " alice max_envs=8x\n", "line 1: max_envs"},
      {kDigestA + " alice max_envs=99999999999\n", "line 1: max_envs"},
      {kDigestA + " alice scope=admin\n", "line 1: scope is read-only or read-write"},
      {kDigestA + " alice colour=blue\n", "line 1: unknown option 'colour'"},
      {kDigestA + " alice read-only\n", "line 1: option 'read-only' is not key=value"},
      {kDigestA + " alice max_envs=1 max_envs=2\n", "line 1: option 'max_envs' given twice"},
      {kDigestA + " alice\n\n" + kDigestA + " bob\n", "line 3: this digest already appears"},
      // A digest pasted where an option goes is shown by its length only.
      {kDigestA + " alice " + kDigestA + "\n", "option a 64-character value is not key=value"},
      {kDigestA + " alice x" + kDigestA + "=1\n", "unknown option a 65-character value"},
      {kDigestA + " alice scope=" + kDigestA + "\n", "got a 64-character value"},
  };
  for (const Case& c : cases) {
    std::vector<TokenEntry> entries(1);
    const Status status = ParseTokenFile(c.text, &entries);
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_NE(status.message().find(c.want), std::string::npos) << status.message();
    EXPECT_EQ(status.message().find(kDigestA.substr(0, 16)), std::string::npos)
        << "a digest was quoted back: " << status.message();
    EXPECT_TRUE(entries.empty()) << c.text;
  }
}

TEST(ListenAddressTest, LoopbackAndUnixAreLoopbackEverythingElseIsNot) {
  ListenAddress a;
  for (const char* text : {"127.0.0.1:50051", "127.9.8.7:0", "localhost:1", "[::1]:50051",
                           "unix:///tmp/lander.sock", "unix:relative.sock", "unix-abstract:x"}) {
    ASSERT_TRUE(ParseListenAddress(text, &a).ok()) << text;
    EXPECT_TRUE(a.loopback) << text;
  }
  for (const char* text :
       {"0.0.0.0:50051", "[::]:50051", "10.0.0.5:1", "lander-server:50051", "128.0.0.1:5"}) {
    ASSERT_TRUE(ParseListenAddress(text, &a).ok()) << text;
    EXPECT_FALSE(a.loopback) << text;
  }
}

TEST(ListenAddressTest, PortsOutsideTheRangeAreRefused) {
  ListenAddress a;
  for (const char* text : {"127.0.0.1:99999", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:",
                           "127.0.0.1:http", "127.0.0.1", "127.0.0.1:5x", ":50051", "[::1:50051"}) {
    const Status status = ParseListenAddress(text, &a);
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << text;
    EXPECT_NE(status.message().find("--listen"), std::string::npos) << status.message();
  }
  ASSERT_TRUE(ParseListenAddress("127.0.0.1:65535", &a).ok());
  EXPECT_EQ(a.port, 65535);
}

TEST(ListenAddressTest, RefusalsQuoteTheAddressAndSayWhatIsWrong) {
  ListenAddress a;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"127.0.0.1", "'127.0.0.1' has no port (expected HOST:PORT"},
      {":50051", "':50051' has no host (expected HOST:PORT"},
      {"[::1:50051", "'[::1:50051' has a malformed host (expected HOST:PORT"},
      {"127.0.0.1:99999", "'127.0.0.1:99999': port '99999' is not a number in 0..65535 (expected"},
  };
  for (const auto& [text, want] : cases) {
    const Status status = ParseListenAddress(text, &a);
    EXPECT_NE(status.message().find(want), std::string::npos) << status.message();
  }
}

TEST(ListenAddressTest, DialAddressIsWhatAClientDials) {
  ListenAddress a;
  ASSERT_TRUE(ParseListenAddress("unix:///tmp/x.sock", &a).ok());
  EXPECT_EQ(DialAddress(a, 1), "unix:///tmp/x.sock");
  ASSERT_TRUE(ParseListenAddress("127.0.0.1:0", &a).ok());
  EXPECT_EQ(DialAddress(a, 43210), "127.0.0.1:43210");
}

class ClientSecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/lander-client-security-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    unsetenv(kTokenEnvironmentVariable);
  }
  void TearDown() override {
    unsetenv(kTokenEnvironmentVariable);
    std::filesystem::remove_all(dir_);
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path) << text;
    return path;
  }
  std::string dir_;
};

TEST_F(ClientSecurityTest, TokenFromFileBeatsEnvironmentAndIsTrimmed) {
  ChannelSecurity security;
  setenv(kTokenEnvironmentVariable, "from-env", 1);
  ASSERT_TRUE(LoadChannelSecurity({}, &security).ok());
  EXPECT_EQ(security.token, "from-env");
  EXPECT_FALSE(security.tls);
  ASSERT_TRUE(LoadChannelSecurity({.token_file = Write("t", "  from-file\n")}, &security).ok());
  EXPECT_EQ(security.token, "from-file");
}

TEST_F(ClientSecurityTest, BadFilesAreErrorsNamingTheFlag) {
  ChannelSecurity security;
  Status s = LoadChannelSecurity({.token_file = dir_ + "/missing"}, &security);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("--token-file"), std::string::npos) << s.message();
  s = LoadChannelSecurity({.token_file = Write("two", "a b\n")}, &security);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  s = LoadChannelSecurity({.token_file = Write("blank", "\n\n")}, &security);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  s = LoadChannelSecurity({.tls_cert = Write("c", "x")}, &security);
  EXPECT_NE(s.message().find("--tls-key"), std::string::npos) << s.message();
  s = LoadChannelSecurity({.tls_ca = dir_ + "/nope"}, &security);
  EXPECT_NE(s.message().find("--tls-ca"), std::string::npos) << s.message();
}

TEST_F(ClientSecurityTest, TlsFilesAreLoadedAsText) {
  ChannelSecurity security;
  ASSERT_TRUE(LoadChannelSecurity({.tls_ca = Write("ca", "CA PEM"),
                                   .tls_cert = Write("cert", "CERT PEM"),
                                   .tls_key = Write("key", "KEY PEM")},
                                  &security)
                  .ok());
  EXPECT_TRUE(security.tls);
  EXPECT_EQ(security.root_certs, "CA PEM");
  EXPECT_EQ(security.cert_chain, "CERT PEM");
  EXPECT_EQ(security.private_key, "KEY PEM");
}

}  // namespace
}  // namespace lander::server
