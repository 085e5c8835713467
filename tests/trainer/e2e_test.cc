// Copyright 2026 The Lunar Lander Service Authors.
//
// The trainer against real lander-server processes on loopback: remote training equals
// in-process training, lander-train's train / eval / resume / Ctrl-C as a user runs them, and
// recovery when the server is killed and restarted mid-run.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "tests/support/metrics_scrape.h"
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
  // Exit code, or -signal; 127 if it never started (as a shell reports a command it cannot
  // run), rather than waiting for whichever child ends next.
  int Wait() {
    if (pid_ <= 0) return 127;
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

  // Runs lander-train with `args` to its end and returns its exit code; its stdout goes to
  // dir_/name and its stderr to dir_/name.err.
  int RunCli(const std::vector<std::string>& args, const std::string& name) {
    Child child(Cli(args), dir_ / name);
    return child.Wait();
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

// Trains Tiny(40) on one server, which is SIGKILLed once training is under way and brought
// back on the same port after 300 ms.
void TrainThroughARestart(ServerProcess* server, const fs::path& dir, bool resume, TrainOptions o,
                          TrainerMetrics* metrics, TrainResult* result) {
  const std::string address = server->grpc_address();
  RemoteEnvConfig config;
  config.servers = {address};
  config.resume = resume;
  auto remote = MakeRemoteEnvFactory(config);
  o.output_dir = (dir / "run").string();
  o.checkpoint_every = 1;
  Status status;
  std::thread trainer([&] { status = Train(o, remote.get(), metrics, nullptr, result); });
  ASSERT_TRUE(WaitFor([&] { return fs::exists(dir / "run" / "checkpoint.bin"); },
                      std::chrono::seconds(30)));
  server->Signal(SIGKILL);
  server->Wait(std::chrono::seconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::unique_ptr<ServerProcess> restarted;
  Status started = ServerProcess::Start(std::vector<std::string>{"--listen", address}, &restarted);
  trainer.join();
  ASSERT_TRUE(started.ok()) << started.ToString();
  ASSERT_TRUE(status.ok()) << status.ToString();
}

double CounterValue(TrainerMetrics& metrics, const std::string& name) {
  for (const auto& f : metrics.registry().Collect()) {
    if (f.name == name) return f.metric[0].counter.value;
  }
  return -1;
}

TEST_F(TrainerE2eTest, WithoutResumeRecoversByReMakingTheEnvsWhenTheServerIsRestarted) {
  TrainerMetrics metrics(kPresetFast);
  TrainResult result;
  TrainThroughARestart(server_.get(), dir_, /*resume=*/false, Tiny(40), &metrics, &result);
  EXPECT_GE(result.env_failures, 1);
  EXPECT_EQ(result.recovery.rebuilds, 0);
  EXPECT_EQ(result.updates, 40);
  EXPECT_EQ(result.env_steps, 40 * 256);
  EXPECT_EQ(CounterValue(metrics, "lander_trainer_env_failures_total"),
            static_cast<double>(result.env_failures));
}

TEST_F(TrainerE2eTest, WithResumeARestartedServerIsInvisibleToTraining) {
  auto local = MakeLocalEnvFactory(1);
  TrainResult undisturbed;
  ASSERT_TRUE(Train(Tiny(40), local.get(), nullptr, nullptr, &undisturbed).ok());
  TrainerMetrics metrics(kPresetFast);
  TrainResult result;
  TrainThroughARestart(server_.get(), dir_, /*resume=*/true, Tiny(40), &metrics, &result);
  EXPECT_EQ(result.env_failures, 0);
  EXPECT_GE(result.recovery.rebuilds, 1);
  EXPECT_EQ(result.recovery.failures, 0);
  EXPECT_EQ(CounterValue(metrics, "lander_trainer_env_rebuilds_total"),
            static_cast<double>(result.recovery.rebuilds));
  EXPECT_EQ(CounterValue(metrics, "lander_trainer_env_replayed_steps_total"),
            static_cast<double>(result.recovery.replayed_steps));
  ASSERT_EQ(result.history.episodes().size(), undisturbed.history.episodes().size());
  for (size_t i = 0; i < result.history.episodes().size(); ++i) {
    EXPECT_EQ(result.history.episodes()[i].episode_return,
              undisturbed.history.episodes()[i].episode_return)
        << "episode " << i;
  }
  ASSERT_EQ(result.history.updates().size(), 40u);
  EXPECT_EQ(result.history.updates().back().stats.policy_loss,
            undisturbed.history.updates().back().stats.policy_loss);
}

// Bad flags exit 2 whether the parser refuses them (a value out of range, an unknown flag) or
// the trainer does after parsing, as docs/trainer.md's exit codes say; --help exits 0.
TEST_F(TrainerE2eTest, FlagsTheParserRefusesExit2) {
  const std::vector<std::vector<std::string>> refused = {{"train", "--select-until-score", "150"},
                                                         {"train", "--no-such-flag"},
                                                         {"eval"},
                                                         {"train", "--envs", "0"}};
  for (const auto& args : refused) EXPECT_EQ(RunCli(args, "refused.out"), 2) << args.back();
  EXPECT_EQ(RunCli({"train", "--help"}, "help.out"), 0);
  EXPECT_NE(ReadFile(dir_ / "help.out").find("--select-until-score"), std::string::npos);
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
  ASSERT_EQ(RunCli(train, "train.out"), 0) << ReadFile(dir_ / "train.out.err");
  const std::string out = ReadFile(dir_ / "train.out");
  EXPECT_NE(out.find("Epoch: 5, Reward: "), std::string::npos) << out;
  EXPECT_NE(out.find("[fast] episodes"), std::string::npos) << out;
  EXPECT_NE(out.find("Not solved: budget spent"), std::string::npos) << out;
  for (const char* f : {"checkpoint.bin", "episodes.csv", "updates.csv", "training.png"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }
  EXPECT_NE(ReadFile(run / "summary.txt").find("env_steps=1024"), std::string::npos);

  ASSERT_EQ(RunCli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                    (run / "checkpoint.bin").string(), "--episodes", "3"},
                   "eval.out"),
            0)
      << ReadFile(dir_ / "eval.out.err");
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
  ASSERT_EQ(RunCli(resume, "resume.out"), 0) << ReadFile(dir_ / "resume.out.err");
  EXPECT_NE(ReadFile(run / "summary.txt").find("env_steps=2048 updates=8"), std::string::npos)
      << ReadFile(run / "summary.txt");
  EXPECT_NE(ReadFile(dir_ / "resume.out.err").find("resuming fast"), std::string::npos);

  // A contradicting flag is refused; so is a corrupt checkpoint, with the reason.
  std::vector<std::string> conflict = resume;
  conflict.push_back("--continuous");
  EXPECT_EQ(RunCli(conflict, "conflict.out"), 2);
  EXPECT_NE(ReadFile(dir_ / "conflict.out.err").find("contradicts the checkpoint"),
            std::string::npos);
  std::ofstream(dir_ / "corrupt.bin") << "LANDERCK\x01\0\0\0 broken";
  EXPECT_EQ(RunCli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                    (dir_ / "corrupt.bin").string()},
                   "corrupt.out"),
            1);
  EXPECT_NE(ReadFile(dir_ / "corrupt.out.err").find("corrupt"), std::string::npos)
      << ReadFile(dir_ / "corrupt.out.err");
}

