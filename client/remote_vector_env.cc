// Copyright 2026 The Lunar Lander Service Authors.

#include "client/remote_vector_env.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "client/wire.h"

namespace lander {
namespace {

constexpr std::chrono::milliseconds kFirstBackoff(50);
constexpr std::chrono::milliseconds kMaxBackoff(1000);
// A draining server is asked to let go at most this often while no other replica takes us.
constexpr std::chrono::milliseconds kMoveInterval(200);

// Makes the vector of `request` on `session`; its id in *id.
Status MakeOn(Session* session, const v1::SessionRequest& request, int num_envs, uint64_t* id) {
  LANDER_RETURN_IF_ERROR(session->Send(request));
  v1::SessionResponse response;
  LANDER_RETURN_IF_ERROR(session->Receive(&response));
  if (!response.has_make()) {
    return Status::Internal("server answered a make request with response case " +
                            std::to_string(response.response_case()));
  }
  if (response.make().num_envs() != num_envs) {
    return Status::Internal("server made " + std::to_string(response.make().num_envs()) +
                            " envs, asked for " + std::to_string(num_envs));
  }
  *id = response.make().vector_id();
  return Status::Ok();
}

void SetVectorId(uint64_t id, v1::SessionRequest* request) {
  if (request->has_step()) request->mutable_step()->set_vector_id(id);
  if (request->has_reset()) request->mutable_reset()->set_vector_id(id);
}

Status WithReason(const Status& cause, const std::string& reason) {
  return Status(cause.code(), cause.message() + "; " + reason);
}

}  // namespace

RemoteVectorEnv::RemoteVectorEnv(std::shared_ptr<grpc::Channel> channel, const VectorEnvSpec& spec,
                                 const ResumeOptions& resume)
    : channel_(std::move(channel)), resume_(resume), spec_(spec) {
  if (resume_.enabled) journal_.emplace(spec_);
}

Status RemoteVectorEnv::Create(const std::shared_ptr<grpc::Channel>& channel,
                               const VectorEnvSpec& spec, std::unique_ptr<RemoteVectorEnv>* out) {
  return Create(channel, spec, ResumeOptions{}, out);
}

Status RemoteVectorEnv::Create(const std::shared_ptr<grpc::Channel>& channel,
                               const VectorEnvSpec& spec, const ResumeOptions& resume,
                               std::unique_ptr<RemoteVectorEnv>* out) {
  auto env = std::make_unique<RemoteVectorEnv>(channel, spec, resume);
  Status s = env->Rebuild(0);
  if (!s.ok() && resume.enabled && resume.reconnect && s.code() == StatusCode::kUnavailable) {
    s = env->Recover(s, /*first_attempt=*/1, /*count=*/false);
  }
  if (!s.ok()) return s;
  *out = std::move(env);
  return Status::Ok();
}

RemoteVectorEnv::~RemoteVectorEnv() { (void)Close(); }

bool RemoteVectorEnv::ShouldRebuild(const Status& status) const {
  return resume_.enabled && !closed_ && status.code() == StatusCode::kUnavailable;
}

Status RemoteVectorEnv::CheckUsable(bool needs_idle) {
  if (closed_) return Status::FailedPrecondition("RemoteVectorEnv is closed; make a new one");
  if (needs_idle && pending() > 0) {
    return Status::FailedPrecondition(std::to_string(pending()) +
                                      " pipelined request(s) pending: Receive their results "
                                      "before a blocking Reset or Step");
  }
  if (session_->stream_status().ok()) return Status::Ok();
  const Status stream = session_->stream_status();  // a copy: Recover replaces the session
  if (!ShouldRebuild(stream)) return stream;
  const Status s = Recover(stream, 0, /*count=*/true);  // e.g. a Render met the fault
  DropIfBroken();
  return s;
}

v1::SessionRequest& RemoteVectorEnv::NextSlot() {
  if (inflight_count_ == inflight_.size()) {
    std::rotate(inflight_.begin(), inflight_.begin() + static_cast<ptrdiff_t>(inflight_head_),
                inflight_.end());
    inflight_head_ = 0;
    inflight_.emplace_back();
  }
  return inflight_[(inflight_head_ + inflight_count_) % inflight_.size()];
}

Status RemoteVectorEnv::Dispatch(bool last_of_burst) {
  const v1::SessionRequest& request = NextSlot();
  Status s = session_->Send(request, last_of_burst);
  if (s.ok()) {
    ++inflight_count_;
    return s;
  }
  if (ShouldRebuild(s)) {
    ++inflight_count_;  // re-sent by the rebuild with the others
    s = Recover(s, 0, /*count=*/true);
  }
  DropIfBroken();
  return s;
}

void RemoteVectorEnv::DropIfBroken() {
  // The requests of a broken stream are lost with it, as Session::pending() says.
  if (!session_->stream_status().ok()) inflight_count_ = 0;
}

Status RemoteVectorEnv::SendReset(const ResetArgs& args, bool last_of_burst) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  wire::ToProto(vector_id_, args, NextSlot().mutable_reset());
  return Dispatch(last_of_burst);
}

