// Copyright 2026 The Lunar Lander Service Authors.
//
// The lander-client binary against a real lander-server: play prints one line per episode
// with the same returns as the in-process simulator, and health's exit code tells serving
// from unreachable.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "server/sim/heuristic.h"
#include "server/sim/local_vector_env.h"
#include "tests/support/server_process.h"

namespace lander::testing {
namespace {

struct RunResult {
  int exit_code = -1;
  std::string out;
};

// Runs lander-client with `args` (stderr merged into the output).
RunResult RunClient(const std::string& args) {
  RunResult result;
  const std::string command = std::string(LANDER_CLIENT_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// The return of one heuristic episode in-process, seeded as `play --seed` seeds it.
double LocalHeuristicReturn(uint64_t seed) {
  VectorEnvSpec spec;
  spec.autoreset = AutoresetMode::kDisabled;
  std::unique_ptr<LocalVectorEnv> env;
  EXPECT_TRUE(LocalVectorEnv::Create(spec, nullptr, &env).ok());
  VectorStep step;
  ResetArgs reset;
  reset.seed = seed;
  EXPECT_TRUE(env->Reset(reset, &step).ok());
  double total = 0.0;
  for (;;) {
    Observation obs;
    std::copy_n(step.observations.begin(), kObservationSize, obs.begin());
    const std::array<int32_t, 1> action = {HeuristicDiscreteAction(obs)};
    EXPECT_TRUE(env->StepDiscrete(action, &step).ok());
    total += step.rewards[0];
    if (step.terminated[0] != 0 || step.truncated[0] != 0) return total;
  }
}

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Status status = ServerProcess::Start(std::vector<std::string>{}, &server_);
    ASSERT_TRUE(status.ok()) << status.ToString();
  }
  static void TearDownTestSuite() { server_.reset(); }
  static std::string Server() { return "--server " + server_->grpc_address(); }

  static std::unique_ptr<ServerProcess> server_;
};

std::unique_ptr<ServerProcess> CliTest::server_;

TEST_F(CliTest, PlayHeuristicPrintsEachEpisodeWithTheSimulatorsReturns) {
  const RunResult run = RunClient(Server() + " play --policy heuristic --episodes 3 --seed 0");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  static const std::regex kLine(R"(^Test Episode (\d+), Total Reward: (-?\d+\.\d)$)");
  std::vector<std::string> rewards;
  std::istringstream lines(run.out);
  std::string line;
  bool summary = false;
  while (std::getline(lines, line)) {
    std::smatch m;
    if (std::regex_match(line, m, kLine)) {
      EXPECT_EQ(m[1], std::to_string(rewards.size() + 1));
      rewards.push_back(m[2]);
    } else if (line.rfind("Summary: 3 episodes", 0) == 0) {
      summary = true;
    }
  }
  ASSERT_EQ(rewards.size(), 3u) << run.out;
  EXPECT_TRUE(summary) << run.out;
  for (int k = 0; k < 3; ++k) {
    char expected[32];
    std::snprintf(expected, sizeof(expected), "%.1f", LocalHeuristicReturn(k));
    EXPECT_EQ(rewards[k], expected) << "episode " << k + 1 << " (seed " << k << ")";
  }
}

TEST_F(CliTest, PlayRandomContinuousWithWindRuns) {
  const RunResult run =
      RunClient(Server() + " play --policy random --continuous --wind --episodes 2 --seed 5");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("Test Episode 2, Total Reward: "), std::string::npos) << run.out;
}

TEST_F(CliTest, HealthExitsZeroWhenServing) {
  const RunResult run = RunClient(Server() + " health");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("SERVING"), std::string::npos) << run.out;
}

TEST_F(CliTest, SpecPrintsTheServersSpec) {
  const RunResult run = RunClient(Server() + " spec");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("\"env_id\": \"LunarLander-v3\""), std::string::npos) << run.out;
}

TEST_F(CliTest, BenchPrintsEveryCellAndWritesJson) {
  const std::string json_path = ::testing::TempDir() + "/client_bench.json";
  const RunResult run = RunClient(Server() +
                                  " bench --workers 1 --batches 1,8 --sessions 1,2 --seconds 0.05"
                                  " --rounds 1 --warmup-seconds 0 --json " +
                                  json_path);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("session stream"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("remote/in-process"), std::string::npos) << run.out;
  std::ifstream file(json_path);
  ASSERT_TRUE(file.good());
  const nlohmann::json json = nlohmann::json::parse(file);
  EXPECT_GT(json["latency"]["session"]["calls"].get<int>(), 0);
  EXPECT_GT(json["latency"]["unary"]["p50_us"].get<double>(), 0.0);
  ASSERT_EQ(json["throughput"].size(), 4u);
  for (const auto& row : json["throughput"]) {
    EXPECT_GT(row["remote_env_steps_per_s"].get<double>(), 0.0) << row.dump();
    EXPECT_GT(row["remote_pipelined_env_steps_per_s"].get<double>(), 0.0) << row.dump();
    EXPECT_GT(row["in_process_env_steps_per_s"].get<double>(), 0.0) << row.dump();
  }
}