// --reply-timeout reaches the envs: when the server stops answering mid-run without closing
// its connection (SIGSTOP: a frozen host), eval fails within seconds, saying why, instead of
// waiting for the default 60 s (or for ever with 0).
TEST_F(TrainerE2eTest, EvalLeavesAFrozenServerAfterTheReplyTimeout) {
  TrainOptions o = Tiny(1);
  o.output_dir = (dir_ / "run").string();
  auto local = MakeLocalEnvFactory(1);
  TrainResult trained;
  ASSERT_TRUE(Train(o, local.get(), nullptr, nullptr, &trained).ok());
  Child child(Cli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                   (dir_ / "run" / "checkpoint.bin").string(), "--episodes", "100000",
                   "--no-resume", "--reply-timeout", "0.5"}),
              dir_ / "eval.out");
  ASSERT_TRUE(WaitFor(
      [&] { return ReadFile(dir_ / "eval.out").find("Test Episode 1,") != std::string::npos; },
      std::chrono::seconds(60)));
  server_->Freeze();
  const auto stopped = std::chrono::steady_clock::now();
  EXPECT_EQ(child.Wait(), 1);
  EXPECT_LT(std::chrono::steady_clock::now() - stopped, std::chrono::seconds(10));
  EXPECT_NE(ReadFile(dir_ / "eval.out.err").find("no reply from"), std::string::npos)
      << ReadFile(dir_ / "eval.out.err");
  server_->Signal(SIGKILL);  // a stopped process would sit out SIGTERM's grace period
}

