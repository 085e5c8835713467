// Copyright 2026 The Lunar Lander Service Authors.

#include "client/tools/fairness.h"

#include <atomic>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "client/remote_vector_env.h"
#include "client/session.h"
#include "client/tools/bench_support.h"

namespace lander {
namespace {

using bench::ActionSource;
using bench::Clock;
using bench::MicrosSince;
using bench::Percentiles;
using bench::SecondsSince;
using bench::StepOnce;

VectorEnvSpec FairnessSpec(const FairnessOptions& options, int num_envs) {
  VectorEnvSpec spec;
  spec.options.continuous = options.continuous;
  spec.num_envs = num_envs;
  spec.autoreset = AutoresetMode::kNextStep;
  return spec;
}

ChannelConfig ChannelFor(const FairnessOptions& options, const std::string& suffix,
                         int connection_index) {
  ChannelConfig config = options.channel;
  config.client_id = options.channel.client_id + suffix;
  config.connection_index = connection_index;
  return config;
}

Status MakeEnv(const ChannelConfig& config, const VectorEnvSpec& spec, uint64_t seed,
               std::unique_ptr<RemoteVectorEnv>* env) {
  ResumeOptions resume;
  resume.enabled = config.resume;
  Status status = RemoteVectorEnv::Create(CreateLanderChannel(config), spec, resume, env);
  if (status.code() == StatusCode::kResourceExhausted) {
    return Status::ResourceExhausted(
        status.message() +
        " (the neighbour holds sessions x envs under one client id: run the server with "
        "--max-envs-per-client and --max-envs at least that high)");
  }
  LANDER_RETURN_IF_ERROR(status);
  ResetArgs reset;
  reset.seed = seed;
  VectorStep step;
  return (*env)->Reset(reset, &step);
}

// The greedy client: one thread per session stepping back to back while `run` is set.
class Neighbour {
 public:
  explicit Neighbour(const FairnessOptions& options) : options_(options) {}
  ~Neighbour() { Stop(); }

  Status Start() {
    const int n = options_.neighbour_sessions;
    envs_.resize(n);
    for (int i = 0; i < n; ++i) {
      LANDER_RETURN_IF_ERROR(MakeEnv(ChannelFor(options_, "-neighbour", 100 + i),
                                     FairnessSpec(options_, options_.neighbour_envs), 7000 + i,
                                     &envs_[i]));
    }
    for (int i = 0; i < n; ++i) threads_.emplace_back([this, i] { Loop(i); });
    return Status::Ok();
  }

