// Copyright 2026 The Lunar Lander Service Authors.

#include "tests/support/server_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <regex>
#include <thread>

namespace lander::testing {
namespace {

using Clock = std::chrono::steady_clock;

// The exit code (0..255) or -N for a death by signal N that `wait_status` reports; nullopt
// for a stop or a continue.
std::optional<int> ExitStatusOf(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return -WTERMSIG(wait_status);
  return std::nullopt;
}

bool HasFlag(const std::vector<std::string>& args, const std::string& flag) {
  return std::any_of(args.begin(), args.end(), [&](const std::string& a) {
    return a == flag || a.rfind(flag + "=", 0) == 0;
  });
}

// Reads one '\n'-terminated line from `fd` before `deadline`. False on EOF or timeout.
bool ReadLine(int fd, Clock::time_point deadline, std::string* line) {
  line->clear();
  while (true) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    pollfd pfd{fd, POLLIN, 0};
    int rc = poll(&pfd, 1, static_cast<int>(left.count()));
    if (rc < 0 && errno == EINTR) continue;
    if (rc <= 0) return false;
    char c;
    ssize_t n = read(fd, &c, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    if (c == '\n') return true;
    line->push_back(c);
  }
}

// `binary` and `args`, with a free port for --listen and --metrics unless args set them.
std::vector<std::string> ServerArgv(const std::string& binary,
                                    const std::vector<std::string>& args) {
  std::vector<std::string> argv = {binary};
  if (!HasFlag(args, "--listen")) argv.insert(argv.end(), {"--listen", "127.0.0.1:0"});
  if (!HasFlag(args, "--metrics")) argv.insert(argv.end(), {"--metrics", "127.0.0.1:0"});
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

// Forks and execs `argv_strings` with its stdout on a pipe (*stdout_fd, the read end) and, if
// `stderr_path` is set, its stderr in that file. The child dies with the test process.
Status Spawn(std::vector<std::string> argv_strings, const std::string& stderr_path, pid_t* pid,
             int* stdout_fd) {
  std::vector<char*> argv;
  for (auto& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  int stderr_fd = -1;
  if (!stderr_path.empty()) {
    stderr_fd = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (stderr_fd < 0) {
      return Status::Internal("cannot open " + stderr_path + ": " + std::strerror(errno));
    }
  }
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) {
    if (stderr_fd >= 0) close(stderr_fd);
    return Status::Internal(std::string("pipe2 failed: ") + std::strerror(errno));
  }
  const pid_t parent = getpid();
  *pid = fork();
  if (*pid < 0) {
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    if (stderr_fd >= 0) close(stderr_fd);
    return Status::Internal(std::string("fork failed: ") + std::strerror(errno));
  }
  if (*pid == 0) {
    // Child: only async-signal-safe calls until exec.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    dup2(pipe_fds[1], STDOUT_FILENO);
    if (stderr_fd >= 0) dup2(stderr_fd, STDERR_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(pipe_fds[1]);
  if (stderr_fd >= 0) close(stderr_fd);
  *stdout_fd = pipe_fds[0];
  return Status::Ok();
}

}  // namespace

std::string DefaultServerBinary() {
  if (const char* env = std::getenv("LANDER_SERVER_BINARY"); env != nullptr && *env != '\0') {
    return env;
  }
  return LANDER_SERVER_BINARY_PATH;
}

Status ServerProcess::Start(std::vector<std::string> args, std::unique_ptr<ServerProcess>* out) {
  ServerProcessOptions options;
  options.args = std::move(args);
  return Start(options, out);
}

Status ServerProcess::Start(const ServerProcessOptions& options,
                            std::unique_ptr<ServerProcess>* out) {
  const std::string binary = options.binary.empty() ? DefaultServerBinary() : options.binary;
  pid_t pid = -1;
  int stdout_fd = -1;
  LANDER_RETURN_IF_ERROR(
      Spawn(ServerArgv(binary, options.args), options.stderr_path, &pid, &stdout_fd));
  std::unique_ptr<ServerProcess> process(new ServerProcess());  // the constructor is private
  process->pid_ = pid;
  process->stdout_fd_ = stdout_fd;
  LANDER_RETURN_IF_ERROR(process->AwaitReadyLine(binary, options.startup_timeout));
  *out = std::move(process);
  return Status::Ok();
}

Status ServerProcess::AwaitReadyLine(const std::string& binary, std::chrono::milliseconds timeout) {
  std::string line;
  const bool got_line = ReadLine(stdout_fd_, Clock::now() + timeout, &line);
  static const std::regex kReady(R"(^lander-server listening grpc=(\S+) metrics=(\S+)$)");
  std::smatch m;
  if (!got_line || !std::regex_match(line, m, kReady)) {
    std::string why;
    if (auto code = Wait(std::chrono::milliseconds(200)); code.has_value()) {
      why = *code >= 0 ? "exited with code " + std::to_string(*code)
                       : "killed by signal " + std::to_string(-*code);
    } else {
      why = got_line ? "printed an unexpected line: '" + line + "'"
                     : "printed no ready line within " + std::to_string(timeout.count()) + " ms";
    }
    return Status::Unavailable(binary + " did not start: it " + why);
  }
  grpc_address_ = m[1];
  metrics_address_ = m[2];
  return Status::Ok();
}

ServerProcess::~ServerProcess() {
  if (running()) {
    if (!Stop(std::chrono::seconds(10)).has_value()) {
      Signal(SIGKILL);
      Wait(std::chrono::seconds(10));
    }
  }
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

void ServerProcess::Signal(int signal) {
  if (running() && pid_ > 0) kill(pid_, signal);
}

void ServerProcess::Freeze() {
  if (!running() || pid_ <= 0) return;
  kill(pid_, SIGSTOP);
  // The stop is reported once the whole thread group has stopped. A server that exited
  // instead is reaped here, so its status is kept for Wait.
  int wait_status = 0;
  pid_t r;
  while ((r = waitpid(pid_, &wait_status, WUNTRACED)) < 0 && errno == EINTR) {
  }
  if (r == pid_) exit_status_ = ExitStatusOf(wait_status);
}

std::optional<int> ServerProcess::Wait(std::chrono::milliseconds timeout) {
  if (exit_status_.has_value()) return exit_status_;
  const auto deadline = Clock::now() + timeout;
  while (true) {
    int wait_status = 0;
    pid_t r = waitpid(pid_, &wait_status, WNOHANG);
    if (r == pid_) {
      exit_status_ = ExitStatusOf(wait_status);
      if (!exit_status_.has_value()) continue;
      return exit_status_;
    }
    if (r < 0 && errno != EINTR) {
      exit_status_ = -1000;  // not our child any more; nothing left to wait for
      return exit_status_;
    }
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

std::optional<int> ServerProcess::Stop(std::chrono::milliseconds timeout) {
  Signal(SIGTERM);
  return Wait(timeout);
}

}  // namespace lander::testing
