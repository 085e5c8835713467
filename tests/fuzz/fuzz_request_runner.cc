// Copyright 2026 The Lunar Lander Service Authors.
//
// Fuzzes the server's request path without a network: each input is a script of up to
// kMaxOps requests (GetSpec, Make (journaled, or rebuilding envs from resume entries that are
// crafted, altered or taken from earlier replies), Reset, Step, Close, Render, session requests
// parsed from raw protobuf bytes, overlapping unary requests on one vector, a session ending, the
// lease reaper) from two clients and three sessions, run through RequestRunner against an
// in-process EnvRegistry and WorkerPool with small limits (an input cannot allocate more than
// kLimits allows). After every request it checks what must always hold:
//   - every request completes exactly once, and a failure has a non-OK code and a message;
//     no request a client can send yields INTERNAL, UNKNOWN or DATA_LOSS;
//   - a handle the caller does not own is NOT_FOUND, whatever the request;
//   - the registry's live envs equal those of the vectors made and not yet closed, session
//     ends close exactly the session's vectors, and the reaper exactly the leased ones;
//   - successful replies have the sizes the contract gives and finite numbers; journaled
//     vectors' replies carry EpisodeStart entries in env order within range, others none;
//   - a refused or diverged rebuild leaves nothing allocated (the live-env count).

#include <fuzzer/FuzzedDataProvider.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "lander/v1/lander.pb.h"
#include "server/env_registry.h"
#include "server/request_runner.h"
#include "server/server_metrics.h"
#include "server/sim/worker_pool.h"
#include "tests/fuzz/fuzz_util.h"
#include "tests/support/recorded_completion.h"

namespace lander::server {
namespace {

constexpr int kMaxOps = 48;
constexpr int kMaxRenders = 2;  // a frame is milliseconds under ASan; a few per input suffice
constexpr ServerLimits kLimits{.max_envs_total = 20,
                               .max_envs_per_client = 14,
                               .max_envs_per_vector = 8,
                               .lease_timeout_seconds = 300.0};
constexpr std::array<const char*, 2> kClients = {"alice", "bob"};

// One request's completion; "exactly once" is checked on its calls().
class Waiter {
 public:
  Completion* completion() { return &recorded_; }
  Status Wait() {
    FUZZ_CHECK(recorded_.WaitFor(std::chrono::seconds(20)), "a request never completed");
    return recorded_.status();
  }
  int calls() const { return recorded_.calls(); }

 private:
  testing::RecordedCompletion recorded_;
};

// What the registry must hold: vectors made and not closed.
struct LiveVector {
  std::string owner;
  uint64_t session = 0;
  int num_envs = 0;
  bool journal = false;
};

// An EpisodeStart seen in a Reset reply, with the observation its episode began with: a
// zero-action resume entry made of both rebuilds the env (if the Make's spec matches).
struct SeenStart {
  std::string state;
  std::vector<float> first_observation;
};
constexpr size_t kMaxSeenStarts = 16;

WorkerPool& Pool() {
  static WorkerPool pool(2);  // two workers: batches of 8 envs are split into two chunks
  return pool;
}

ServerMetrics& Metrics() {
  static ServerMetrics metrics(kLimits.max_envs_total);
  return metrics;
}

// Waits until every task submitted to the pool so far has finished: each worker takes one
// barrier task only after the tasks queued before it, and all of them must meet. The barrier
// is shared with the tasks, which may still be unlocking it when this returns.
void DrainPool() {
  struct Barrier {
    std::mutex mu;
    std::condition_variable cv;
    int arrived = 0;
    int left = 0;
  };
  auto barrier = std::make_shared<Barrier>();
  const int n = Pool().num_threads();
  for (int i = 0; i < n; ++i) {
    Pool().Submit([barrier, n] {
      std::unique_lock<std::mutex> lock(barrier->mu);
      ++barrier->arrived;
      barrier->cv.notify_all();
      barrier->cv.wait(lock, [&] { return barrier->arrived == n; });
      ++barrier->left;
      barrier->cv.notify_all();
    });
  }
  std::unique_lock<std::mutex> lock(barrier->mu);
  barrier->cv.wait(lock, [&] { return barrier->left == n; });
}

void CheckError(const Status& status) {
  if (status.ok()) return;
  FUZZ_CHECK(!status.message().empty(), "error code %d without a message",
             static_cast<int>(status.code()));
  const StatusCode code = status.code();
  FUZZ_CHECK(code != StatusCode::kInternal && code != StatusCode::kUnknown &&
                 code != StatusCode::kDataLoss,
             "a client's request made the server fail: %d %s", static_cast<int>(code),
             status.message().c_str());
}

class Harness {
 public:
  explicit Harness(FuzzedDataProvider* in)
      : in_(*in),
        registry_(kLimits, &Metrics()),
        runner_(kLimits, &registry_, &Pool(), &Metrics()) {}

