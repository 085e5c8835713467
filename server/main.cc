// Copyright 2026 The Lunar Lander Service Authors.
//
// lander-server: LunarLander-v3 envs behind gRPC (lander.v1.LanderService), with health
// checking, reflection and a Prometheus endpoint. Prints one ready line on stdout once it is
// serving; SIGTERM or SIGINT drains it and it exits 0: health turns NOT_SERVING, Make is
// refused (UNAVAILABLE), replies carry the draining notice, and for up to --grace-period
// seconds the server waits for its Session streams and journaled vectors to leave (clients
// that journal move them to another replica); then it stops, cancelling what is left. SIGHUP
// re-reads the --auth-tokens file. Security (TLS, tokens, the loopback-only default):
// docs/security.md.

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <prometheus/exposer.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "server/env_registry.h"
#include "server/exposer_stop.h"
#include "server/lander_service.h"
#include "server/memory_trimmer.h"
#include "server/process_metrics.h"
#include "server/request_runner.h"
#include "server/security_setup.h"
#include "server/server_config.h"
#include "server/server_metrics.h"
#include "server/sim/cli_checks.h"
#include "server/sim/worker_pool.h"

namespace {

using lander::server::ServerLimits;

struct Flags {
  std::string listen = "127.0.0.1:50051";
  std::string metrics = "127.0.0.1:9464";
  lander::server::SecurityFlags security;
  int workers = 0;
  int worker_nice = 0;
  ServerLimits limits;
  lander::server::Scheduling scheduling;
  double grace_period_seconds = 5.0;
  double trim_memory_seconds = 10.0;
  std::string log_level = "info";
};

constexpr std::chrono::seconds kLastCallsGrace{1};

// The drain's hand-over: returns once no Session stream or journaled vector is left (their
// clients have moved), or at `deadline`.
void WaitForClientsToMove(lander::server::LanderServiceImpl& service,
                          const lander::server::EnvRegistry& registry,
                          std::chrono::steady_clock::time_point deadline) {
  while (std::chrono::steady_clock::now() < deadline) {
    if (service.calls_active() == 0 && registry.journaled_vectors_live() == 0) {
      spdlog::info("drain: no session or journaled vector left");
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  spdlog::info("drain timeout: {} call(s) and {} journaled vector(s) still here",
               service.calls_active(), registry.journaled_vectors_live());
}

std::string HostOf(const std::string& address) {
  const auto colon = address.rfind(':');
  return colon == std::string::npos ? address : address.substr(0, colon);
}

// SIGTERM and SIGINT drain the server, SIGHUP re-reads the token file.
sigset_t ServerSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGHUP);
  return signals;
}

// Serves `metrics` and `process_metrics` on --metrics unless it is empty, setting `*address`
// to the address to scrape ("disabled" stays when it is empty). Returns the exit code if it
// cannot.
std::optional<int> StartMetrics(
    const Flags& flags, const lander::server::ServerMetrics& metrics,
    const std::shared_ptr<lander::server::ProcessMetrics>& process_metrics,
    std::unique_ptr<prometheus::Exposer>* exposer, std::string* address) {
  if (flags.metrics.empty()) return std::nullopt;
  try {
    *exposer = std::make_unique<prometheus::Exposer>(flags.metrics);
  } catch (const std::exception& e) {
    spdlog::critical("cannot serve metrics on {}: {}", flags.metrics, e.what());
    return 1;
  }
  if (!flags.security.metrics_auth.empty()) {
    const lander::Status s =
        lander::server::ProtectMetrics(flags.security.metrics_auth, exposer->get());
    if (!s.ok()) {
      spdlog::critical("{}", s.message());
      return 2;
    }
  }
  (*exposer)->RegisterCollectable(metrics.registry());
  (*exposer)->RegisterCollectable(process_metrics);
  const auto ports = (*exposer)->GetListeningPorts();
  *address =
      HostOf(flags.metrics) + ":" + (ports.empty() ? std::string("?") : std::to_string(ports[0]));
  return std::nullopt;
}

// Builds and starts the gRPC server (with health checking and reflection) for `service`,
// setting `*port` to the bound port (0 if none). Null if it could not start.
std::unique_ptr<grpc::Server> StartGrpcServer(
    const std::string& listen, const std::shared_ptr<grpc::ServerCredentials>& credentials,
    lander::server::LanderServiceImpl* service, int* port) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  // gRPC sets SO_REUSEPORT by default on Linux, so a second server on a taken TCP port would
  // start and share it, the kernel splitting the clients' connections between the two
  // processes; without it the bind fails and the server says so.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(listen, credentials, port);
  builder.RegisterService(service);
  return builder.BuildAndStart();
}

