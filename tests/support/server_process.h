// Copyright 2026 The Lunar Lander Service Authors.
//
// ServerProcess runs a real `lander-server` as a child process for tests: it starts it on
// ephemeral loopback ports (--listen 127.0.0.1:0 --metrics 127.0.0.1:0 unless the caller
// passes its own), reads the one ready line the server prints on stdout
// ("lander-server listening grpc=<host:port> metrics=<host:port>"), and exposes the real
// addresses. The destructor sends SIGTERM, waits, and SIGKILLs a server that does not exit.
//
// The child gets PR_SET_PDEATHSIG = SIGKILL, so a test binary that dies does not leave
// servers behind; this is tied to the *thread* that called Start, so call Start from a
// thread that outlives the server (the test body or a fixture, not a short-lived helper).
// The child inherits stderr (its logs land in the test's output) unless stderr_path is set.
//
// Thread-safety: one ServerProcess is used by one thread at a time.

#ifndef LANDER_TESTS_SUPPORT_SERVER_PROCESS_H_
#define LANDER_TESTS_SUPPORT_SERVER_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/sim/status.h"

namespace lander::testing {

struct ServerProcessOptions {
  // Extra flags, e.g. {"--max-envs", "64", "--lease-timeout", "0.5"}. --listen and --metrics
  // default to 127.0.0.1:0 unless they appear here.
  std::vector<std::string> args;
  // Empty: $LANDER_SERVER_BINARY if set, else the lander-server of this build tree.
  std::string binary;
  // How long to wait for the ready line.
  std::chrono::milliseconds startup_timeout{15000};
  // Empty: inherit the test's stderr. Otherwise the server's stderr goes to this file
  // (truncated), e.g. to assert on log lines.
  std::string stderr_path;
};

class ServerProcess {
 public:
  // Spawns the server and waits for its ready line. UNAVAILABLE if it exits or stays silent
  // past the timeout (the message says which, with the exit status).
  static Status Start(const ServerProcessOptions& options, std::unique_ptr<ServerProcess>* out);
  // Start with default options and these extra flags.
  static Status Start(std::vector<std::string> args, std::unique_ptr<ServerProcess>* out);

  ~ServerProcess();  // Stop(10 s), then SIGKILL if still running.
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // "127.0.0.1:PORT" as the ready line printed them.
  const std::string& grpc_address() const { return grpc_address_; }
  const std::string& metrics_address() const { return metrics_address_; }
  pid_t pid() const { return pid_; }

  // Sends `signal` to the server (no-op once it has been reaped).
  void Signal(int signal);
  // SIGSTOP, returning once every thread of the server has stopped: kill() alone returns
  // before a thread busy on another core has, and a request sent in between may still be
  // answered. SIGCONT or SIGKILL ends it.
  void Freeze();
  // Waits for the server to exit and reaps it. Returns its exit code (0..255), or -N if it
  // was killed by signal N; nullopt if it is still running after `timeout`.
  std::optional<int> Wait(std::chrono::milliseconds timeout);
  // SIGTERM then Wait(timeout).
  std::optional<int> Stop(std::chrono::milliseconds timeout = std::chrono::seconds(10));
  // True until the server has been reaped by Wait/Stop (a zombie counts as running).
  bool running() const { return !exit_status_.has_value(); }

 private:
  ServerProcess() = default;
  // Reads the server's first stdout line within `timeout` and takes the addresses from it;
  // UNAVAILABLE saying why (exit, signal, another line, silence) if it is not the ready line.
  Status AwaitReadyLine(const std::string& binary, std::chrono::milliseconds timeout);

  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::optional<int> exit_status_;
  std::string grpc_address_;
  std::string metrics_address_;
};

// The lander-server binary Start uses by default.
std::string DefaultServerBinary();

}  // namespace lander::testing

#endif  // LANDER_TESTS_SUPPORT_SERVER_PROCESS_H_
