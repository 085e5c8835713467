// Copyright 2026 The Lunar Lander Service Authors.
//
// The trainer against real lander-server processes on loopback: remote training equals
// in-process training, lander-train's train / eval / resume / Ctrl-C as a user runs them, and
// recovery when the server is killed and restarted mid-run.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "tests/support/server_process.h"
#include "trainer/train.h"

extern char** environ;

namespace lander::trainer {
namespace {

namespace fs = std::filesystem;
using lander::testing::ServerProcess;

// A child process with stdout and stderr sent to files.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& stdout_path) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_path.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const std::string err = stdout_path.string() + ".err";
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      Wait();
    }
  }
  void Signal(int sig) { ::kill(pid_, sig); }
  // Exit code, or -signal.
  int Wait() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool WaitFor(const std::function<bool()>& condition, std::chrono::seconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return condition();
}

class TrainerE2eTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("lander_e2e_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &server_).ok());
  }
  void TearDown() override { fs::remove_all(dir_); }

  TrainOptions Tiny(int iterations) {
    TrainOptions o;
    o.fast.num_envs = 4;
    o.fast.rollout_steps = 64;
    o.fast.minibatches = 2;
    o.fast.epochs = 2;
    o.fast.hidden = {32, 32};
    o.seed = 3;
    o.max_env_steps = iterations * 256;
    o.log_every = 0;
    o.progress_every_seconds = 1000;
    o.plot = false;
    o.out = &sink_;
    return o;
  }

  std::vector<std::string> Cli(std::vector<std::string> args) {
    args.insert(args.begin(), LANDER_TRAIN_BINARY_PATH);
    return args;
  }

  fs::path dir_;
  std::unique_ptr<ServerProcess> server_;
  std::ostringstream sink_;
};

TEST_F(TrainerE2eTest, RemoteTrainingEqualsInProcessTraining) {
  auto local = MakeLocalEnvFactory(1);
  TrainResult in_process;
  ASSERT_TRUE(Train(Tiny(4), local.get(), nullptr, nullptr, &in_process).ok());
  for (int streams : {1, 2}) {
    RemoteEnvConfig config;
    config.servers = {server_->grpc_address()};
    config.streams = streams;
    auto remote = MakeRemoteEnvFactory(config);
    TrainResult r;
    ASSERT_TRUE(Train(Tiny(4), remote.get(), nullptr, nullptr, &r).ok()) << streams;
    ASSERT_EQ(r.history.episodes().size(), in_process.history.episodes().size()) << streams;
    for (size_t i = 0; i < r.history.episodes().size(); ++i) {
      EXPECT_EQ(r.history.episodes()[i].episode_return,
                in_process.history.episodes()[i].episode_return)
          << "streams " << streams << " episode " << i;
    }
    ASSERT_EQ(r.history.updates().size(), 4u);
    EXPECT_EQ(r.history.updates().back().stats.policy_loss,
              in_process.history.updates().back().stats.policy_loss);
  }
}

TEST_F(TrainerE2eTest, EnvsSpreadOverTwoServers) {
  std::unique_ptr<ServerProcess> second;
  ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{}, &second).ok());
  RemoteEnvConfig config;
  config.servers = {server_->grpc_address(), second->grpc_address()};
  auto remote = MakeRemoteEnvFactory(config);
  auto local = MakeLocalEnvFactory(1);
  TrainResult a, b;
  ASSERT_TRUE(Train(Tiny(2), remote.get(), nullptr, nullptr, &a).ok());
  ASSERT_TRUE(Train(Tiny(2), local.get(), nullptr, nullptr, &b).ok());
  ASSERT_EQ(a.history.episodes().size(), b.history.episodes().size());
  for (size_t i = 0; i < a.history.episodes().size(); ++i) {
    EXPECT_EQ(a.history.episodes()[i].episode_return, b.history.episodes()[i].episode_return);
  }
}

