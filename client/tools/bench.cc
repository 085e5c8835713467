// Copyright 2026 The Lunar Lander Service Authors.

#include "client/tools/bench.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <latch>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "client/journal.h"
#include "client/lander_client.h"
#include "client/remote_vector_env.h"
#include "client/session.h"
#include "client/tools/bench_support.h"
#include "server/sim/local_vector_env.h"
#include "server/sim/worker_pool.h"

namespace lander {
namespace {

using bench::ActionSource;
using bench::Clock;
using bench::Percentiles;
using bench::SecondsSince;
using bench::StepOnce;
using bench::Summarize;

std::string Fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// Times `step` call by call: warm-up first, then for `seconds`.
template <typename StepFn>
Status TimeCalls(const BenchOptions& options, StepFn step, Percentiles* out) {
  const Clock::time_point warm = Clock::now();
  while (SecondsSince(warm) < options.warmup_seconds) LANDER_RETURN_IF_ERROR(step());
  std::vector<double> micros;
  micros.reserve(200000);
  const Clock::time_point start = Clock::now();
  while (SecondsSince(start) < options.seconds) {
    const Clock::time_point t0 = Clock::now();
    LANDER_RETURN_IF_ERROR(step());
    micros.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  *out = Summarize(std::move(micros));
  return Status::Ok();
}

VectorEnvSpec BenchSpec(const BenchOptions& options, int num_envs) {
  VectorEnvSpec spec;
  spec.options.continuous = options.continuous;
  spec.num_envs = num_envs;
  spec.autoreset = AutoresetMode::kNextStep;
  return spec;
}

// One session's (or one in-process caller's) loop in a throughput cell. Start makes and
// resets the env; a phase runs BeginPhase, Iterate (each steps every env of the vector once)
// until told to stop, then EndPhase.
class Runner {
 public:
  virtual ~Runner() = default;
  virtual Status Start() = 0;
  virtual Status BeginPhase(int depth) { return Status::Ok(); }
  virtual Status Iterate() = 0;
  virtual Status EndPhase() { return Status::Ok(); }
};

class LocalRunner final : public Runner {
 public:
  LocalRunner(const VectorEnvSpec& spec, WorkerPool* pool, uint64_t seed)
      : spec_(spec),
        pool_(pool),
        seed_(seed),
        actions_(seed, spec.num_envs, spec.options.continuous) {}

  Status Start() override {
    LANDER_RETURN_IF_ERROR(LocalVectorEnv::Create(spec_, pool_, &env_));
    ResetArgs reset;
    reset.seed = seed_;
    return env_->Reset(reset, &step_);
  }
  Status Iterate() override { return StepOnce(env_.get(), &actions_, &step_); }

 private:
  VectorEnvSpec spec_;
  WorkerPool* pool_;
  uint64_t seed_;
  ActionSource actions_;
  std::unique_ptr<LocalVectorEnv> env_;
  VectorStep step_;
};

// In a phase of depth d > 1, d steps are kept in flight: each iteration receives the oldest
// reply and sends the next request. The actions do not depend on the observations, which is
// what makes this legal here (an RL loop can do the same across several vectors).
class RemoteRunner final : public Runner {
 public:
  RemoteRunner(std::shared_ptr<grpc::Channel> channel, const VectorEnvSpec& spec, uint64_t seed,
               bool resume)
      : channel_(std::move(channel)),
        spec_(spec),
        seed_(seed),
        actions_(seed, spec.num_envs, spec.options.continuous) {
    resume_.enabled = resume;
  }

  Status Start() override {
    LANDER_RETURN_IF_ERROR(RemoteVectorEnv::Create(channel_, spec_, resume_, &env_));
    ResetArgs reset;
    reset.seed = seed_;
    return env_->Reset(reset, &step_);
  }

  Status BeginPhase(int depth) override {
    depth_ = std::max(depth, 1);
    if (depth_ == 1) return Status::Ok();
    for (int i = 0; i < depth_; ++i)
      LANDER_RETURN_IF_ERROR(Send(/*last_of_burst=*/i + 1 == depth_));
    return Status::Ok();
  }

  Status Iterate() override {
    if (depth_ == 1) return StepOnce(env_.get(), &actions_, &step_);
    LANDER_RETURN_IF_ERROR(env_->Receive(&step_));
    return Send(/*last_of_burst=*/true);
  }

  Status EndPhase() override {
    while (env_->pending() > 0) LANDER_RETURN_IF_ERROR(env_->Receive(&step_));
    return Status::Ok();
  }

 private:
  Status Send(bool last_of_burst) {
    actions_.Next();
    return actions_.continuous() ? env_->SendStepContinuous(actions_.floats(), last_of_burst)
                                 : env_->SendStepDiscrete(actions_.discrete(), last_of_burst);
  }

  std::shared_ptr<grpc::Channel> channel_;
  VectorEnvSpec spec_;
  uint64_t seed_;
  ResumeOptions resume_;
  int depth_ = 1;
  ActionSource actions_;
  std::unique_ptr<RemoteVectorEnv> env_;
  VectorStep step_;
};

// Runs `fn(i)` for every runner on a thread of its own and returns the first error.
template <typename Fn>
Status OnThreads(int n, Fn fn) {
  std::vector<Status> status(n);
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) threads.emplace_back([&, i] { status[i] = fn(i); });
  for (std::thread& t : threads) t.join();
  for (const Status& s : status) LANDER_RETURN_IF_ERROR(s);
  return Status::Ok();
}

// Starts the runners (one thread each) and steps them for the warm-up time.
Status StartRunners(const BenchOptions& options,
                    const std::vector<std::unique_ptr<Runner>>& runners) {
  return OnThreads(static_cast<int>(runners.size()), [&](int i) -> Status {
    LANDER_RETURN_IF_ERROR(runners[i]->Start());
    LANDER_RETURN_IF_ERROR(runners[i]->BeginPhase(1));
    const Clock::time_point warm = Clock::now();
    while (SecondsSince(warm) < options.warmup_seconds)
      LANDER_RETURN_IF_ERROR(runners[i]->Iterate());
    return runners[i]->EndPhase();
  });
}

// One timed phase: every runner steps on its own thread for `seconds`, all starting together.
// Returns env steps per second summed over the runners.
Status MeasurePhase(const std::vector<std::unique_ptr<Runner>>& runners, int batch, int depth,
                    double seconds, double* env_steps_per_s) {
  const int n = static_cast<int>(runners.size());
  std::vector<double> rates(n, 0.0);
  std::atomic<bool> stop{false};
  std::latch ready(n + 1);
  std::thread timer([&] {
    ready.arrive_and_wait();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    stop.store(true);
  });
  Status status = OnThreads(n, [&](int i) -> Status {
    Status begun = runners[i]->BeginPhase(depth);
    ready.arrive_and_wait();
    LANDER_RETURN_IF_ERROR(begun);
    const Clock::time_point start = Clock::now();
    int64_t iterations = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      LANDER_RETURN_IF_ERROR(runners[i]->Iterate());
      ++iterations;
    }
    rates[i] = static_cast<double>(iterations) * batch / SecondsSince(start);
    return runners[i]->EndPhase();
  });
  timer.join();
  LANDER_RETURN_IF_ERROR(status);
  *env_steps_per_s = 0.0;
  for (double r : rates) *env_steps_per_s += r;
  return Status::Ok();
}

// GetSpec round trips on one session stream: the wire alone, no env and no physics.
Status TimeSessionGetSpec(const BenchOptions& options,
                          const std::shared_ptr<grpc::Channel>& channel, Percentiles* out) {
  std::unique_ptr<Session> session = Session::Open(channel);
  v1::SessionRequest request;
  request.mutable_get_spec();
  v1::SessionResponse response;
  LANDER_RETURN_IF_ERROR(TimeCalls(
      options,
      [&] {
        LANDER_RETURN_IF_ERROR(session->Send(request));
        return session->Receive(&response);
      },
      out));
  return session->Finish();
}

struct ThroughputRow {
  int sessions = 0;
  int batch = 0;
  double remote = 0.0;
  std::optional<double> pipelined;
  double local = 0.0;
};

struct Latencies {
  Percentiles session, unary, in_process, session_spec, unary_spec;
};

// (a) Single-env step round trips, and GetSpec as the wire alone (no env, no physics thread).
Status MeasureLatencies(const BenchOptions& options, const std::shared_ptr<grpc::Channel>& channel,
                        LanderClient* client, Latencies* out) {
  ResetArgs reset;
  reset.seed = 1;
  VectorStep step;
  {
    ActionSource actions(1, 1, options.continuous);
    std::unique_ptr<RemoteVectorEnv> env;
    ResumeOptions resume;
    resume.enabled = options.channel.resume;
    LANDER_RETURN_IF_ERROR(RemoteVectorEnv::Create(channel, BenchSpec(options, 1), resume, &env));
    LANDER_RETURN_IF_ERROR(env->Reset(reset, &step));
    LANDER_RETURN_IF_ERROR(TimeCalls(
        options, [&] { return StepOnce(env.get(), &actions, &step); }, &out->session));
    LANDER_RETURN_IF_ERROR(env->Close());
  }
  {
    ActionSource actions(1, 1, options.continuous);
    VectorHandle vector;
    LANDER_RETURN_IF_ERROR(client->Make(BenchSpec(options, 1), &vector));
    LANDER_RETURN_IF_ERROR(client->Reset(vector, reset, &step));
    LANDER_RETURN_IF_ERROR(TimeCalls(
        options,
        [&] {
          actions.Next();
          return actions.continuous() ? client->StepContinuous(vector, actions.floats(), &step)
                                      : client->StepDiscrete(vector, actions.discrete(), &step);
        },
        &out->unary));
    LANDER_RETURN_IF_ERROR(client->Close(vector));
  }
  {
    ActionSource actions(1, 1, options.continuous);
    std::unique_ptr<LocalVectorEnv> env;
    LANDER_RETURN_IF_ERROR(LocalVectorEnv::Create(BenchSpec(options, 1), nullptr, &env));
    LANDER_RETURN_IF_ERROR(env->Reset(reset, &step));
    LANDER_RETURN_IF_ERROR(TimeCalls(
        options, [&] { return StepOnce(env.get(), &actions, &step); }, &out->in_process));
  }
  {
    LANDER_RETURN_IF_ERROR(TimeSessionGetSpec(options, channel, &out->session_spec));
    v1::Spec spec;
    LANDER_RETURN_IF_ERROR(TimeCalls(
        options, [&] { return client->GetSpec(&spec); }, &out->unary_spec));
  }
  return Status::Ok();
}

void PrintLatencies(const Latencies& latencies, std::ostream& out) {
  out << "(a) single-env step, round trip in microseconds\n";
  out << "    path                          calls     p50      p90      p99     mean\n";
  auto line = [&](const char* name, const Percentiles& p) {
    char text[160];
    std::snprintf(text, sizeof(text), "    %-26s %8zu %7.1f  %7.1f  %7.1f  %7.1f\n", name, p.n,
                  p.p50, p.p90, p.p99, p.mean);
    out << text;
  };
  line("session stream", latencies.session);
  line("unary Step", latencies.unary);
  line("in-process (physics only)", latencies.in_process);
  line("session GetSpec (no env)", latencies.session_spec);
  line("unary GetSpec (no env)", latencies.unary_spec);
  out << "\n";
}

// (b) and (c): one cell of the throughput table. Remote sessions (each on its own connection,
// as separate actors have) and in-process callers sharing `pool` step the same workload; the
// columns take turns in short phases so that load from elsewhere on the machine hits them alike.
Status MeasureCell(const BenchOptions& options, int sessions, int batch, WorkerPool* pool,
                   ThroughputRow* row) {
  row->sessions = sessions;
  row->batch = batch;
  const VectorEnvSpec spec = BenchSpec(options, batch);
  std::vector<std::unique_ptr<Runner>> remote, local;
  for (int i = 0; i < sessions; ++i) {
    ChannelConfig config = options.channel;
    config.connection_index = i + 1;
    remote.push_back(std::make_unique<RemoteRunner>(CreateLanderChannel(config), spec,
                                                    1000 * (i + 1), options.channel.resume));
    local.push_back(std::make_unique<LocalRunner>(spec, pool, 1000 * (i + 1)));
  }
  LANDER_RETURN_IF_ERROR(StartRunners(options, remote));
  LANDER_RETURN_IF_ERROR(StartRunners(options, local));
  const bool with_pipeline = options.pipeline > 1;
  const double phase_seconds = options.seconds / options.rounds;
  double pipelined = 0.0;
  for (int round = 0; round < options.rounds; ++round) {
    double rate = 0.0;
    LANDER_RETURN_IF_ERROR(MeasurePhase(remote, batch, 1, phase_seconds, &rate));
    row->remote += rate / options.rounds;
    if (with_pipeline) {
      LANDER_RETURN_IF_ERROR(MeasurePhase(remote, batch, options.pipeline, phase_seconds, &rate));
      pipelined += rate / options.rounds;
    }
    LANDER_RETURN_IF_ERROR(MeasurePhase(local, batch, 1, phase_seconds, &rate));
    row->local += rate / options.rounds;
  }
  if (with_pipeline) row->pipelined = pipelined;
  return Status::Ok();
}

void PrintThroughputHeader(const BenchOptions& options, std::ostream& out) {
  out << "(b, c) env steps per second, random actions, autoreset NEXT_STEP\n";
  out << "    sessions  batch       remote";
  if (options.pipeline > 1) out << "  remote pipelined x" << options.pipeline;
  out << "   in-process   remote/in-process";
  if (options.pipeline > 1) out << "  pipelined/in-process";
  out << "\n";
}

void PrintThroughputRow(const ThroughputRow& row, std::ostream& out) {
  char line[200];
  int len = std::snprintf(line, sizeof(line), "    %8d  %5d  %11.0f", row.sessions, row.batch,
                          row.remote);
  if (row.pipelined.has_value()) {
    len += std::snprintf(line + len, sizeof(line) - len, "  %20.0f", *row.pipelined);
  }
  len += std::snprintf(line + len, sizeof(line) - len, "  %11.0f  %18.2f", row.local,
                       row.remote / row.local);
  if (row.pipelined.has_value()) {
    std::snprintf(line + len, sizeof(line) - len, "  %20.2f", *row.pipelined / row.local);
  }
  out << line << "\n" << std::flush;
}

// The targets, checked against the figures just measured.
void PrintTargets(const Latencies& latencies, const std::vector<ThroughputRow>& rows,
                  std::ostream& out) {
  out << "\ntargets (2-core machine):\n";
  out << "    session round trip p50 <= 60 us: " << Fmt("%.1f", latencies.session.p50)
      << (latencies.session.p50 <= 60.0 ? "  met" : "  MISSED") << "\n";
  out << "    unary round trip p50 <= 120 us:  " << Fmt("%.1f", latencies.unary.p50)
      << (latencies.unary.p50 <= 120.0 ? "  met" : "  MISSED") << "\n";
  for (const ThroughputRow& row : rows) {
    if (row.batch != 64) continue;
    const double ratio = row.remote / row.local;
    out << "    batch 64, " << row.sessions
        << " session(s), remote/in-process >= 0.85: " << Fmt("%.2f", ratio)
        << (ratio >= 0.85 ? "  met" : "  MISSED");
    if (row.pipelined.has_value()) {
      out << " (pipelined " << Fmt("%.2f", *row.pipelined / row.local) << ")";
    }
    out << "\n";
  }
}

Status WriteJson(const BenchOptions& options, const v1::Spec& server_spec, int workers,
                 const Latencies& latencies, const std::vector<ThroughputRow>& rows) {
  nlohmann::json json;
  json["server"] = options.channel.target;
  json["server_version"] = server_spec.server_version();
  json["cores"] = std::thread::hardware_concurrency();
  json["workers"] = workers;
  json["seconds_per_cell"] = options.seconds;
  json["rounds"] = options.rounds;
  json["pipeline"] = options.pipeline;
  auto latency_json = [](const Percentiles& p) {
    return nlohmann::json{{"calls", p.n},
                          {"p50_us", p.p50},
                          {"p90_us", p.p90},
                          {"p99_us", p.p99},
                          {"mean_us", p.mean}};
  };
  json["latency"] = {{"session", latency_json(latencies.session)},
                     {"unary", latency_json(latencies.unary)},
                     {"in_process", latency_json(latencies.in_process)},
                     {"session_get_spec", latency_json(latencies.session_spec)},
                     {"unary_get_spec", latency_json(latencies.unary_spec)}};
  json["throughput"] = nlohmann::json::array();
  for (const ThroughputRow& row : rows) {
    nlohmann::json r = {{"sessions", row.sessions},
                        {"batch", row.batch},
                        {"remote_env_steps_per_s", row.remote},
                        {"in_process_env_steps_per_s", row.local},
                        {"ratio", row.remote / row.local}};
    if (row.pipelined.has_value()) {
      r["remote_pipelined_env_steps_per_s"] = *row.pipelined;
      r["pipelined_ratio"] = *row.pipelined / row.local;
    }
    json["throughput"].push_back(r);
  }
  std::ofstream file(options.json_path);
  file << json.dump(2) << "\n";
  if (!file) return Status::Internal("cannot write " + options.json_path);
  return Status::Ok();
}

// One row of the journal-overhead table: the same workload on a session with and one without
// the journal (each on its own connection), measured in alternating phases.
Status MeasureJournalOverhead(const BenchOptions& options, int batch, double* off, double* on) {
  const VectorEnvSpec spec = BenchSpec(options, batch);
  std::vector<std::unique_ptr<Runner>> without, with;
  ChannelConfig config = options.channel;
  config.connection_index = 1;
  without.push_back(std::make_unique<RemoteRunner>(CreateLanderChannel(config), spec, 1000, false));
  config.connection_index = 2;
  with.push_back(std::make_unique<RemoteRunner>(CreateLanderChannel(config), spec, 1000, true));
  LANDER_RETURN_IF_ERROR(StartRunners(options, without));
  LANDER_RETURN_IF_ERROR(StartRunners(options, with));
  const double phase_seconds = options.seconds / options.rounds;
  *off = *on = 0.0;
  for (int round = 0; round < options.rounds; ++round) {
    double rate = 0.0;
    // Who goes first alternates, so a drift in the machine's load hits both alike.
    for (int turn = 0; turn < 2; ++turn) {
      const bool journal = (round + turn) % 2 == 1;
      LANDER_RETURN_IF_ERROR(
          MeasurePhase(journal ? with : without, batch, 1, phase_seconds, &rate));
      (journal ? *on : *off) += rate / options.rounds;
    }
  }
  return Status::Ok();
}

// CPU time the client's journal adds to one step of a `batch`-env vector: RecordStep on a
// reply of that shape (no episode starts, the common case), in microseconds.
double JournalMicrosPerStep(const BenchOptions& options, int batch) {
  const VectorEnvSpec spec = BenchSpec(options, batch);
  VectorJournal journal(spec);
  v1::StepRequest request;
  v1::StepResponse reply;
  for (int i = 0; i < batch; ++i) {
    request.add_discrete_actions(i % kNumDiscreteActions);
    request.add_continuous_actions(0.5f);
    request.add_continuous_actions(-0.5f);
    for (int k = 0; k < kObservationSize; ++k) reply.add_observations(0.25f * k);
  }
  // Every env begins an episode each max_episode_steps steps (54-byte starts, as the server's).
  v1::ResetResponse reset;
  reset.mutable_observations()->CopyFrom(reply.observations());
  for (int i = 0; i < batch; ++i) {
    v1::EpisodeStart* start = reset.add_episode_starts();
    start->set_env_index(i);
    start->set_state(std::string(54, 'x'));
  }
  constexpr int kCalls = 200000;
  const Clock::time_point start = Clock::now();
  for (int n = 0; n < kCalls; ++n) {
    if (n % spec.options.max_episode_steps == 0) (void)journal.RecordReset(reset);
    (void)journal.RecordStep(request, reply);
  }
  return SecondsSince(start) * 1e6 / kCalls;
}

// `bench --journal-overhead`: env steps/s with resume on vs off per batch, beside the RPC
// floor (the most steps/s a blocking loop could reach if a step cost only the session round
// trip of GetSpec, which touches no env).
Status RunJournalOverhead(const BenchOptions& options,
                          const std::shared_ptr<grpc::Channel>& channel, std::ostream& out) {
  Percentiles rpc_floor;
  LANDER_RETURN_IF_ERROR(TimeSessionGetSpec(options, channel, &rpc_floor));
  out << "(r) journal overhead: env steps per second, 1 session, blocking steps, autoreset "
         "NEXT_STEP\n";
  out << "    batch   journal off    journal on   on/off   overhead   RPC floor (batch/GetSpec "
         "p50 "
      << Fmt("%.1f", rpc_floor.p50) << " us)  client journal us/step\n";
  for (int batch : options.batches) {
    double off = 0, on = 0;
    LANDER_RETURN_IF_ERROR(MeasureJournalOverhead(options, batch, &off, &on));
    char line[200];
    const double journal_us = JournalMicrosPerStep(options, batch);
    std::snprintf(line, sizeof(line), "    %5d  %12.0f  %12.0f  %7.3f  %8.1f%%  %12.0f  %10.3f\n",
                  batch, off, on, on / off, 100.0 * (1.0 - on / off), batch * 1e6 / rpc_floor.p50,
                  journal_us);
    out << line << std::flush;
  }
  return Status::Ok();
}

}  // namespace