// The log line, then the one ready line on stdout that scripts wait for.
void AnnounceServing(const Flags& flags, const lander::server::ServerSecurity& security,
                     const std::string& grpc_address, int workers,
                     const std::string& metrics_address) {
  spdlog::info(
      "serving on {} ({}, {}) with {} worker(s); limits: {} envs total, {} per client, {} per "
      "vector, lease {} s; metrics on {}",
      grpc_address, flags.security.tls.cert.empty() ? "plaintext" : "TLS",
      security.auth ? std::to_string(security.auth->token_count()) + " token(s)" : "no tokens",
      workers, flags.limits.max_envs_total, flags.limits.max_envs_per_client,
      flags.limits.max_envs_per_vector, flags.limits.lease_timeout_seconds, metrics_address);
  std::printf("lander-server listening grpc=%s metrics=%s\n", grpc_address.c_str(),
              metrics_address.c_str());
  std::fflush(stdout);
}

// Reloads `auth` on each SIGHUP until SIGTERM or SIGINT arrives; returns that signal.
int WaitForShutdownSignal(lander::server::Authenticator* auth) {
  const sigset_t signals = ServerSignals();
  int signal_number = 0;
  while (sigwait(&signals, &signal_number) != 0 || signal_number == SIGHUP) {
    if (signal_number == SIGHUP) lander::server::ReloadOnHangup(auth);
    signal_number = 0;
  }
  return signal_number;
}

// The drain once Make is refused: waits up to `grace_period_seconds` for clients to move, then
// stops `server` and waits for the last calls and the reaper, which use the pool.
void StopServing(double grace_period_seconds, lander::server::LanderServiceImpl* service,
                 lander::server::EnvRegistry* registry, grpc::Server* server) {
  const auto grace = std::chrono::duration_cast<std::chrono::system_clock::duration>(
      std::chrono::duration<double>(grace_period_seconds));
  const auto deadline = std::chrono::system_clock::now() + grace;
  WaitForClientsToMove(*service, *registry, std::chrono::steady_clock::now() + grace);
  // Calls that arrived since (short ones: no session is left) get what is left of the grace
  // period, at most kLastCallsGrace; gRPC would otherwise also wait that long for idle client
  // connections to go.
  server->Shutdown(std::min(deadline, std::chrono::system_clock::now() + kLastCallsGrace));
  server->Wait();
  service->WaitForCallsToEnd();  // OnDone of the last reactors may still be running
  registry->StopReaper();        // it disposes of vectors through the pool, which goes next
}

int Serve(const Flags& flags) {
  lander::server::ServerMetrics metrics(flags.limits.max_envs_total);
  lander::server::ServerSecurity security;
  if (const lander::Status s = lander::server::SetUpSecurity(flags.listen, flags.security,
                                                             metrics.registry().get(), &security);
      !s.ok()) {
    spdlog::critical("{}", s.message());
    return 2;
  }
  const auto process_metrics = std::make_shared<lander::server::ProcessMetrics>();
  std::unique_ptr<prometheus::Exposer> exposer;
  std::string metrics_address = "disabled";
  if (const auto exit_code =
          StartMetrics(flags, metrics, process_metrics, &exposer, &metrics_address)) {
    return *exit_code;
  }

  // Declaration order is teardown order reversed: the server goes first, then the pool (its
  // tasks call into the registry), then the registry.
  lander::server::EnvRegistry registry(flags.limits, &metrics);
  lander::WorkerPool pool(flags.workers, flags.worker_nice);
  lander::server::RequestRunner runner(flags.limits, &registry, &pool, &metrics, flags.scheduling);
  lander::server::LanderServiceImpl service(&runner, &metrics, security.auth.get());

  int port = 0;
  std::unique_ptr<grpc::Server> server =
      StartGrpcServer(flags.listen, security.credentials, &service, &port);
  if (server == nullptr || port == 0) {
    spdlog::critical("cannot listen for gRPC on {} (address in use or malformed?)", flags.listen);
    return 1;
  }
  grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService();
  health->SetServingStatus(true);
  health->SetServingStatus("lander.v1.LanderService", true);
  registry.StartReaper();
  const lander::server::MemoryTrimmer trimmer(
      std::chrono::duration<double>(flags.trim_memory_seconds));
  AnnounceServing(flags, security, lander::server::DialAddress(security.listen, port),
                  pool.num_threads(), metrics_address);

  const int signal_number = WaitForShutdownSignal(security.auth.get());
  spdlog::info("received {}, draining for up to {} s", strsignal(signal_number),
               flags.grace_period_seconds);
  health->Shutdown();  // every service reports NOT_SERVING from now on
  runner.StartDraining();
  metrics.SetDraining();
  StopServing(flags.grace_period_seconds, &service, &registry, server.get());
  spdlog::info("drained; {} env(s) still allocated are freed now, exiting", registry.envs_live());
  // Freed and joined like everything else (LeakSanitizer checks this exit), without waiting
  // out civetweb's 2 s accept quantum.
  lander::server::StopExposer(std::move(exposer), flags.metrics);
  return 0;
}