Status RemoteVectorEnv::SendStepDiscrete(std::span<const int32_t> actions, bool last_of_burst) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  v1::StepRequest* step = NextSlot().mutable_step();
  step->set_vector_id(vector_id_);
  wire::SetDiscreteActions(actions, step);
  return Dispatch(last_of_burst);
}

Status RemoteVectorEnv::SendStepContinuous(std::span<const float> actions, bool last_of_burst) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  v1::StepRequest* step = NextSlot().mutable_step();
  step->set_vector_id(vector_id_);
  wire::SetContinuousActions(actions, step);
  return Dispatch(last_of_burst);
}

Status RemoteVectorEnv::Record(const v1::SessionRequest& sent) {
  if (!journal_.has_value()) return Status::Ok();
  if (response_.has_step() && sent.has_step()) {
    return journal_->RecordStep(sent.step(), response_.step());
  }
  if (response_.has_reset()) return journal_->RecordReset(response_.reset());
  return Status::Ok();
}

Status RemoteVectorEnv::ReceiveReply() {
  if (inflight_count_ == 0) {
    return Status::FailedPrecondition("Receive called with no request pending on the session");
  }
  Status s = session_->Receive(&response_);
  while (!s.ok() && ShouldRebuild(s)) {
    const Status recovered = Recover(s, 0, /*count=*/true);
    if (!recovered.ok()) {
      DropIfBroken();
      return recovered;
    }
    s = session_->Receive(&response_);
  }
  if (!session_->stream_status().ok()) {
    DropIfBroken();
    return s;
  }
  if (s.ok()) s = Record(inflight_[inflight_head_]);
  inflight_head_ = (inflight_head_ + 1) % inflight_.size();
  --inflight_count_;
  if (response_.draining()) draining_ = true;
  return s;
}

Status RemoteVectorEnv::Receive(VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/false));
  LANDER_RETURN_IF_ERROR(ReceiveReply());
  Status s;
  switch (response_.response_case()) {
    case v1::SessionResponse::kStep:
      s = wire::FromProto(response_.step(), spec_.num_envs, out);
      break;
    case v1::SessionResponse::kReset:
      s = wire::FromProto(response_.reset(), spec_.num_envs, out);
      break;
    default:
      return Status::Internal("expected a reset or step reply, got response case " +
                              std::to_string(response_.response_case()));
  }
  if (draining_ && pending() == 0) MaybeMove();
  return s;
}

Status RemoteVectorEnv::Rebuild(int attempt) {
  std::shared_ptr<grpc::Channel> channel =
      resume_.reconnect ? resume_.reconnect(attempt) : channel_;
  std::unique_ptr<Session> session = Session::Open(channel, resume_.reply_timeout);
  v1::SessionRequest request;
  v1::MakeRequest* make = request.mutable_make();
  wire::ToProto(spec_, make);
  if (journal_.has_value()) {
    make->set_journal(true);
    if (journal_->touched()) journal_->FillResume(make);
  }
  uint64_t id = 0;
  Status s = MakeOn(session.get(), request, spec_.num_envs, &id);
  for (size_t k = 0; s.ok() && k < inflight_count_; ++k) {
    v1::SessionRequest& pending = inflight_[(inflight_head_ + k) % inflight_.size()];
    SetVectorId(id, &pending);
    s = session->Send(pending, /*last_of_burst=*/k + 1 == inflight_count_);
  }
  if (!s.ok()) {
    session->Abandon();
    return s;
  }
  if (session_ != nullptr) session_->Abandon();
  session_ = std::move(session);
  vector_id_ = id;
  peer_ = session_->peer();
  draining_ = false;
  return Status::Ok();
}