// The main job's ending (scripts/run.sh runs scripts/policy-test.sh), on a tiny checkpoint: the
// article's 10 sampled test episodes, a summary per mode naming the mode and the episodes
// >= 200 (and the temperature sampled at, as the shipped defaults set one), and a last line
// whose verdict follows from the sampled summary.
TEST_F(TrainerE2eTest, MainJobEndsWithTheArticleTestAndASummaryPerMode) {
  TrainOptions o = Tiny(4);
  o.fast.eval_temperature = 0.5;
  o.output_dir = (dir_ / "run").string();
  std::unique_ptr<EnvFactory> local = MakeLocalEnvFactory(1);
  TrainResult r;
  ASSERT_TRUE(Train(o, local.get(), nullptr, nullptr, &r).ok());
  {
    Child child(
        {"/bin/bash", LANDER_SOURCE_DIR "/scripts/policy-test.sh", "--build", LANDER_BUILD_DIR,
         "--server", server_->grpc_address(), "--checkpoint", r.checkpoint_path, "--episodes", "4",
         "--record", (dir_ / "landing.gif").string(), "--not-solved"},
        dir_ / "test.out");
    ASSERT_TRUE(child.started());
    ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "test.out.err");
  }
  std::vector<std::string> lines;
  {
    std::istringstream in(ReadFile(dir_ / "test.out"));
    for (std::string line; std::getline(in, line);) lines.push_back(line);
  }
  const std::string all = ReadFile(dir_ / "test.out");
  for (int i = 1; i <= 10; ++i) {
    EXPECT_NE(all.find("Test Episode " + std::to_string(i) + ", Total Reward: "), std::string::npos)
        << all;
  }
  EXPECT_TRUE(fs::exists(dir_ / "landing.gif"));
  ASSERT_GE(lines.size(), 3u) << all;
  const std::string& deterministic = lines[lines.size() - 3];
  const std::string& sampled = lines[lines.size() - 2];
  EXPECT_EQ(deterministic.rfind("Mean reward over 4 deterministic episodes: ", 0), 0u) << all;
  EXPECT_EQ(sampled.rfind("Mean reward over 4 stochastic episodes (temperature 0.5): ", 0), 0u)
      << all;
  double mean = 0;
  int landed = -1;
  ASSERT_EQ(std::sscanf(sampled.c_str(),
                        "Mean reward over 4 stochastic episodes (temperature 0.5): %lf", &mean),
            1);
  const size_t of = sampled.rfind(" of 4 >= 200)");
  ASSERT_NE(of, std::string::npos) << sampled;
  EXPECT_NE(deterministic.find(" of 4 >= 200)"), std::string::npos) << deterministic;
  landed = std::stoi(sampled.substr(sampled.rfind(' ', of - 1) + 1));
  const bool met = mean >= 240 && 100 * landed >= 95 * 4;
  const std::string& verdict = lines.back();
  if (met) {
    EXPECT_EQ(verdict.rfind("Quality bar met: over 4 sampled episodes", 0), 0u) << verdict;
  } else {
    EXPECT_EQ(verdict.rfind("QUALITY BAR NOT MET: training did not meet the solve rule", 0), 0u)
        << verdict;
  }
  EXPECT_NE(verdict.find(std::to_string(landed) + " of 4 >= 200"), std::string::npos) << verdict;
}

// The README's flow with every default: train against a fresh server until solved and through
// the selection phase, then evaluate the kept policy. Seed 1 solves at 122,592 env steps; the
// whole run (417,792 env steps) takes about 40 s on 2 cores.
TEST_F(TrainerE2eTest, CliSolvesWithTheDefaultsAndKeepsAPolicyThatLands) {
  const fs::path run = dir_ / "run";
  ASSERT_EQ(RunCli({"train", "--server", server_->grpc_address(), "--output", run.string(),
                    "--metrics", "off", "--progress-every", "5"},
                   "train.out"),
            0)
      << ReadFile(dir_ / "train.out.err");
  const std::string out = ReadFile(dir_ / "train.out");
  EXPECT_NE(out.find("Solved at episode"), std::string::npos) << out;
  EXPECT_NE(out.find("Best validation: "), std::string::npos) << out;
  for (const char* f : {"best.bin", "checkpoint.bin", "episodes.csv", "updates.csv",
                        "validations.csv", "training.png"}) {
    EXPECT_TRUE(fs::exists(run / f)) << f;
  }
  const std::string summary = ReadFile(run / "summary.txt");
  EXPECT_NE(summary.find("solved=1"), std::string::npos) << summary;

  ASSERT_EQ(RunCli({"eval", "--server", server_->grpc_address(), "--checkpoint",
                    (run / "best.bin").string(), "--episodes", "20", "--deterministic"},
                   "eval.out"),
            0)
      << ReadFile(dir_ / "eval.out.err");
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

// A free loopback port: bound to port 0 and released (a race other processes could win, rare
// on a test machine; the gateway then fails to start and the test says so).
int FreeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  return port;
}

