// Copyright 2026 The Lunar Lander Service Authors.
//
// SpreadTargets: how sessions are spread over the replicas behind one name.

#include <gtest/gtest.h>

#include "client/channel.h"

namespace lander {
namespace {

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

}  // namespace
}  // namespace lander