  ~Harness() {
    for (uint64_t session = 1; session <= 2; ++session) EndSession(session);
    CheckCounts();
    DrainPool();  // disposals of closed vectors run on the pool
  }

  void Run() {
    for (int op = 0; op < kMaxOps && in_.remaining_bytes() > 0; ++op) RunOne();
  }

 private:
  void RunOne();
  Caller PickCaller();
  uint64_t PickHandle();
  v1::SessionRequest MakeRequest();
  void FillStep(uint64_t id, v1::StepRequest* step);
  void FillResume(v1::MakeRequest* make);
  void RememberStarts(const v1::ResetResponse& reset);
  Status Dispatch(const Caller& caller, const v1::SessionRequest& request,
                  v1::SessionResponse* reply);
  void Overlapping(const Caller& caller);
  void CheckReply(const Caller& caller, const v1::SessionRequest& request,
                  const v1::SessionResponse& reply, const Status& status);
  void EndSession(uint64_t session);
  void Reap();
  void CheckCounts();
  bool Owns(const Caller& caller, uint64_t id) const {
    auto it = live_.find(id);
    return it != live_.end() && it->second.owner == caller.client_id;
  }

  FuzzedDataProvider& in_;
  EnvRegistry registry_;
  RequestRunner runner_;
  std::map<uint64_t, LiveVector> live_;
  std::vector<uint64_t> handles_;  // every handle handed out, closed ones too
  std::vector<SeenStart> seen_starts_;
  int renders_ = 0;
};

Caller Harness::PickCaller() {
  Caller caller;
  caller.client_id = kClients[in_.ConsumeIntegralInRange<size_t>(0, kClients.size() - 1)];
  caller.session_id = in_.ConsumeIntegralInRange<uint64_t>(0, 2);  // 0: unary
  return caller;
}

uint64_t Harness::PickHandle() {
  const int kind = in_.ConsumeIntegralInRange(0, 7);
  if (kind == 0) return in_.ConsumeIntegral<uint64_t>();
  if (kind == 1 || handles_.empty()) return 0;
  return handles_[in_.ConsumeIntegralInRange<size_t>(0, handles_.size() - 1)];
}

void FillOptions(FuzzedDataProvider& in, v1::EnvOptions* o) {
  o->set_continuous(in.ConsumeBool());
  o->set_enable_wind(in.ConsumeBool());
  if (in.ConsumeBool()) o->set_gravity(fuzz::PickDouble(in, -10.0));
  if (in.ConsumeBool()) o->set_wind_power(fuzz::PickDouble(in, 15.0));
  if (in.ConsumeBool()) o->set_turbulence_power(fuzz::PickDouble(in, 1.5));
  // Short episodes so truncation and autoreset happen within an input.
  if (in.ConsumeBool()) o->set_max_episode_steps(in.ConsumeIntegralInRange(-2, 12));
  o->set_render(in.ConsumeIntegralInRange(0, 7) == 0);
}

void Harness::FillStep(uint64_t id, v1::StepRequest* step) {
  step->set_vector_id(id);
  auto it = live_.find(id);
  const int n = it != live_.end() ? it->second.num_envs : in_.ConsumeIntegralInRange(0, 8);
  const bool continuous = in_.ConsumeBool();
  const int off_by = in_.ConsumeBool() ? in_.ConsumeIntegralInRange(-1, 1) : 0;
  const int count = (continuous ? 2 * n : n) + off_by;
  for (int i = 0; i < count; ++i) {
    if (continuous) {
      const double usual = in_.ConsumeFloatingPointInRange(-1.5, 1.5);
      step->add_continuous_actions(static_cast<float>(fuzz::PickDouble(in_, usual)));
    } else {
      step->add_discrete_actions(in_.ConsumeBool() ? in_.ConsumeIntegralInRange(-1, 4)
                                                   : in_.ConsumeIntegral<int32_t>());
    }
  }
}

// Resume entries for about num_envs envs: a seen start as it was (zero actions and its first
// observation: a rebuild that succeeds when the spec matches), a seen start altered, or bytes
// made up; then random actions of either kind and an expected observation of 7 to 9 floats.
void Harness::FillResume(v1::MakeRequest* make) {
  const int count = std::max(0, make->num_envs() + in_.ConsumeIntegralInRange(-1, 1));
  for (int i = 0; i < count; ++i) {
    v1::EnvResume* env = make->add_resume();
    const int kind = in_.ConsumeIntegralInRange(0, 3);
    if (kind <= 1 && !seen_starts_.empty()) {
      const SeenStart& seen =
          seen_starts_[in_.ConsumeIntegralInRange<size_t>(0, seen_starts_.size() - 1)];
      env->set_episode_start(seen.state);
      if (kind == 0) {
        env->mutable_expected_observation()->Add(seen.first_observation.begin(),
                                                 seen.first_observation.end());
        continue;
      }
      std::string* bytes = env->mutable_episode_start();
      (*bytes)[in_.ConsumeIntegralInRange<size_t>(0, bytes->size() - 1)] ^=
          static_cast<char>(in_.ConsumeIntegralInRange(1, 255));
    } else {
      env->set_episode_start(in_.ConsumeRandomLengthString(60));
    }
    const int steps = in_.ConsumeIntegralInRange(0, 14);
    const bool continuous = in_.ConsumeBool();
    for (int t = 0; t < steps; ++t) {
      if (continuous) {
        env->add_continuous_actions(static_cast<float>(fuzz::PickDouble(in_, 0.5)));
        if (in_.ConsumeIntegralInRange(0, 15) != 0) env->add_continuous_actions(0.0f);
      } else {
        env->add_discrete_actions(in_.ConsumeIntegralInRange(-1, 4));
      }
    }
    const int floats = in_.ConsumeIntegralInRange(7, 9);
    for (int k = 0; k < floats; ++k) {
      env->add_expected_observation(in_.ConsumeFloatingPointInRange(-1.0f, 1.0f));
    }
  }
}

void Harness::RememberStarts(const v1::ResetResponse& reset) {
  for (const v1::EpisodeStart& start : reset.episode_starts()) {
    if (seen_starts_.size() >= kMaxSeenStarts) seen_starts_.erase(seen_starts_.begin());
    const auto row = reset.observations().begin() + start.env_index() * kObservationSize;
    seen_starts_.push_back({start.state(), std::vector<float>(row, row + kObservationSize)});
  }
}

v1::SessionRequest Harness::MakeRequest() {
  v1::SessionRequest r;
  switch (in_.ConsumeIntegralInRange(0, 9)) {
    case 0:
      r.mutable_get_spec();
      break;
    case 1:
    case 2: {
      v1::MakeRequest* make = r.mutable_make();
      FillOptions(in_, make->mutable_options());
      make->set_num_envs(in_.ConsumeIntegralInRange(-1, 9));
      if (in_.ConsumeBool()) make->set_seed(in_.ConsumeIntegral<uint64_t>());
      make->set_autoreset_mode(static_cast<v1::AutoresetMode>(in_.ConsumeIntegralInRange(-1, 3)));
      make->set_journal(in_.ConsumeBool());
      if (in_.ConsumeIntegralInRange(0, 2) == 0) FillResume(make);
      break;
    }
    case 3: {
      v1::ResetRequest* reset = r.mutable_reset();
      reset->set_vector_id(PickHandle());
      if (in_.ConsumeBool()) reset->set_seed(in_.ConsumeIntegral<uint64_t>());
      const int seeds = in_.ConsumeIntegralInRange(-6, 9);
      for (int i = 0; i < seeds; ++i) reset->add_seeds(in_.ConsumeIntegral<uint64_t>());
      const int mask = in_.ConsumeIntegralInRange(-6, 9);
      for (int i = 0; i < mask; ++i) reset->add_mask(in_.ConsumeBool());
      break;
    }
    case 4:
    case 5:
    case 6:
      FillStep(PickHandle(), r.mutable_step());
      break;
    case 7:
      r.mutable_close()->set_vector_id(PickHandle());
      break;
    case 8: {
      v1::RenderRequest* render = r.mutable_render();
      render->set_vector_id(PickHandle());
      render->set_env_index(in_.ConsumeIntegralInRange(-1, 8));
      render->set_format(static_cast<v1::ImageFormat>(in_.ConsumeIntegralInRange(-1, 2)));
      break;
    }
    default: {
      // Whatever a client can put on the wire; a known handle is patched in half the time.
      const std::string bytes = in_.ConsumeRandomLengthString(200);
      if (!r.ParseFromString(bytes)) r.Clear();
      if (in_.ConsumeBool() && !handles_.empty()) {
        const uint64_t id = PickHandle();
        if (r.has_reset()) r.mutable_reset()->set_vector_id(id);
        if (r.has_step()) r.mutable_step()->set_vector_id(id);
        if (r.has_close()) r.mutable_close()->set_vector_id(id);
        if (r.has_render()) r.mutable_render()->set_vector_id(id);
      }
      if (r.has_make() && r.make().options().render())
        r.mutable_make()->mutable_options()->set_render(false);
    }
  }
  if (r.has_render() && renders_ >= kMaxRenders) r.mutable_render()->set_vector_id(0);
  return r;
}

// Runs one request as SessionReactor::Dispatch does and waits for its completion.
Status Harness::Dispatch(const Caller& caller, const v1::SessionRequest& request,
                         v1::SessionResponse* reply) {
  Waiter waiter;
  switch (request.request_case()) {
    case v1::SessionRequest::kGetSpec:
      runner_.GetSpec(reply->mutable_spec());
      return Status::Ok();
    case v1::SessionRequest::kMake:
      runner_.Make(caller, request.make(), reply->mutable_make(), waiter.completion());
      break;
    case v1::SessionRequest::kClose:
      return runner_.Close(caller, request.close());
    case v1::SessionRequest::kReset:
      runner_.Reset(caller, request.reset(), reply->mutable_reset(), waiter.completion());
      break;
    case v1::SessionRequest::kStep:
      runner_.Step(caller, request.step(), reply->mutable_step(), waiter.completion());
      break;
    case v1::SessionRequest::kRender:
      ++renders_;
      runner_.Render(caller, request.render(), reply->mutable_render(), waiter.completion());
      break;
    case v1::SessionRequest::REQUEST_NOT_SET:
      return Status::InvalidArgument("empty SessionRequest");
  }
  const Status status = waiter.Wait();
  DrainPool();  // a second completion, if any, would have happened by now
  FUZZ_CHECK(waiter.calls() == 1, "request completed %d times", waiter.calls());
  return status;
}

// Journaled vectors: entries in increasing env order, within range; others: none.
template <typename Reply>
void CheckEpisodeStarts(const Reply& reply, int n, bool journal) {
  if (!journal) {
    FUZZ_CHECK(reply.episode_starts_size() == 0, "episode starts on an unjournaled vector");
    return;
  }
  int previous = -1;
  for (const v1::EpisodeStart& start : reply.episode_starts()) {
    FUZZ_CHECK(start.env_index() > previous && start.env_index() < n,
               "episode start of env %d after %d in a vector of %d", start.env_index(), previous,
               n);
    FUZZ_CHECK(!start.state().empty(), "empty episode start");
    previous = start.env_index();
  }
}

void CheckStep(const v1::StepResponse& step, int n) {
  FUZZ_CHECK(step.observations_size() == n * kObservationSize && step.rewards_size() == n &&
                 step.terminated_size() == n && step.truncated_size() == n,
             "step reply sizes %d/%d/%d/%d for %d envs", step.observations_size(),
             step.rewards_size(), step.terminated_size(), step.truncated_size(), n);
  FUZZ_CHECK(fuzz::AllFinite(step.observations()), "non-finite observation");
  FUZZ_CHECK(fuzz::AllFinite(step.rewards()), "non-finite reward");
  int finals = 0;
  for (int i = 0; i < step.has_final_observation_size(); ++i) {
    const bool ended = step.terminated(i) || step.truncated(i);
    FUZZ_CHECK(step.has_final_observation(i) == ended, "env %d: final flag without an end", i);
    finals += ended;
  }
  FUZZ_CHECK(step.final_observations_size() == finals * kObservationSize,
             "%d final observations for %d ends", step.final_observations_size(), finals);
}

void Harness::CheckReply(const Caller& caller, const v1::SessionRequest& request,
                         const v1::SessionResponse& reply, const Status& status) {
  CheckError(status);
  uint64_t id = 0;
  if (request.has_reset()) id = request.reset().vector_id();
  if (request.has_step()) id = request.step().vector_id();
  if (request.has_close()) id = request.close().vector_id();
  if (request.has_render()) id = request.render().vector_id();
  const bool targets_vector =
      request.has_reset() || request.has_step() || request.has_close() || request.has_render();
  if (targets_vector && !Owns(caller, id)) {
    FUZZ_CHECK(status.code() == StatusCode::kNotFound, "foreign/unknown handle gave %d: %s",
               static_cast<int>(status.code()), status.message().c_str());
  }
  if (!status.ok()) return;
  if (request.has_make()) {
    const v1::MakeResponse& made = reply.make();
    FUZZ_CHECK(made.num_envs() == request.make().num_envs(), "made %d envs, asked %d",
               made.num_envs(), request.make().num_envs());
    FUZZ_CHECK(made.lease_timeout_seconds() ==
                   (caller.session_id == 0 ? kLimits.lease_timeout_seconds : 0.0),
               "lease %g for session %llu", made.lease_timeout_seconds(),
               static_cast<unsigned long long>(caller.session_id));
    FUZZ_CHECK(live_.count(made.vector_id()) == 0, "handle handed out twice");
    live_[made.vector_id()] = {std::string(caller.client_id), caller.session_id, made.num_envs(),
                               request.make().journal() || request.make().resume_size() > 0};
    handles_.push_back(made.vector_id());
  } else if (request.has_close()) {
    live_.erase(id);
  } else if (request.has_reset()) {
    const int n = live_.at(id).num_envs;
    FUZZ_CHECK(reply.reset().observations_size() == n * kObservationSize, "reset reply size");
    FUZZ_CHECK(fuzz::AllFinite(reply.reset().observations()), "non-finite observation");
    CheckEpisodeStarts(reply.reset(), n, live_.at(id).journal);
    RememberStarts(reply.reset());
  } else if (request.has_step()) {
    CheckStep(reply.step(), live_.at(id).num_envs);
    CheckEpisodeStarts(reply.step(), live_.at(id).num_envs, live_.at(id).journal);
  } else if (request.has_render()) {
    FUZZ_CHECK(
        reply.render().width() > 0 && reply.render().height() > 0 && !reply.render().data().empty(),
        "empty frame");
  }
}

// Two or three requests on one vector without waiting in between, as unary clients may send
// them: each completes once; overlapping ones are ABORTED, and a Close either wins or not.
void Harness::Overlapping(const Caller& unary_caller) {
  const Caller caller{unary_caller.client_id, 0};
  const uint64_t id = PickHandle();
  const int count = in_.ConsumeIntegralInRange(2, 3);
  std::vector<v1::StepRequest> steps(count);
  std::vector<v1::StepResponse> replies(count);
  std::vector<Waiter> waiters(count);
  for (int i = 0; i < count; ++i) FillStep(id, &steps[i]);
  const bool close_between = in_.ConsumeBool();
  Status closed = Status::Aborted("not tried");
  for (int i = 0; i < count; ++i) {
    runner_.Step(caller, steps[i], &replies[i], waiters[i].completion());
    if (i == 0 && close_between) {
      v1::CloseRequest close;
      close.set_vector_id(id);
      closed = runner_.Close(caller, close);
      CheckError(closed);
    }
  }
  const bool owned = Owns(caller, id);
  for (int i = 0; i < count; ++i) {
    const Status status = waiters[i].Wait();
    CheckError(status);
    if (!owned) FUZZ_CHECK(status.code() == StatusCode::kNotFound, "foreign handle stepped");
    if (status.ok()) CheckStep(replies[i], live_.at(id).num_envs);
  }
  DrainPool();
  for (Waiter& w : waiters) FUZZ_CHECK(w.calls() == 1, "request completed %d times", w.calls());
  if (close_between && closed.ok()) live_.erase(id);
}

void Harness::EndSession(uint64_t session) {
  runner_.CloseSession(session);
  std::erase_if(live_, [session](const auto& entry) { return entry.second.session == session; });
}

// The reaper at the current time reclaims nothing (the lease is minutes); far in the future
// it reclaims exactly the vectors made by unary Make.
void Harness::Reap() {
  const bool later = in_.ConsumeBool();
  const auto now =
      EnvRegistry::Clock::now() + (later ? std::chrono::hours(1) : std::chrono::hours(0));
  int leased = 0;
  for (const auto& [id, v] : live_) leased += v.session == 0 ? v.num_envs : 0;
  const int reclaimed = registry_.ReapExpired(now);
  FUZZ_CHECK(reclaimed == (later ? leased : 0), "reaper reclaimed %d envs, %d leased", reclaimed,
             leased);
  if (later) std::erase_if(live_, [](const auto& entry) { return entry.second.session == 0; });
}

void Harness::CheckCounts() {
  int expected = 0;
  std::map<std::string, int> per_client;
  for (const auto& [id, v] : live_) {
    expected += v.num_envs;
    per_client[v.owner] += v.num_envs;
  }
  FUZZ_CHECK(registry_.envs_live() == expected, "registry holds %d envs, expected %d",
             registry_.envs_live(), expected);
  FUZZ_CHECK(expected <= kLimits.max_envs_total, "over capacity: %d", expected);
  for (const auto& [client, n] : per_client) {
    FUZZ_CHECK(n <= kLimits.max_envs_per_client, "%s over quota: %d", client.c_str(), n);
  }
}

void Harness::RunOne() {
  const Caller caller = PickCaller();
  switch (in_.ConsumeIntegralInRange(0, 15)) {
    case 0:
      EndSession(in_.ConsumeIntegralInRange<uint64_t>(1, 2));
      break;
    case 1:
      Reap();
      break;
    case 2:
      Overlapping(caller);
      break;
    default: {
      const v1::SessionRequest request = MakeRequest();
      v1::SessionResponse reply;
      const Status status = Dispatch(caller, request, &reply);
      CheckReply(caller, request, reply, status);
    }
  }
  CheckCounts();
}

}  // namespace
}  // namespace lander::server

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::warn);  // the reaper's info lines would drown the output
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  lander::server::Harness harness(&in);
  harness.Run();
  return 0;
}