// summary.txt's key=value pairs.
std::map<std::string, std::string> ReadSummary(const fs::path& p) {
  std::map<std::string, std::string> out;
  std::istringstream in(ReadFile(p));
  for (std::string kv; in >> kv;) {
    const size_t eq = kv.find('=');
    if (eq != std::string::npos) out[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return out;
}

// Debian's prometheus-pushgateway on a loopback port of its own (LANDER_PUSHGATEWAY_BINARY
// overrides the binary; scripts/install-deps.sh installs the package).
class PushgatewayE2eTest : public TrainerE2eTest {
 protected:
  void SetUp() override {
    TrainerE2eTest::SetUp();
    const char* binary = std::getenv("LANDER_PUSHGATEWAY_BINARY");
    const std::string path = binary != nullptr ? binary : "/usr/bin/prometheus-pushgateway";
    ASSERT_TRUE(fs::exists(path)) << path
                                  << " is missing: apt-get install prometheus-pushgateway "
                                     "(scripts/install-deps.sh installs it)";
    address_ = "127.0.0.1:" + std::to_string(FreeLoopbackPort());
    gateway_ = std::make_unique<Child>(
        std::vector<std::string>{path, "--web.listen-address=" + address_,
                                 // In memory only: Debian's default is a file shared by all.
                                 "--persistence.file="},
        dir_ / "gateway.out");
    std::string body;
    ASSERT_TRUE(WaitFor([&] { return lander::testing::HttpGet(address_, "/-/ready", &body).ok(); },
                        std::chrono::seconds(20)))
        << ReadFile(dir_ / "gateway.out.err");
  }

  // A sample of the group job="lander-train",instance=<instance> on the gateway, or nullopt.
  std::optional<double> Pushed(const std::string& name, const std::string& instance) {
    std::string body;
    if (!lander::testing::HttpGet(address_, "/metrics", &body).ok()) return std::nullopt;
    return lander::testing::FindSample(
        body, name + "{instance=\"" + instance + "\",job=\"lander-train\"}");
  }

  std::vector<std::string> TinyLocalRun(const fs::path& run) {
    return Cli({"train", "--local", "--envs", "4", "--rollout-steps", "64", "--minibatches", "2",
                "--epochs", "2", "--hidden", "32,32", "--output", run.string(), "--metrics", "off",
                "--no-plot", "--progress-every", "1000"});
  }

  std::string address_;
  std::unique_ptr<Child> gateway_;
};

// Pushed while training, and the final values stay on the gateway after the trainer has exited
// (here through the Ctrl-C path, which writes the final files like the end of a budget).
TEST_F(PushgatewayE2eTest, FinalMetricsOutliveTheTrainer) {
  const fs::path run = dir_ / "run";
  std::vector<std::string> args = TinyLocalRun(run);
  for (const char* a : {"--steps", "0", "--push-every", "0.2", "--push-instance", "e2e"}) {
    args.push_back(a);
  }
  args.push_back("--pushgateway");
  args.push_back("http://" + address_);
  Child child(args, dir_ / "train.out");
  ASSERT_TRUE(WaitFor(
      [&] {
        const auto episodes = Pushed("lander_trainer_episodes_total", "e2e");
        return episodes && *episodes >= 2;
      },
      std::chrono::seconds(60)))
      << "no periodic push reached the gateway: " << ReadFile(dir_ / "train.out.err");
  child.Signal(SIGINT);
  ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "train.out.err");
  EXPECT_NE(ReadFile(dir_ / "train.out.err").find("final metrics pushed"), std::string::npos);

  const auto summary = ReadSummary(run / "summary.txt");
  ASSERT_TRUE(summary.count("env_steps") && summary.count("mean100"))
      << ReadFile(run / "summary.txt");
  EXPECT_EQ(Pushed("lander_trainer_env_steps_total", "e2e"), std::stod(summary.at("env_steps")));
  EXPECT_EQ(Pushed("lander_trainer_updates_total", "e2e"), std::stod(summary.at("updates")));
  EXPECT_EQ(Pushed("lander_trainer_episodes_total", "e2e"), std::stod(summary.at("episodes")));
  const auto mean100 = Pushed("lander_trainer_episode_return_mean100", "e2e");
  ASSERT_TRUE(mean100.has_value());
  // summary.txt prints 6 significant digits.
  EXPECT_NEAR(*mean100, std::stod(summary.at("mean100")),
              1e-5 * std::abs(std::stod(summary.at("mean100"))) + 1e-9);
  EXPECT_GE(Pushed("lander_trainer_checkpoints_total", "e2e").value_or(0), 1);
}

// With --push-every 0 the only push is the final one, at the end of the budget.
TEST_F(PushgatewayE2eTest, TheFinalPushCarriesTheEndOfTheBudget) {
  const fs::path run = dir_ / "run";
  std::vector<std::string> args = TinyLocalRun(run);
  for (const std::string& a :
       {std::string("--steps"), std::string("1024"), std::string("--push-every"), std::string("0"),
        std::string("--push-instance"), std::string("budget"), std::string("--pushgateway"),
        "http://" + address_}) {
    args.push_back(a);
  }
  Child child(args, dir_ / "train.out");
  ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "train.out.err");
  EXPECT_EQ(Pushed("lander_trainer_env_steps_total", "budget"), 1024);
  EXPECT_EQ(Pushed("lander_trainer_updates_total", "budget"), 4);
  const auto summary = ReadSummary(run / "summary.txt");
  EXPECT_EQ(Pushed("lander_trainer_episodes_total", "budget"), std::stod(summary.at("episodes")));
  EXPECT_NEAR(Pushed("lander_trainer_episode_return_mean100", "budget").value_or(1e9),
              std::stod(summary.at("mean100")),
              1e-5 * std::abs(std::stod(summary.at("mean100"))) + 1e-9);

  // A run of the same instance that never starts (options Train refuses) pushes nothing: its
  // zeros do not replace the values above.
  // Each value passes the flags' own checks; their product (10^10 env steps per update) is
  // what Train refuses.
  for (const char* flag : {"--envs", "--rollout-steps"}) {
    const auto it = std::find(args.begin(), args.end(), flag);
    ASSERT_NE(it, args.end());
    *std::next(it) = "100000";
  }
  Child refused(args, dir_ / "refused.out");
  ASSERT_EQ(refused.Wait(), 1) << ReadFile(dir_ / "refused.out.err");
  EXPECT_EQ(Pushed("lander_trainer_env_steps_total", "budget"), 1024);
}

