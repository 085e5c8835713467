// Copyright 2026 The Lunar Lander Service Authors.
//
// The Pushgateway client's URL parsing and refusals, and that a push with no gateway listening
// fails quickly without stopping anything. Pushes to a real gateway: e2e_test.cc.

#include "trainer/push.h"

#include <gtest/gtest.h>

#include <chrono>

namespace lander::trainer {
namespace {

PushgatewayAddress Parsed(const std::string& url) {
  PushgatewayAddress a;
  const Status s = ParsePushgatewayUrl(url, &a);
  EXPECT_TRUE(s.ok()) << url << ": " << s.ToString();
  return a;
}

TEST(PushgatewayUrlTest, SplitsSchemeHostAndPort) {
  PushgatewayAddress a = Parsed("http://127.0.0.1:9091");
  EXPECT_EQ(a.host, "http://127.0.0.1");
  EXPECT_EQ(a.port, "9091");
  a = Parsed("http://pushgateway/");
  EXPECT_EQ(a.host, "http://pushgateway");
  EXPECT_EQ(a.port, "9091");  // the Pushgateway's own default
  a = Parsed("https://[::1]:19091");
  EXPECT_EQ(a.host, "https://[::1]");
  EXPECT_EQ(a.port, "19091");
}

TEST(PushgatewayUrlTest, RefusesMalformedUrlsWithTheExpectedForm) {
  for (const char* url :
       {"127.0.0.1:9091", "", "ftp://h:1", "http://", "http://:9091", "http://h:0",
        "http://h:65536", "http://h:9o91", "http://h:", "http://h:9091/metrics",
        "http://user@h:9091", "http://[::1", "http://[::1]x"}) {
    PushgatewayAddress a;
    const Status s = ParsePushgatewayUrl(url, &a);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << url;
    EXPECT_NE(s.message().find("expected http://HOST[:PORT]"), std::string::npos) << s.message();
  }
}

TEST(MetricsPusherTest, RefusesABadInstanceOrPeriod) {
  auto registry = std::make_shared<prometheus::Registry>();
  std::unique_ptr<MetricsPusher> pusher;
  EXPECT_EQ(
      MetricsPusher::Start({.url = "http://127.0.0.1:1", .instance = "a/b"}, registry, &pusher)
          .code(),
      StatusCode::kInvalidArgument);
  EXPECT_EQ(MetricsPusher::Start({.url = "http://127.0.0.1:1", .instance = "", .every_seconds = -1},
                                 registry, &pusher)
                .code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(pusher, nullptr);
}

TEST(MetricsPusherTest, WithoutAGatewayTheFinalPushFailsQuickly) {
  auto registry = std::make_shared<prometheus::Registry>();
  std::unique_ptr<MetricsPusher> pusher;
  // Port 1 on loopback: nothing listens there, the connection is refused at once.
  ASSERT_TRUE(
      MetricsPusher::Start({.url = "http://127.0.0.1:1", .instance = "unit", .every_seconds = 0.01},
                           registry, &pusher)
          .ok());
  EXPECT_EQ(pusher->group_url(), "http://127.0.0.1:1/metrics/job/lander-train/instance/unit");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(pusher->Finish(5));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

}  // namespace
}  // namespace lander::trainer