Status RemoteVectorEnv::Recover(const Status& cause, int first_attempt, bool count) {
  if (journal_.has_value() && journal_->touched() && !journal_->CanResume()) {
    if (count && resume_.counters) ++resume_.counters->failures;
    return WithReason(cause, "cannot rebuild the envs: " + journal_->WhyNotResumable());
  }
  const Clock::time_point start = Clock::now();
  const int64_t replayed = journal_.has_value() ? journal_->replay_steps() : 0;
  std::chrono::milliseconds backoff = kFirstBackoff;
  for (int attempt = first_attempt;; ++attempt) {
    const Status s = Rebuild(attempt);
    if (s.ok()) {
      if (count) CountRebuild(start, replayed, /*move=*/false);
      return s;
    }
    const bool transient = s.code() == StatusCode::kUnavailable;
    if (!transient || Clock::now() + backoff - start > resume_.timeout) {
      if (count && resume_.counters) ++resume_.counters->failures;
      return WithReason(cause, std::string(transient ? "gave up rebuilding the envs after "
                                                     : "the rebuild was refused after ") +
                                   std::to_string(attempt - first_attempt + 1) +
                                   " attempt(s): " + s.ToString());
    }
    std::this_thread::sleep_for(backoff);
    backoff = std::min(backoff * 2, kMaxBackoff);
  }
}

void RemoteVectorEnv::MaybeMove() {
  if (!journal_.has_value() || !journal_->CanResume() || Clock::now() < next_move_) return;
  const Clock::time_point start = Clock::now();
  const int64_t replayed = journal_->replay_steps();
  // Attempt 0 is the channel we are on: begin past it. The old session stays on failure.
  if (Rebuild(1 + move_attempts_++).ok()) {
    CountRebuild(start, replayed, /*move=*/true);
    return;
  }
  next_move_ = Clock::now() + kMoveInterval;
}

void RemoteVectorEnv::CountRebuild(Clock::time_point since, int64_t replayed, bool move) {
  ++rebuilds_;
  if (!resume_.counters) return;
  RecoveryCounters& c = *resume_.counters;
  ++c.rebuilds;
  if (move) ++c.moves;
  c.replayed_steps += replayed;
  c.rebuild_micros +=
      std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - since).count();
}

Status RemoteVectorEnv::Reset(const ResetArgs& args, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  LANDER_RETURN_IF_ERROR(SendReset(args));
  return Receive(out);
}

Status RemoteVectorEnv::StepDiscrete(std::span<const int32_t> actions, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  LANDER_RETURN_IF_ERROR(SendStepDiscrete(actions));
  return Receive(out);
}

Status RemoteVectorEnv::StepContinuous(std::span<const float> actions, VectorStep* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  LANDER_RETURN_IF_ERROR(SendStepContinuous(actions));
  return Receive(out);
}

Status RemoteVectorEnv::Render(int env_index, v1::ImageFormat format, v1::RenderResponse* out) {
  LANDER_RETURN_IF_ERROR(CheckUsable(/*needs_idle=*/true));
  v1::RenderRequest* render = request_.mutable_render();
  render->set_vector_id(vector_id_);
  render->set_env_index(env_index);
  render->set_format(format);
  LANDER_RETURN_IF_ERROR(session_->Send(request_));
  LANDER_RETURN_IF_ERROR(session_->Receive(&response_));
  if (!response_.has_render()) {
    return Status::Internal("expected a render reply, got response case " +
                            std::to_string(response_.response_case()));
  }
  out->Swap(response_.mutable_render());
  return Status::Ok();
}

Status RemoteVectorEnv::Close() {
  if (closed_ || session_ == nullptr) {  // nullptr: Create failed
    closed_ = true;
    return Status::Ok();
  }
  closed_ = true;
  if (!session_->stream_status().ok()) return session_->stream_status();
  // Pending replies are read (and dropped) so that the close reply is the one we wait for.
  while (session_->pending() > 0) {
    (void)session_->Receive(&response_);
    if (!session_->stream_status().ok()) return session_->stream_status();
  }
  inflight_count_ = 0;
  request_.mutable_close()->set_vector_id(vector_id_);
  Status status = session_->Send(request_);
  if (status.ok()) status = session_->Receive(&response_);
  const Status finished = session_->Finish();
  return status.ok() ? finished : status;
}

}  // namespace lander
