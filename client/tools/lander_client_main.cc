// Copyright 2026 The Lunar Lander Service Authors.
//
// lander-client: smoke tests, play and benchmarks against a lander-server.
//   lander-client [--server HOST:PORT] spec | health | play ... | bench ... | fairness ... | load
//   ...

#include <google/protobuf/util/json_util.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <iostream>
#include <optional>
#include <string>

#include "client/channel.h"
#include "client/lander_client.h"
#include "client/security_flags.h"
#include "client/tools/bench.h"
#include "client/tools/fairness.h"
#include "client/tools/load.h"
#include "client/tools/play.h"
#include "server/sim/cli_checks.h"

namespace {

// The flags every subcommand shares: how to reach the server.
struct GlobalFlags {
  lander::ChannelConfig channel;
  bool no_resume = false;
  lander::SecurityFiles security_files;
  int timeout_ms = 10000;
};

struct HealthFlags {
  std::string service;
  int timeout_ms = 2000;
};

int Fail(const std::string& what, const lander::Status& status) {
  std::cerr << "lander-client " << what << ": " << status.ToString() << "\n";
  return 1;
}

void AddGlobalFlags(CLI::App* app, GlobalFlags* flags) {
  app->add_option("--server", flags->channel.target,
                  "gRPC target: HOST:PORT, dns:///NAME:PORT (with --round-robin for replicas), "
                  "unix:///PATH")
      ->check(lander::cli::GrpcTarget())
      ->capture_default_str();
  app->add_option("--client-id", flags->channel.client_id,
                  "Sent as x-lander-client-id (quotas, vector ownership); default HOSTNAME-PID")
      ->check(lander::cli::MetadataValue());
  app->add_flag("--round-robin", flags->channel.round_robin,
                "Spread sessions over every address the target resolves to");
  app->add_flag("--no-resume", flags->no_resume,
                "Do not journal the session envs (play, bench, fairness): a server fault ends "
                "the command instead of a rebuild on the same or another replica");
  app->add_option("--keepalive-ms", flags->channel.keepalive_ms,
                  "HTTP/2 keepalive ping interval; 0 = off")
      ->check(lander::cli::Between(0, 86400000))
      ->capture_default_str();
  lander::AddSecurityFlags(app, &flags->security_files);
  app->add_option("--timeout-ms", flags->timeout_ms, "Deadline of each unary call")
      ->check(lander::cli::Between(1, 86400000))
      ->capture_default_str();
}

void AddHealthFlags(CLI::App* cmd, HealthFlags* flags) {
  cmd->add_option("--service", flags->service,
                  "Service to ask about; empty = the server as a whole");
  cmd->add_option("--timeout-ms", flags->timeout_ms, "Deadline of the check")
      ->check(lander::cli::Between(1, 86400000))
      ->capture_default_str();
}

void AddPlayFlags(CLI::App* cmd, lander::PlayOptions* play) {
  cmd->add_option("--policy", play->policy, "heuristic (Gymnasium's controller) or random")
      ->check(CLI::IsMember({"heuristic", "random"}))
      ->capture_default_str();
  cmd->add_option("--episodes", play->episodes, "Episodes to play")
      ->check(lander::cli::Between(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--continuous", play->continuous, "LunarLanderContinuous-v3");
  cmd->add_flag("--wind", play->wind, "enable_wind=True (default wind and turbulence)");
  cmd->add_option("--seed", play->seed,
                  "Episode k (from 0) is reset with seed S + k; default: fresh entropy")
      ->check(lander::cli::Unsigned());
  cmd->add_option("--record", play->record,
                  "Write an animated GIF of the first 3 episodes to this file (every "
                  "second frame, real time; the server draws them)")
      ->check(lander::cli::OutputFile());
}

void AddBenchFlags(CLI::App* cmd, lander::BenchOptions* bench) {
  cmd->add_option("--seconds", bench->seconds, "Measured time per column of a table cell")
      ->check(lander::cli::Between(0.001, 3600.0))
      ->capture_default_str();
  cmd->add_option("--rounds", bench->rounds,
                  "Columns of a cell are measured in turns, this many slices each")
      ->check(lander::cli::Between(1, 1000))
      ->capture_default_str();
  cmd->add_option("--warmup-seconds", bench->warmup_seconds, "Unmeasured time per cell")
      ->check(lander::cli::Between(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--workers", bench->workers,
                  "In-process physics threads; match the server's --workers (0 = cores)")
      ->check(lander::cli::Between(0, 1024))
      ->capture_default_str();
  cmd->add_option("--batches", bench->batches, "Envs per vector, one row each")
      ->delimiter(',')
      ->check(lander::cli::Between(1, 100000))
      ->capture_default_str();
  cmd->add_option("--sessions", bench->sessions, "Concurrent sessions, one row group each")
      ->delimiter(',')
      ->check(lander::cli::Between(1, 10000))
      ->capture_default_str();
  cmd->add_option("--pipeline", bench->pipeline,
                  "Steps in flight per session for the pipelined column (<= 1: no column)")
      ->check(lander::cli::Between(0, 1024))
      ->capture_default_str();
  cmd->add_flag("--continuous", bench->continuous, "Step continuous envs");
  cmd->add_flag("--journal-overhead", bench->journal_overhead,
                "Only compare env steps/s with the resume journal on and off, per batch "
                "of --batches, beside the session RPC floor");
  cmd->add_option("--json", bench->json_path, "Also write the figures to this file")
      ->check(lander::cli::OutputFile());
}

void AddFairnessFlags(CLI::App* cmd, lander::FairnessOptions* fairness) {
  cmd->add_option("--seconds", fairness->seconds, "Measured time of each figure")
      ->check(lander::cli::Between(0.001, 86400.0))
      ->capture_default_str();
  cmd->add_option("--rounds", fairness->rounds, "Alone and beside take turns this often")
      ->check(lander::cli::Between(1, 100000))
      ->capture_default_str();
  cmd->add_option("--warmup-seconds", fairness->warmup_seconds,
                  "Unmeasured time after the neighbour starts, each turn")
      ->check(lander::cli::Between(0.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--victim-envs", fairness->victim_envs, "Envs the victim steps")
      ->check(lander::cli::Between(1, 100000))
      ->capture_default_str();
  cmd->add_option("--neighbour-sessions", fairness->neighbour_sessions,
                  "Sessions the neighbour steps on, each on its own connection")
      ->check(lander::cli::Between(1, 1024))
      ->capture_default_str();
  cmd->add_option("--neighbour-envs", fairness->neighbour_envs, "Envs per neighbour vector")
      ->check(lander::cli::Between(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--continuous", fairness->continuous, "Step continuous envs");
  cmd->add_option("--json", fairness->json_path, "Also write the figures to this file")
      ->check(lander::cli::OutputFile());
}

void AddLoadFlags(CLI::App* cmd, lander::LoadOptions* load) {
  cmd->add_option("--sessions", load->sessions, "Concurrent session streams")
      ->check(lander::cli::Between(1, 100000))
      ->capture_default_str();
  cmd->add_option("--envs", load->envs, "Envs in each session's vector")
      ->check(lander::cli::Between(1, 100000))
      ->capture_default_str();
  cmd->add_option("--seconds", load->seconds, "Stepping time")
      ->check(lander::cli::Between(0.001, 86400.0))
      ->capture_default_str();
  cmd->add_option("--connections", load->connections, "TCP connections the streams share")
      ->check(lander::cli::Between(1, 1024))
      ->capture_default_str();
  cmd->add_option(
         "--churn", load->churn,
         "Share of stream lives cut short mid-request (0..1); > 0: every life lasts a random "
         "time, then the slot reconnects")
      ->check(lander::cli::Between(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--churn-mean-seconds", load->churn_mean_seconds,
                  "Mean life of a stream with churn (uniform in (0, 2x))")
      ->check(lander::cli::Between(0.001, 86400.0))
      ->capture_default_str();
  cmd->add_option("--metrics", load->metrics,
                  "The server's metrics endpoint HOST:PORT (numeric IPv4); empty: not read")
      ->check(lander::cli::ListenAddress(/*allow_empty=*/true));
  cmd->add_option_function<std::string>(
         "--request", [load](const std::string& kind) { load->rpc_floor = kind == "spec"; },
         "What each round trip sends: step (the vector, random actions) or spec (an "
         "in-session GetSpec: the same round trips without physics, the RPC floor)")
      ->check(CLI::IsMember({"step", "spec"}))
      ->default_str("step");
  cmd->add_option("--sample-every", load->sample_every, "Seconds between metric samples")
      ->check(lander::cli::Between(0.05, 3600.0))
      ->capture_default_str();
  cmd->add_option("--samples-csv", load->samples_csv, "Also write every sample to this CSV")
      ->check(lander::cli::OutputFile());
  cmd->add_option("--settle-seconds", load->settle_seconds,
                  "After the run, how long the server gets to free every env")
      ->check(lander::cli::Between(0.0, 3600.0))
      ->capture_default_str();
}

int RunSpec(lander::LanderClient& client) {
  lander::v1::Spec spec;
  if (lander::Status s = client.GetSpec(&spec); !s.ok()) return Fail("spec", s);
  google::protobuf::util::JsonPrintOptions json;
  json.add_whitespace = true;
  json.always_print_primitive_fields = true;
  json.preserve_proto_field_names = true;
  std::string text;
  (void)google::protobuf::util::MessageToJsonString(spec, &text, json);
  std::cout << text;
  return 0;
}

// Exit 0 iff SERVING.
int RunHealth(lander::LanderClient& client, const HealthFlags& flags, const std::string& target) {
  lander::ServingStatus serving = lander::ServingStatus::kUnknown;
  lander::Status s =
      client.CheckHealth(flags.service, std::chrono::milliseconds(flags.timeout_ms), &serving);
  if (!s.ok()) return Fail("health", s);
  std::cout << lander::ServingStatusName(serving) << "\n";
  if (serving != lander::ServingStatus::kServing) {
    std::cerr << "lander-client health: " << target << " is " << lander::ServingStatusName(serving)
              << "\n";
    return 1;
  }
  return 0;
}

// The exit code of a command that ends in `status`.
int ExitCode(const std::string& command, const lander::Status& status) {
  return status.ok() ? 0 : Fail(command, status);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lander-client: talk to a lander-server (LunarLander-v3 over gRPC)"};
  app.require_subcommand(1);
  GlobalFlags global;
  AddGlobalFlags(&app, &global);
  CLI::App* spec_cmd = app.add_subcommand("spec", "Print the server's Spec as JSON");
  HealthFlags health;
  CLI::App* health_cmd = app.add_subcommand(
      "health", "Exit 0 iff the gRPC health service reports SERVING, 1 otherwise");
  AddHealthFlags(health_cmd, &health);
  lander::PlayOptions play;
  CLI::App* play_cmd =
      app.add_subcommand("play", "Play episodes on one remote env and print their returns");
  AddPlayFlags(play_cmd, &play);
  lander::BenchOptions bench;
  CLI::App* bench_cmd = app.add_subcommand(
      "bench", "Round trips and env steps per second, remote vs in-process, as a table");
  AddBenchFlags(bench_cmd, &bench);
  lander::FairnessOptions fairness;
  CLI::App* fairness_cmd = app.add_subcommand(
      "fairness",
      "A 1-env client's step latency alone and beside a neighbour stepping 1,024-env vectors "
      "(the server needs --max-envs-per-client 4096 --max-envs 8192)");
  AddFairnessFlags(fairness_cmd, &fairness);
  lander::LoadOptions load;
  CLI::App* load_cmd = app.add_subcommand(
      "load",
      "Many concurrent session streams (optionally with churn); throughput, latency, "
      "errors and the server's memory");
  AddLoadFlags(load_cmd, &load);
  if (const auto exit_code = lander::cli::ParseCommandLine(app, argc, argv)) return *exit_code;

  lander::ChannelConfig& channel_config = global.channel;
  channel_config.resume = !global.no_resume;
  if (channel_config.client_id.empty()) channel_config.client_id = lander::DefaultClientId();
  if (lander::Status s =
          lander::LoadChannelSecurity(global.security_files, &channel_config.security);
      !s.ok()) {
    std::cerr << "lander-client: " << s.message() << "\n";
    return 2;
  }
  const auto channel = lander::CreateLanderChannel(channel_config);
  lander::LanderClient client(channel, std::chrono::milliseconds(global.timeout_ms));
  if (spec_cmd->parsed()) return RunSpec(client);
  if (health_cmd->parsed()) return RunHealth(client, health, channel_config.target);
  if (play_cmd->parsed()) {
    play.resume = !global.no_resume;
    return ExitCode("play", lander::RunPlay(channel, play, std::cout));
  }
  fairness.channel = bench.channel = load.channel = channel_config;
  if (fairness_cmd->parsed()) return ExitCode("fairness", lander::RunFairness(fairness, std::cout));
  if (bench_cmd->parsed()) return ExitCode("bench", lander::RunBench(bench, std::cout));
  if (load_cmd->parsed()) return ExitCode("load", lander::RunLoad(load, std::cout));
  return 0;
}
