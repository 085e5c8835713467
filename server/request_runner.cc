// Copyright 2026 The Lunar Lander Service Authors.

#include "server/request_runner.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "server/proto_convert.h"
#include "server/render_frame.h"
#include "server/resume.h"
#include "server/sim/local_vector_env.h"

namespace lander::server {

namespace {

// The pool queue of a client. Two ids that hash alike share a queue, and so a turn.
WorkerPool::QueueKey QueueKeyOf(std::string_view client_id) {
  return std::hash<std::string_view>{}(client_id);
}

}  // namespace

RequestRunner::RequestRunner(const ServerLimits& limits, EnvRegistry* registry, WorkerPool* pool,
                             ServerMetrics* metrics, const Scheduling& scheduling)
    : limits_(limits),
      scheduling_(scheduling),
      registry_(registry),
      pool_(pool),
      metrics_(metrics) {
  registry_->SetDisposer([pool](std::shared_ptr<Vector> vector) {
    pool->Submit([vector = std::move(vector)]() mutable { vector.reset(); });
  });
}

void RequestRunner::GetSpec(v1::Spec* spec) const { FillSpec(limits_, spec); }

void RequestRunner::Make(const Caller& caller, const v1::MakeRequest& request,
                         v1::MakeResponse* response, Completion* completion) {
  if (draining()) {
    if (metrics_ != nullptr && request.resume_size() > 0) {
      metrics_->RecordRebuild(RebuildResult::kRefused, 0, 0.0);
    }
    completion->OnComplete(Status::Unavailable(
        "draining: this server is shutting down; make the vector on another replica"));
    return;
  }
  if (request.resume_size() > 0) {
    StartRebuild(caller, request, response, completion);
    return;
  }
  completion->OnComplete(MakeNow(caller, request, response, nullptr));
}

Status RequestRunner::MakeNow(const Caller& caller, const v1::MakeRequest& request,
                              v1::MakeResponse* response, std::shared_ptr<Vector>* made) {
  VectorEnvSpec spec;
  LANDER_RETURN_IF_ERROR(ToVectorEnvSpec(request, &spec));
  std::shared_ptr<Vector> vector;
  LANDER_RETURN_IF_ERROR(
      registry_->Create(caller.client_id, caller.session_id, spec, &vector, caller.max_envs));
  vector->journal = request.journal() || request.resume_size() > 0;
  vector->spec_fingerprint = SpecFingerprint(spec);
  response->set_vector_id(vector->id);
  response->set_num_envs(spec.num_envs);
  const bool leased = caller.session_id == 0 && limits_.lease_timeout_seconds > 0;
  response->set_lease_timeout_seconds(leased ? limits_.lease_timeout_seconds : 0.0);
  if (made == nullptr) return Status::Ok();
  // Nobody else knows the handle yet; holding it keeps the reaper off during the replay.
  return registry_->Acquire(caller.client_id, vector->id, made);
}

Status RequestRunner::Close(const Caller& caller, const v1::CloseRequest& request) {
  return registry_->Close(caller.client_id, request.vector_id());
}

void RequestRunner::CloseSession(uint64_t session_id) { registry_->CloseSession(session_id); }

void RequestRunner::Reset(const Caller& caller, const v1::ResetRequest& request,
                          v1::ResetResponse* response, Completion* completion) {
  std::shared_ptr<Vector> held = AcquireOrComplete(caller, request.vector_id(), completion);
  if (held == nullptr) return;
  Vector* vector = held.get();
  Status status = ToResetArgs(request, &vector->reset_args);
  if (status.ok()) status = vector->batch->PrepareReset(vector->reset_args);
  if (!HoldOrRefuse(std::move(held), status, response, completion)) return;
  RunBatch(
      caller, vector,
      [vector](int begin, int end) { vector->batch->ResetRange(begin, end, &vector->result); },
      [this, vector] { FinishReset(vector); });
}

void RequestRunner::FinishReset(Vector* vector) {
  auto* response = static_cast<v1::ResetResponse*>(vector->response);
  ToResetResponse(vector->result, response);
  CopyEpisodeStarts(*vector, response->mutable_episode_starts());
  if (metrics_ != nullptr) {
    const auto& mask = vector->reset_args.mask;
    int count = vector->batch->num_envs();
    if (!mask.empty()) {
      count = 0;
      for (uint8_t m : mask) count += m != 0;
    }
    metrics_->RecordResets(count);
  }
  EndRequest(vector, Status::Ok());
}

bool RequestRunner::HoldOrRefuse(std::shared_ptr<Vector> held, const Status& status,
                                 google::protobuf::Message* response, Completion* completion) {
  Vector* vector = held.get();
  if (!status.ok()) {
    registry_->Release(vector);
    completion->OnComplete(status);
    return false;
  }
  vector->completion = completion;
  vector->response = response;
  vector->self = std::move(held);
  return true;
}

std::shared_ptr<Vector> RequestRunner::AcquireOrComplete(const Caller& caller, uint64_t vector_id,
                                                         Completion* completion) {
  std::shared_ptr<Vector> held;
  const Status status = registry_->Acquire(caller.client_id, vector_id, &held);
  if (!status.ok()) {
    completion->OnComplete(status);
    return nullptr;
  }
  return held;
}

void RequestRunner::Step(const Caller& caller, const v1::StepRequest& request,
                         v1::StepResponse* response, Completion* completion) {
  std::shared_ptr<Vector> held = AcquireOrComplete(caller, request.vector_id(), completion);
  if (held == nullptr) return;
  Vector* vector = held.get();
  Status status;
  if (request.discrete_actions_size() > 0 && request.continuous_actions_size() > 0) {
    status = Status::InvalidArgument(
        "send either discrete_actions or continuous_actions, not both (this vector is " +
        std::string(vector->batch->spec().options.continuous ? "continuous" : "discrete") + ")");
  } else if (request.continuous_actions_size() > 0) {
    status = vector->batch->PrepareStepContinuous(std::span<const float>(
        request.continuous_actions().data(), request.continuous_actions_size()));
  } else {
    status = vector->batch->PrepareStepDiscrete(std::span<const int32_t>(
        request.discrete_actions().data(), request.discrete_actions_size()));
  }
  if (!HoldOrRefuse(std::move(held), status, response, completion)) return;
  RunBatch(
      caller, vector,
      [vector](int begin, int end) {
        vector->batch->StepRange(begin, end, &vector->result, &vector->ends);
      },
      [this, vector] { FinishStep(vector); });
}

void RequestRunner::FinishStep(Vector* vector) {
  auto* response = static_cast<v1::StepResponse*>(vector->response);
  ToStepResponse(vector->result, vector->batch->spec().autoreset, response);
  CopyEpisodeStarts(*vector, response->mutable_episode_starts());
  if (metrics_ != nullptr) {
    metrics_->RecordStepBatch(vector->batch->num_envs());
    for (const EpisodeEnd& end : vector->ends) {
      if (end.outcome != EpisodeOutcome::kNone) metrics_->RecordEpisodeEnd(end);
    }
  }
  EndRequest(vector, Status::Ok());
}

void RequestRunner::Render(const Caller& caller, const v1::RenderRequest& request,
                           v1::RenderResponse* response, Completion* completion) {
  std::shared_ptr<Vector> held = AcquireOrComplete(caller, request.vector_id(), completion);
  if (held == nullptr) return;
  Vector* vector = held.get();
  Status status;
  const int n = vector->batch->num_envs();
  if (!vector->batch->spec().options.render) {
    status = Status::FailedPrecondition(
        "vector " + std::to_string(request.vector_id()) +
        " was made without options.render = true; make a vector with render = true to get "
        "frames (it also simulates the engine particles the frames show)");
  } else if (request.env_index() < 0 || request.env_index() >= n) {
    status = Status::InvalidArgument("env_index = " + std::to_string(request.env_index()) +
                                     " is outside this vector's envs 0.." + std::to_string(n - 1));
  } else if (!v1::ImageFormat_IsValid(request.format())) {
    status = Status::InvalidArgument("format = " + std::to_string(request.format()) +
                                     " is not a known image format: use PNG (0) or RGB (1)");
  }
  if (!HoldOrRefuse(std::move(held), status, response, completion)) return;
  const int env_index = request.env_index();
  const v1::ImageFormat format = request.format();
  pool_->Submit(QueueKeyOf(caller.client_id), [this, vector, env_index, format] {
    EndRequest(vector, RenderFrame(vector->batch.get(), env_index, format,
                                   static_cast<v1::RenderResponse*>(vector->response)));
  });
}

void RequestRunner::CopyEpisodeStarts(const Vector& vector,
                                      google::protobuf::RepeatedPtrField<v1::EpisodeStart>* out) {
  out->Clear();  // keeps the cleared entries for reuse
  if (!vector.journal) return;
  const EnvBatch& batch = *vector.batch;
  for (int i = 0; i < batch.num_envs(); ++i) {
    if (!batch.episode_began(i)) continue;
    v1::EpisodeStart* start = out->Add();
    start->set_env_index(i);
    EncodeEpisodeStart({batch.episode_start(i), vector.spec_fingerprint}, start->mutable_state());
  }
}

// A Make with resume entries while its replays run. Owned by the pool's tasks.
struct RequestRunner::Rebuild {
  const v1::MakeRequest* request = nullptr;
  std::vector<Pcg64State> starts;
  std::vector<Status> results;  // per env, each written by the task replaying it
  std::chrono::steady_clock::time_point began;
};

void RequestRunner::StartRebuild(const Caller& caller, const v1::MakeRequest& request,
                                 v1::MakeResponse* response, Completion* completion) {
  auto rebuild = std::make_shared<Rebuild>();
  rebuild->request = &request;
  rebuild->began = std::chrono::steady_clock::now();
  VectorEnvSpec spec;
  Status status = ToVectorEnvSpec(request, &spec);
  if (status.ok()) status = ValidateResume(spec, request.resume(), &rebuild->starts);
  std::shared_ptr<Vector> held;
  if (status.ok()) status = MakeNow(caller, request, response, &held);
  if (!status.ok()) {
    if (metrics_ != nullptr) metrics_->RecordRebuild(RebuildResult::kRefused, 0, 0.0);
    completion->OnComplete(status);
    return;
  }
  Vector* vector = held.get();
  HoldOrRefuse(std::move(held), Status::Ok(), response, completion);
  rebuild->results.resize(spec.num_envs);
  // One env per task: a replay is up to an episode of physics, which other clients' tasks
  // interleave with.
  pool_->ParallelFor(
      QueueKeyOf(caller.client_id), spec.num_envs, 1, 1,
      [this, vector, rebuild](int begin, int end) {
        ReplayRange(vector, rebuild.get(), begin, end);
      },
      [this, vector, rebuild] { FinishRebuild(vector, *rebuild); });
}

void RequestRunner::ReplayRange(Vector* vector, Rebuild* rebuild, int begin, int end) {
  for (int i = begin; i < end; ++i) {
    const v1::EnvResume& entry = rebuild->request->resume(i);
    const EnvBatch::ReplayLog log{
        std::span<const int32_t>(entry.discrete_actions().data(), entry.discrete_actions_size()),
        std::span<const float>(entry.continuous_actions().data(), entry.continuous_actions_size())};
    Observation reached;
    Status status = vector->batch->ReplayEnv(i, rebuild->starts[i], log, &reached);
    bool equal = status.ok();
    for (int k = 0; equal && k < kObservationSize; ++k) {
      equal = std::bit_cast<uint32_t>(reached[k]) ==
              std::bit_cast<uint32_t>(entry.expected_observation(k));
    }
    if (status.ok() && !equal) {
      status = Status::FailedPrecondition("env " + std::to_string(i) +
                                          " replayed to another observation than expected");
    }
    rebuild->results[i] = std::move(status);
  }
}

void RequestRunner::FinishRebuild(Vector* vector, const Rebuild& rebuild) {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - rebuild.began).count();
  int replayed = 0;
  for (const v1::EnvResume& entry : rebuild.request->resume()) {
    replayed +=
        entry.discrete_actions_size() + entry.continuous_actions_size() / kContinuousActionSize;
  }
  const auto failed = std::find_if(rebuild.results.begin(), rebuild.results.end(),
                                   [](const Status& s) { return !s.ok(); });
  if (failed == rebuild.results.end()) {
    if (metrics_ != nullptr) metrics_->RecordRebuild(RebuildResult::kOk, replayed, seconds);
    EndRequest(vector, Status::Ok());
    return;
  }
  if (metrics_ != nullptr) metrics_->RecordRebuild(RebuildResult::kDiverged, replayed, seconds);
  // Close before answering, so nothing of the failed rebuild is left when the client hears.
  Completion* completion = std::exchange(vector->completion, nullptr);
  vector->response = nullptr;
  std::shared_ptr<Vector> keep = std::move(vector->self);
  registry_->Release(vector);
  (void)registry_->Close(vector->owner, vector->id);  // NOT_FOUND if its session ended
  completion->OnComplete(
      Status::FailedPrecondition(failed->message() +
                                 ": this replica cannot rebuild the episode (another build or "
                                 "CPU; start new episodes)"));
}

template <typename Body, typename Finish>
void RequestRunner::RunBatch(const Caller& caller, Vector* vector, Body body, Finish finish) {
  const int n = vector->batch->num_envs();
  if (n <= scheduling_.inline_max_envs) {
    body(0, n);
    finish();
    return;
  }
  pool_->ParallelFor(QueueKeyOf(caller.client_id), n, kMinEnvsPerChunk,
                     scheduling_.max_envs_per_task, std::move(body), std::move(finish));
}

void RequestRunner::EndRequest(Vector* vector, const Status& status) {
  Completion* completion = std::exchange(vector->completion, nullptr);
  vector->response = nullptr;
  // Keeps the vector alive past Release even if it was closed meanwhile (session ended).
  std::shared_ptr<Vector> keep = std::move(vector->self);
  registry_->Release(vector);
  completion->OnComplete(status);
}

}  // namespace lander::server