// --listen, the security flags and --metrics: where the server is reached, and by whom.
void AddEndpointFlags(CLI::App* app, Flags* flags) {
  app->add_option("--listen", flags->listen,
                  "gRPC listen address host:port (port 0: any free port) or unix:///path; "
                  "anything but loopback needs TLS and tokens, or --insecure")
      ->check(lander::cli::ListenAddress())
      ->capture_default_str();
  lander::server::AddSecurityFlags(app, &flags->security);
  app->add_option("--metrics", flags->metrics,
                  "Prometheus endpoint host:port, serving /metrics (empty string: disabled)")
      ->check(lander::cli::ListenAddress(/*allow_empty=*/true))
      ->capture_default_str();
}

// The worker threads, the env limits and how batches are scheduled.
void AddCapacityFlags(CLI::App* app, Flags* flags) {
  app->add_option("--workers", flags->workers, "Physics worker threads (0: one per core)")
      ->check(lander::cli::Between(0, 1024))
      ->capture_default_str();
  app->add_option("--worker-nice", flags->worker_nice,
                  "Lower the physics threads' priority by this nice increment, so the threads "
                  "that receive requests preempt them (0: same priority)")
      ->check(lander::cli::Between(0, 19))
      ->capture_default_str();
  app->add_option("--max-envs", flags->limits.max_envs_total, "Most envs on the server in total")
      ->check(lander::cli::Between(1, 1000000))
      ->capture_default_str();
  app->add_option("--max-envs-per-client", flags->limits.max_envs_per_client,
                  "Most envs one client id may hold (0: no per-client quota)")
      ->check(lander::cli::Between(0, 1000000))
      ->capture_default_str();
  app->add_option("--max-batch", flags->limits.max_envs_per_vector,
                  "Most envs in one vector (num_envs of one Make)")
      ->check(lander::cli::Between(1, 1000000))
      ->capture_default_str();
  app->add_option("--max-envs-per-task", flags->scheduling.max_envs_per_task,
                  "Batches are split into worker tasks of at most this many envs, which other "
                  "clients' tasks interleave with (0: one task per worker)")
      ->check(lander::cli::Between(0, 1000000))
      ->capture_default_str();
  app->add_option("--inline-max-envs", flags->scheduling.inline_max_envs,
                  "Reset/Step of at most this many envs run on the gRPC thread that received "
                  "them instead of a worker (0: never)")
      ->check(lander::cli::Between(0, 1000000))
      ->capture_default_str();
  app->add_option("--lease-timeout", flags->limits.lease_timeout_seconds,
                  "Seconds of idleness after which a vector made by unary Make is reclaimed "
                  "(0: never)")
      ->check(lander::cli::Between(0.0, 31536000.0))
      ->capture_default_str();
}

// Memory trimming, the drain's grace period and logging.
void AddLifecycleFlags(CLI::App* app, Flags* flags) {
  app->add_option("--trim-memory-seconds", flags->trim_memory_seconds,
                  "Every this many seconds, hand the heap freed envs left behind back to the "
                  "OS (malloc_trim), so RSS follows the live envs (0: never)")
      ->check(lander::cli::Between(0.0, 86400.0))
      ->capture_default_str();
  app->add_option(
         "--grace-period", flags->grace_period_seconds,
         "Drain timeout: after SIGTERM/SIGINT, seconds the server waits for Session streams "
         "and journaled vectors to move elsewhere and for in-flight calls to finish")
      ->check(lander::cli::Between(0.0, 3600.0))
      ->capture_default_str();
  app->add_option("--log-level", flags->log_level, "Log level on stderr")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
}

}  // namespace

int main(int argc, char** argv) {
  // Block the shutdown signals before any thread exists, so every thread inherits the mask
  // and only sigwait in Serve sees them.
  const sigset_t signals = ServerSignals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Flags flags;
  CLI::App app{"lander-server: Gymnasium's LunarLander-v3 as a gRPC service (lander.v1)"};
  app.set_version_flag("--version", std::string(lander::server::kServerVersion));
  AddEndpointFlags(&app, &flags);
  AddCapacityFlags(&app, &flags);
  AddLifecycleFlags(&app, &flags);
  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  // spdlog's default logger writes to stdout, which carries only the ready line.
  auto logger = spdlog::stderr_color_mt("lander-server");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(flags.log_level));
  return Serve(flags);
}