TEST_F(PushgatewayE2eTest, AFailingPushIsAWarningAndTrainingGoesOn) {
  const fs::path run = dir_ / "run";
  std::vector<std::string> args = TinyLocalRun(run);
  const std::string closed = "http://127.0.0.1:" + std::to_string(FreeLoopbackPort());
  for (const std::string& a :
       {std::string("--steps"), std::string("2048"), std::string("--push-every"),
        std::string("0.05"), std::string("--pushgateway"), closed}) {
    args.push_back(a);
  }
  Child child(args, dir_ / "train.out");
  ASSERT_EQ(child.Wait(), 0) << ReadFile(dir_ / "train.out.err");
  const std::string err = ReadFile(dir_ / "train.out.err");
  EXPECT_NE(err.find("final push of the metrics to the Pushgateway failed (cannot connect"),
            std::string::npos)
      << err;
  EXPECT_EQ(ReadSummary(run / "summary.txt").at("env_steps"), "2048");
  EXPECT_TRUE(fs::exists(run / "checkpoint.bin"));
}

TEST_F(PushgatewayE2eTest, AMalformedUrlIsRefusedBeforeTraining) {
  const fs::path run = dir_ / "run";
  for (const std::string url :
       {"127.0.0.1:9091", "http://127.0.0.1:99999", "ftp://host:1", "http://host:9091/metrics"}) {
    std::vector<std::string> args = TinyLocalRun(run);
    args.push_back("--pushgateway");
    args.push_back(url);
    Child child(args, dir_ / "train.out");
    EXPECT_EQ(child.Wait(), 2) << url;
    const std::string err = ReadFile(dir_ / "train.out.err");
    EXPECT_NE(err.find("expected http://HOST[:PORT]"), std::string::npos) << url << ": " << err;
    EXPECT_FALSE(fs::exists(run / "checkpoint.bin")) << url;
  }
}

}  // namespace
}  // namespace lander::trainer