Status RunBench(const BenchOptions& options, std::ostream& out) {
  const int workers = options.workers > 0
                          ? options.workers
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::shared_ptr<grpc::Channel> channel = CreateLanderChannel(options.channel);
  LanderClient client(channel, std::chrono::seconds(5));
  v1::Spec server_spec;
  LANDER_RETURN_IF_ERROR(client.GetSpec(&server_spec));
  out << "lander-client bench: server " << options.channel.target << " (lander-server "
      << server_spec.server_version() << "), " << std::thread::hardware_concurrency()
      << " cores, in-process physics threads " << workers << " (run the server with --workers "
      << workers << "), " << options.seconds << " s per column of a cell in " << options.rounds
      << " turns, " << (options.continuous ? "continuous" : "discrete") << " random actions\n\n";

  if (options.journal_overhead) return RunJournalOverhead(options, channel, out);
  Latencies latencies;
  LANDER_RETURN_IF_ERROR(MeasureLatencies(options, channel, &client, &latencies));
  PrintLatencies(latencies, out);

  WorkerPool pool(workers);
  std::vector<ThroughputRow> rows;
  PrintThroughputHeader(options, out);
  for (int sessions : options.sessions) {
    for (int batch : options.batches) {
      ThroughputRow row;
      LANDER_RETURN_IF_ERROR(MeasureCell(options, sessions, batch, &pool, &row));
      PrintThroughputRow(row, out);
      rows.push_back(row);
    }
  }
  PrintTargets(latencies, rows, out);
  if (!options.json_path.empty()) {
    LANDER_RETURN_IF_ERROR(WriteJson(options, server_spec, workers, latencies, rows));
  }
  return Status::Ok();
}

}  // namespace lander