TEST_F(CliTest, FairnessPrintsVictimAloneAndBesideTheNeighbourAndWritesJson) {
  const std::string json_path = ::testing::TempDir() + "/client_fairness.json";
  const RunResult run = RunClient(Server() +
                                  " --client-id fairness-test fairness --seconds 0.2 --rounds 2"
                                  " --warmup-seconds 0.05 --neighbour-sessions 2"
                                  " --neighbour-envs 64 --json " +
                                  json_path);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("victim step, beside the neighbour"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("session GetSpec (RPC floor), alone"), std::string::npos) << run.out;
  std::ifstream file(json_path);
  ASSERT_TRUE(file.good());
  const nlohmann::json json = nlohmann::json::parse(file);
  for (const char* figure :
       {"victim_step_alone", "victim_step_beside", "floor_alone", "floor_beside"}) {
    EXPECT_GT(json[figure]["calls"].get<int>(), 0) << figure;
    EXPECT_GT(json[figure]["p99_us"].get<double>(), 0.0) << figure;
  }
  EXPECT_GT(json["neighbour_env_steps_per_s"].get<double>(), 0.0);
  EXPECT_EQ(json["neighbour_envs"].get<int>(), 64);
  // The figure that transfers between machines: the victim against the floor beside it.
  EXPECT_DOUBLE_EQ(json["p99_over_floor_beside"].get<double>(),
                   json["victim_step_beside"]["p99_us"].get<double>() /
                       json["floor_beside"]["p99_us"].get<double>());
  EXPECT_NE(run.out.find("victim step p99 / RPC floor p99, both beside the neighbour"),
            std::string::npos)
      << run.out;
}

TEST_F(CliTest, FairnessSaysWhichFlagsTheNeighboursEnvsNeed) {
  // The default per-client quota (1,024 envs) cannot hold 4 x 1,024 envs of one client.
  const RunResult run = RunClient(Server() + " fairness --seconds 0.1");
  EXPECT_NE(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("RESOURCE_EXHAUSTED"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("--max-envs-per-client"), std::string::npos) << run.out;
}

// The integer after `label` on the line that starts with `prefix` (-1 if absent).
long long FigureAfter(const std::string& out, const std::string& prefix, const std::string& label) {
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(prefix, 0) != 0) continue;
    const size_t at = line.find(label);
    if (at == std::string::npos) return -1;
    return std::stoll(line.substr(at + label.size()));
  }
  return -1;
}

TEST_F(CliTest, LoadWithChurnFailsNothingAndLeavesNothingLive) {
  const RunResult run = RunClient(Server() +
                                  " load --sessions 16 --envs 2 --seconds 1.5 --connections 2"
                                  " --churn 0.5 --churn-mean-seconds 0.2 --settle-seconds 5"
                                  " --metrics " +
                                  server_->metrics_address());
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("request errors: none"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("stream errors (churn's own cancels apart): none"), std::string::npos)
      << run.out;
  EXPECT_GT(FigureAfter(run.out, "env steps/s:", "env steps/s: "), 0) << run.out;
  // Mean life 0.2 s over 1.5 s: every slot lives several times, half the lives cut short.
  EXPECT_GT(FigureAfter(run.out, "streams:", "streams: "), 16) << run.out;
  EXPECT_GT(FigureAfter(run.out, "streams:", "closed cleanly, "), 0) << run.out;  // cut short
  EXPECT_EQ(FigureAfter(run.out, "server after:", "envs "), 0) << run.out;
  EXPECT_EQ(FigureAfter(run.out, "server after:", "sessions "), 0) << run.out;
  EXPECT_GE(FigureAfter(run.out, "server during", "envs "), 2) << run.out;
}

TEST_F(CliTest, LoadRpcFloorSendsGetSpecInsteadOfSteps) {
  const RunResult run = RunClient(Server() + " load --sessions 4 --seconds 0.3 --request spec");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("rpc floor: in-session GetSpec"), std::string::npos) << run.out;
  EXPECT_GT(FigureAfter(run.out, "step requests:", "step requests: "), 4) << run.out;
}

TEST_F(CliTest, LoadCountsRefusedRequestsByCodeAndFails) {
  // Three vectors of 600 envs exceed the default per-client quota (1,024 envs): at least
  // one Make is refused, and the run says so and exits non-zero.
  const RunResult run = RunClient(Server() +
                                  " --client-id load-quota-test load --sessions 3"
                                  " --envs 600 --seconds 0.3 --settle-seconds 5");
  EXPECT_NE(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("request errors: RESOURCE_EXHAUSTED"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("request(s) and"), std::string::npos) << run.out;
}

TEST(CliStandaloneTest, HealthExitsNonZeroWithoutAServer) {
  // A port that was just served and is now closed: nothing listens there.
  std::string address;
  {
    std::unique_ptr<ServerProcess> server;
    ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &server).ok());
    address = server->grpc_address();
    ASSERT_EQ(server->Stop(), 0);
  }
  const RunResult run = RunClient("--server " + address + " health --timeout-ms 1000");
  EXPECT_NE(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("UNAVAILABLE"), std::string::npos) << run.out;
}

TEST(CliStandaloneTest, PlayWithoutAServerFailsWithAMessage) {
  std::string address;
  {
    std::unique_ptr<ServerProcess> server;
    ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &server).ok());
    address = server->grpc_address();
    ASSERT_EQ(server->Stop(), 0);
  }
  const RunResult run = RunClient("--server " + address + " play --episodes 1");
  EXPECT_NE(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("UNAVAILABLE"), std::string::npos) << run.out;
}

}  // namespace
}  // namespace lander::testing