  // Starts or pauses stepping. Pausing returns once no neighbour step is in flight.
  void SetRunning(bool running) {
    run_.store(running);
    if (running) return;
    while (busy_.load() > 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  int64_t steps() const { return steps_.load(); }
  Status status() const {
    for (const Status& s : errors_)
      if (!s.ok()) return s;
    return Status::Ok();
  }

  void Stop() {
    quit_.store(true);
    for (std::thread& t : threads_) t.join();
    threads_.clear();
    for (auto& env : envs_)
      if (env != nullptr) (void)env->Close();
  }

 private:
  void Loop(int i) {
    ActionSource actions(7000 + i, options_.neighbour_envs, options_.continuous);
    VectorStep step;
    while (!quit_.load()) {
      if (!run_.load()) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      busy_.fetch_add(1);
      if (run_.load()) {  // SetRunning(false) either sees busy_ or this thread sees !run_
        Status status = StepOnce(envs_[i].get(), &actions, &step);
        if (!status.ok()) {
          errors_[i] = status;
          busy_.fetch_sub(1);
          return;
        }
        steps_.fetch_add(1);
      }
      busy_.fetch_sub(1);
    }
  }

  const FairnessOptions options_;
  std::vector<std::unique_ptr<RemoteVectorEnv>> envs_;
  std::vector<std::thread> threads_;
  std::vector<Status> errors_ = std::vector<Status>(options_.neighbour_sessions);
  std::atomic<bool> run_{false};
  std::atomic<bool> quit_{false};
  std::atomic<int> busy_{0};
  std::atomic<int64_t> steps_{0};
};

// The small client: a stepping vector and a session for the RPC floor, on one connection.
struct Victim {
  explicit Victim(const FairnessOptions& options)
      : actions(1, options.victim_envs, options.continuous) {}

  std::unique_ptr<RemoteVectorEnv> env;
  std::unique_ptr<Session> floor;
  ActionSource actions;
  VectorStep step;

  // Appends round trips in microseconds for `seconds`.
  template <typename Call>
  static Status Time(double seconds, Call call, std::vector<double>* micros) {
    const Clock::time_point start = Clock::now();
    while (SecondsSince(start) < seconds) {
      const Clock::time_point t0 = Clock::now();
      LANDER_RETURN_IF_ERROR(call());
      micros->push_back(MicrosSince(t0));
    }
    return Status::Ok();
  }
  Status TimeSteps(double seconds, std::vector<double>* micros) {
    return Time(
        seconds, [this] { return StepOnce(env.get(), &actions, &step); }, micros);
  }
  Status TimeFloor(double seconds, std::vector<double>* micros) {
    v1::SessionRequest request;
    request.mutable_get_spec();
    v1::SessionResponse response;
    return Time(
        seconds,
        [&] {
          LANDER_RETURN_IF_ERROR(floor->Send(request));
          return floor->Receive(&response);
        },
        micros);
  }
};

struct Samples {
  std::vector<double> step_alone, step_beside, floor_alone, floor_beside;
  double neighbour_env_steps_per_s = 0.0;
};

// Alternates "alone" and "beside the neighbour" turns so that load from elsewhere on the
// machine, and the bimodal loopback latency, hit both alike.
Status Measure(const FairnessOptions& options, Victim* victim, Neighbour* neighbour,
               Samples* samples) {
  const double turn = options.seconds / options.rounds;
  double beside_seconds = 0.0;
  int64_t beside_steps = 0;
  for (int round = 0; round < options.rounds; ++round) {
    neighbour->SetRunning(false);
    LANDER_RETURN_IF_ERROR(neighbour->status());
    LANDER_RETURN_IF_ERROR(victim->TimeSteps(turn, &samples->step_alone));
    LANDER_RETURN_IF_ERROR(victim->TimeFloor(turn, &samples->floor_alone));
    neighbour->SetRunning(true);
    std::this_thread::sleep_for(std::chrono::duration<double>(options.warmup_seconds));
    const Clock::time_point start = Clock::now();
    const int64_t steps_before = neighbour->steps();
    LANDER_RETURN_IF_ERROR(victim->TimeSteps(turn, &samples->step_beside));
    LANDER_RETURN_IF_ERROR(victim->TimeFloor(turn, &samples->floor_beside));
    beside_steps += neighbour->steps() - steps_before;
    beside_seconds += SecondsSince(start);
    LANDER_RETURN_IF_ERROR(neighbour->status());
  }
  neighbour->SetRunning(false);
  samples->neighbour_env_steps_per_s =
      static_cast<double>(beside_steps) * options.neighbour_envs / beside_seconds;
  return neighbour->status();
}

struct Figures {
  Percentiles step_alone, step_beside, floor_alone, floor_beside;
  double neighbour_env_steps_per_s = 0.0;
};

void Print(const FairnessOptions& options, const Figures& f, std::ostream& out) {
  out << "    round trip in microseconds               calls      p50      p90      p99     mean\n";
  auto line = [&](const char* name, const Percentiles& p) {
    char text[160];
    std::snprintf(text, sizeof(text), "    %-38s %7zu %8.1f %8.1f %8.1f %8.1f\n", name, p.n, p.p50,
                  p.p90, p.p99, p.mean);
    out << text;
  };
  line("victim step, alone", f.step_alone);
  line("victim step, beside the neighbour", f.step_beside);
  line("session GetSpec (RPC floor), alone", f.floor_alone);
  line("session GetSpec, beside the neighbour", f.floor_beside);
  char text[640];
  std::snprintf(text, sizeof(text),
                "\n    victim beside / alone: p50 x%.2f, p99 x%.2f (target: p99 <= x3)%s\n"
                "    victim step p99 / RPC floor p99, both beside the neighbour: x%.2f "
                "(alone: x%.2f)\n"
                "    neighbour while beside: %.0f env steps/s (%d sessions x %d envs)\n",
                f.step_beside.p50 / f.step_alone.p50, f.step_beside.p99 / f.step_alone.p99,
                f.step_beside.p99 <= 3.0 * f.step_alone.p99 ? "  met" : "  MISSED",
                f.step_beside.p99 / f.floor_beside.p99, f.step_alone.p99 / f.floor_alone.p99,
                f.neighbour_env_steps_per_s, options.neighbour_sessions, options.neighbour_envs);
  out << text;
}

Status WriteJson(const FairnessOptions& options, const Figures& f) {
  auto latency = [](const Percentiles& p) {
    return nlohmann::json{{"calls", p.n},
                          {"p50_us", p.p50},
                          {"p90_us", p.p90},
                          {"p99_us", p.p99},
                          {"mean_us", p.mean}};
  };
  nlohmann::json json = {{"server", options.channel.target},
                         {"cores", std::thread::hardware_concurrency()},
                         {"victim_envs", options.victim_envs},
                         {"neighbour_sessions", options.neighbour_sessions},
                         {"neighbour_envs", options.neighbour_envs},
                         {"victim_step_alone", latency(f.step_alone)},
                         {"victim_step_beside", latency(f.step_beside)},
                         {"floor_alone", latency(f.floor_alone)},
                         {"floor_beside", latency(f.floor_beside)},
                         {"p99_ratio", f.step_beside.p99 / f.step_alone.p99},
                         {"p99_over_floor_beside", f.step_beside.p99 / f.floor_beside.p99},
                         {"p99_over_floor_alone", f.step_alone.p99 / f.floor_alone.p99},
                         {"neighbour_env_steps_per_s", f.neighbour_env_steps_per_s}};
  std::ofstream file(options.json_path);
  file << json.dump(2) << "\n";
  if (!file) return Status::Internal("cannot write " + options.json_path);
  return Status::Ok();
}

}  // namespace

Status RunFairness(const FairnessOptions& options, std::ostream& out) {
  Victim victim(options);
  const ChannelConfig victim_config = ChannelFor(options, "-victim", 1);
  LANDER_RETURN_IF_ERROR(
      MakeEnv(victim_config, FairnessSpec(options, options.victim_envs), 1, &victim.env));
  Neighbour neighbour(options);
  LANDER_RETURN_IF_ERROR(neighbour.Start());
  // Opened last: a Session that is ended before it sent anything waits in WritesDone (its
  // initial metadata is corked), so no early return may come between here and its first use.
  victim.floor = Session::Open(CreateLanderChannel(victim_config));
  out << "lander-client fairness: server " << options.channel.target << ", "
      << std::thread::hardware_concurrency() << " cores; victim '" << victim_config.client_id
      << "' steps " << options.victim_envs << " env(s) back to back, neighbour '"
      << options.channel.client_id << "-neighbour' steps " << options.neighbour_envs << " envs on "
      << options.neighbour_sessions << " sessions; " << options.seconds << " s per figure in "
      << options.rounds << " turns\n\n";

  Samples samples;
  {
    // Warm-up: both connections and the server's threads, before anything is timed.
    std::vector<double> discard;
    LANDER_RETURN_IF_ERROR(victim.TimeSteps(options.warmup_seconds, &discard));
    LANDER_RETURN_IF_ERROR(victim.TimeFloor(options.warmup_seconds, &discard));
  }
  LANDER_RETURN_IF_ERROR(Measure(options, &victim, &neighbour, &samples));
  neighbour.Stop();
  LANDER_RETURN_IF_ERROR(victim.floor->Finish());
  LANDER_RETURN_IF_ERROR(victim.env->Close());

  Figures figures;
  figures.step_alone = bench::Summarize(std::move(samples.step_alone));
  figures.step_beside = bench::Summarize(std::move(samples.step_beside));
  figures.floor_alone = bench::Summarize(std::move(samples.floor_alone));
  figures.floor_beside = bench::Summarize(std::move(samples.floor_beside));
  figures.neighbour_env_steps_per_s = samples.neighbour_env_steps_per_s;
  Print(options, figures, out);
  if (!options.json_path.empty()) LANDER_RETURN_IF_ERROR(WriteJson(options, figures));
  return Status::Ok();
}

}  // namespace lander
