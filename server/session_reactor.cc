// Copyright 2026 The Lunar Lander Service Authors.

#include "server/session_reactor.h"

#include <spdlog/spdlog.h>

#include <utility>

namespace lander::server {
namespace {

using Clock = std::chrono::steady_clock;

// The method a request asks for; kCount for an empty request.
Method MethodOf(const v1::SessionRequest& request) {
  switch (request.request_case()) {
    case v1::SessionRequest::kGetSpec:
      return Method::kGetSpec;
    case v1::SessionRequest::kMake:
      return Method::kMake;
    case v1::SessionRequest::kReset:
      return Method::kReset;
    case v1::SessionRequest::kStep:
      return Method::kStep;
    case v1::SessionRequest::kClose:
      return Method::kClose;
    case v1::SessionRequest::kRender:
      return Method::kRender;
    case v1::SessionRequest::REQUEST_NOT_SET:
      break;
  }
  return Method::kCount;
}

}  // namespace

SessionReactor::SessionReactor(RequestRunner* runner, ServerMetrics* metrics,
                               ActiveCalls* active_calls, std::string client_id,
                               uint64_t session_id, SessionAuth auth)
    : runner_(runner),
      metrics_(metrics),
      active_calls_(active_calls),
      client_id_(std::move(client_id)),
      session_id_(session_id),
      auth_(std::move(auth)) {
  active_calls_->Begin();
  if (metrics_ != nullptr) metrics_->SessionOpened();
  spdlog::debug("session {} opened by client '{}'", session_id_, client_id_);
  std::lock_guard<std::mutex> lock(mu_);
  StartReadLocked();
}

void SessionReactor::StartReadLocked() {
  reading_ = true;
  StartRead(&request_);
}

v1::SessionResponse* SessionReactor::TakeReplyLocked() {
  if (free_.empty()) {
    replies_.push_back(std::make_unique<v1::SessionResponse>());
    return replies_.back().get();
  }
  v1::SessionResponse* reply = free_.back();
  free_.pop_back();
  return reply;
}

void SessionReactor::OnReadDone(bool ok) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    reading_ = false;
    if (!ok) {
      reads_done_ = true;  // the client half-closed, or the stream broke
      MaybeFinishLocked();
      return;
    }
    if (broken_) {
      MaybeFinishLocked();
      return;
    }
    running_ = true;
    current_ = TakeReplyLocked();
  }
  Dispatch();
}

void SessionReactor::Dispatch() {
  start_ = Clock::now();
  const Caller caller{client_id_, session_id_, auth_.max_envs};
  v1::SessionResponse* reply = current_;
  if (auth_.authorize) {
    const Method method = MethodOf(request_);
    if (Status status = auth_.authorize(method); !status.ok()) {
      method_ = method;
      OnComplete(status);
      return;
    }
  }
  switch (request_.request_case()) {
    case v1::SessionRequest::kGetSpec:
      method_ = Method::kGetSpec;
      runner_->GetSpec(reply->mutable_spec());
      OnComplete(Status::Ok());
      return;
    case v1::SessionRequest::kMake:
      method_ = Method::kMake;
      runner_->Make(caller, request_.make(), reply->mutable_make(), this);
      return;
    case v1::SessionRequest::kReset:
      method_ = Method::kReset;
      runner_->Reset(caller, request_.reset(), reply->mutable_reset(), this);
      return;
    case v1::SessionRequest::kStep:
      method_ = Method::kStep;
      runner_->Step(caller, request_.step(), reply->mutable_step(), this);
      return;
    case v1::SessionRequest::kClose:
      method_ = Method::kClose;
      reply->mutable_close();
      OnComplete(runner_->Close(caller, request_.close()));
      return;
    case v1::SessionRequest::kRender:
      method_ = Method::kRender;
      runner_->Render(caller, request_.render(), reply->mutable_render(), this);
      return;
    case v1::SessionRequest::REQUEST_NOT_SET:
      break;
  }
  method_ = Method::kCount;  // not a method: counted nowhere
  OnComplete(Status::InvalidArgument(
      "empty SessionRequest: set exactly one of get_spec, make, reset, step, close, render"));
}

void SessionReactor::OnComplete(const Status& status) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!status.ok()) {
    v1::Error* error = current_->mutable_error();
    error->set_code(static_cast<int>(status.code()));
    error->set_message(status.message());
  }
  if (metrics_ != nullptr && method_ != Method::kCount) {
    metrics_->RecordRequest(method_, Transport::kSession, status.code(),
                            std::chrono::duration<double>(Clock::now() - start_).count());
  }
  if (runner_->draining()) current_->set_draining(true);
  running_ = false;
  v1::SessionResponse* reply = std::exchange(current_, nullptr);
  if (broken_) {
    free_.push_back(reply);
    MaybeFinishLocked();
    return;
  }
  if (writing_ == nullptr) {
    writing_ = reply;
    StartWrite(writing_);
  } else {
    queued_.push_back(reply);
  }
  if (!reads_done_ && queued_.size() < kMaxQueuedReplies) StartReadLocked();
}

void SessionReactor::OnWriteDone(bool ok) {
  std::lock_guard<std::mutex> lock(mu_);
  free_.push_back(std::exchange(writing_, nullptr));
  if (!ok) {
    broken_ = true;  // the client went away; nothing more can be delivered
    for (v1::SessionResponse* reply : queued_) free_.push_back(reply);
    queued_.clear();
    MaybeFinishLocked();
    return;
  }
  if (!queued_.empty()) {
    writing_ = queued_.front();
    queued_.pop_front();
    StartWrite(writing_);
  }
  if (!reading_ && !running_ && !reads_done_ && !broken_ && queued_.size() < kMaxQueuedReplies) {
    StartReadLocked();
  }
  MaybeFinishLocked();
}

void SessionReactor::OnCancel() {
  std::lock_guard<std::mutex> lock(mu_);
  broken_ = true;
  for (v1::SessionResponse* reply : queued_) free_.push_back(reply);
  queued_.clear();
  MaybeFinishLocked();
}

void SessionReactor::MaybeFinishLocked() {
  if (finished_ || running_ || writing_ != nullptr) return;
  if (broken_) {
    finished_ = true;
    Finish(grpc::Status(grpc::StatusCode::CANCELLED, "session cancelled"));
  } else if (reads_done_ && queued_.empty()) {
    finished_ = true;
    Finish(grpc::Status::OK);
  }
}

void SessionReactor::OnDone() {
  // Let a thread that called Finish leave its critical section before the mutex goes away.
  { std::lock_guard<std::mutex> lock(mu_); }
  if (auth_.on_done) auth_.on_done();
  runner_->CloseSession(session_id_);
  if (metrics_ != nullptr) metrics_->SessionClosed();
  spdlog::debug("session {} of client '{}' ended", session_id_, client_id_);
  ActiveCalls* active_calls = active_calls_;
  delete this;
  active_calls->End();
}

}  // namespace lander::server