TEST_F(TrainerE2eTest, RecoversWhenTheServerIsKilledAndRestarted) {
  const std::string address = server_->grpc_address();
  RemoteEnvConfig config;
  config.servers = {address};
  auto remote = MakeRemoteEnvFactory(config);
  TrainOptions o = Tiny(40);
  o.output_dir = (dir_ / "run").string();
  o.checkpoint_every = 1;
  TrainerMetrics metrics(kPresetFast);
  TrainResult result;
  Status status;
  std::thread trainer([&] { status = Train(o, remote.get(), &metrics, nullptr, &result); });
  // Kill the server once training is under way, then bring up a new one on the same port.
  ASSERT_TRUE(WaitFor([&] { return fs::exists(dir_ / "run" / "checkpoint.bin"); },
                      std::chrono::seconds(30)));
  server_->Signal(SIGKILL);
  server_->Wait(std::chrono::seconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::unique_ptr<ServerProcess> restarted;
  ASSERT_TRUE(ServerProcess::Start(std::vector<std::string>{"--listen", address}, &restarted).ok());
  trainer.join();
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_GE(result.env_failures, 1);
  EXPECT_EQ(result.updates, 40);
  EXPECT_EQ(result.env_steps, 40 * 256);
  double failures = 0;
  for (const auto& f : metrics.registry().Collect()) {
    if (f.name == "lander_trainer_env_failures_total") failures = f.metric[0].counter.value;
  }
  EXPECT_EQ(failures, static_cast<double>(result.env_failures));
}

TEST_F(TrainerE2eTest, CliTrainsEvaluatesAndResumes) {
  const fs::path run = dir_ / "run";
  const std::vector<std::string> common = {"--server",         server_->grpc_address(),
                                           "--envs",           "4",
                                           "--rollout-steps",  "64",
                                           "--minibatches",    "2",
                                           "--epochs",         "2",
                                           "--hidden",         "32,32",
                                           "--output",         run.string(),
                                           "--metrics",        "127.0.0.1:0",
                                           "--progress-every", "0",
                                           "--log-every",      "5"};
  std::vector<std::string> train = {"train", "--steps", "1024"};
  train.insert(train.end(), common.begin(), common.end());
  {
    Child child(Cli(train), dir_ / "train.out");
    ASSERT_TRUE(child.started());
    ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "train.out.err");
  }
  const std::string out = ReadFile(dir_ / "train.out");
  EXPECT_NE(out.find("Epoch: 5, Reward: "), std::string::npos) << out;
  EXPECT_NE(out.find("[fast] episodes"), std::string::npos) << out;
  EXPECT_NE(out.find("Not solved: budget spent"), std::string::npos) << out;
  for (const char* f : {"checkpoint.bin", "episodes.csv", "updates.csv", "training.png"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }
  EXPECT_NE(ReadFile(run / "summary.txt").find("env_steps=1024"), std::string::npos);

  {
    Child child(Cli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                     (run / "checkpoint.bin").string(), "--episodes", "3"}),
                dir_ / "eval.out");
    ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "eval.out.err");
  }
  const std::string eval = ReadFile(dir_ / "eval.out");
  for (int i = 1; i <= 3; ++i) {
    EXPECT_NE(eval.find("Test Episode " + std::to_string(i) + ", Total Reward: "),
              std::string::npos)
        << eval;
  }
  EXPECT_NE(eval.find("Mean reward over 3 stochastic episodes"), std::string::npos) << eval;

  std::vector<std::string> resume = {"train", "--steps", "2048", "--resume",
                                     (run / "checkpoint.bin").string()};
  resume.insert(resume.end(), common.begin(), common.end());
  {
    Child child(Cli(resume), dir_ / "resume.out");
    ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "resume.out.err");
  }
  EXPECT_NE(ReadFile(run / "summary.txt").find("env_steps=2048 updates=8"), std::string::npos)
      << ReadFile(run / "summary.txt");
  EXPECT_NE(ReadFile(dir_ / "resume.out.err").find("resuming fast"), std::string::npos);

  // A contradicting flag is refused; so is a corrupt checkpoint, with the reason.
  std::vector<std::string> conflict = resume;
  conflict.push_back("--continuous");
  {
    Child child(Cli(conflict), dir_ / "conflict.out");
    EXPECT_EQ(child.Wait(), 2);
  }
  EXPECT_NE(ReadFile(dir_ / "conflict.out.err").find("contradicts the checkpoint"),
            std::string::npos);
  std::ofstream(dir_ / "corrupt.bin") << "LANDERCK\x01\0\0\0 broken";
  {
    Child child(Cli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                     (dir_ / "corrupt.bin").string()}),
                dir_ / "corrupt.out");
    EXPECT_EQ(child.Wait(), 1);
  }
  EXPECT_NE(ReadFile(dir_ / "corrupt.out.err").find("corrupt"), std::string::npos)
      << ReadFile(dir_ / "corrupt.out.err");
}

// The README's flow with every default: train against a fresh server until solved and through
// the selection phase, then evaluate the kept policy. Seed 1 solves at 127,840 env steps; the
// whole run takes about 15 s on 2 cores.
TEST_F(TrainerE2eTest, CliSolvesWithTheDefaultsAndKeepsAPolicyThatLands) {
  const fs::path run = dir_ / "run";
  {
    Child child(Cli({"train", "--server", server_->grpc_address(), "--output", run.string(),
                     "--metrics", "off", "--progress-every", "5"}),
                dir_ / "train.out");
    ASSERT_TRUE(child.started());
    ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "train.out.err");
  }
  const std::string out = ReadFile(dir_ / "train.out");
  EXPECT_NE(out.find("Solved at episode"), std::string::npos) << out;
  EXPECT_NE(out.find("Best validation: "), std::string::npos) << out;
  for (const char* f : {"best.bin", "checkpoint.bin", "episodes.csv", "updates.csv",
                        "validations.csv", "training.png"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }
  const std::string summary = ReadFile(run / "summary.txt");
  EXPECT_NE(summary.find("solved=1"), std::string::npos) << summary;

  {
    Child child(Cli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                     (run / "best.bin").string(), "--episodes", "20", "--deterministic"}),
                dir_ / "eval.out");
    ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "eval.out.err");
  }
  const std::string eval = ReadFile(dir_ / "eval.out");
  const std::string key = "Mean reward over 20 deterministic episodes: ";
  const size_t at = eval.find(key);
  ASSERT_NE(at, std::string::npos) << eval;
  const double mean = std::stod(eval.substr(at + key.size()));
  EXPECT_GE(mean, 200.0) << eval;
}

TEST_F(TrainerE2eTest, CtrlCSavesACheckpointAndExitsCleanly) {
  const fs::path run = dir_ / "run";
  Child child(Cli({"train", "--server", server_->grpc_address(), "--envs", "4", "--rollout-steps",
                   "64", "--minibatches", "2", "--steps", "0", "--checkpoint-every", "1",
                   "--output", run.string(), "--metrics", "off", "--no-plot"}),
              dir_ / "train.out");
  ASSERT_TRUE(
      WaitFor([&] { return fs::exists(run / "checkpoint.bin"); }, std::chrono::seconds(30)));
  child.Signal(SIGINT);
  EXPECT_EQ(child.Wait(), 0) << ReadFile(dir_ / "train.out.err");
  EXPECT_NE(ReadFile(dir_ / "train.out").find("Interrupted after"), std::string::npos)
      << ReadFile(dir_ / "train.out");
  Checkpoint c;
  ASSERT_TRUE(ReadCheckpoint((run / "checkpoint.bin").string(), &c).ok());
  EXPECT_GE(c.header["counters"]["updates"].get<int>(), 1);
  EXPECT_TRUE(fs::exists(run / "episodes.csv"));
}

}  // namespace
}  // namespace lander::trainer
