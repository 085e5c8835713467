// Copyright 2026 The Lunar Lander Service Authors.

#include "client/session.h"

#include <string>

#include "client/wire.h"

namespace lander {

Session::Session(const std::shared_ptr<grpc::Channel>& channel)
    : stub_(v1::LanderService::NewStub(channel)) {
  // The initial metadata rides on the first request instead of costing a separate write.
  context_.set_initial_metadata_corked(true);
  stream_ = stub_->Session(&context_);
}

std::unique_ptr<Session> Session::Open(const std::shared_ptr<grpc::Channel>& channel) {
  return std::make_unique<Session>(channel);
}

Session::~Session() { (void)Finish(); }

Status Session::Send(const v1::SessionRequest& request, bool last_of_burst) {
  if (!broken_.ok()) return broken_;
  if (writes_done_) {
    return Status::FailedPrecondition("session stream is already half-closed; open a new one");
  }
  grpc::WriteOptions options;
  if (!last_of_burst) options.set_buffer_hint();
  if (!stream_->Write(request, options)) return Break("sending a request");
  ++pending_;
  return Status::Ok();
}

Status Session::Receive(v1::SessionResponse* response) {
  if (!broken_.ok()) return broken_;
  if (pending_ == 0) {
    return Status::FailedPrecondition("Receive called with no request pending on the session");
  }
  if (!stream_->Read(response)) return Break("waiting for a reply");
  --pending_;
  answered_any_ = true;
  switch (response->response_case()) {
    case v1::SessionResponse::kError:
      return wire::FromProto(response->error());
    case v1::SessionResponse::RESPONSE_NOT_SET:
      return Status::Internal("server sent an empty SessionResponse");
    default:
      return Status::Ok();
  }
}

Status Session::Break(const char* during) {
  // A failed Read or Write means the call is over; Finish returns at once with its status.
  const int unanswered = pending_;
  const grpc::Status status = stream_->Finish();
  finished_ = true;
  pending_ = 0;
  const std::string peer = context_.peer();
  const std::string detail =
      status.error_message().empty() ? "the server ended the stream" : status.error_message();
  std::string what;
  if (!answered_any_) {
    what = "cannot open a session with " + peer + ": " + detail;
  } else {
    what = "session stream to " + peer + " broke while " + during + " (" +
           std::to_string(unanswered) + " request(s) unanswered): " + detail;
  }
  const auto code = status.error_code();
  if (code == grpc::StatusCode::OK || code == grpc::StatusCode::CANCELLED ||
      code == grpc::StatusCode::UNAVAILABLE) {
    if (answered_any_) what += "; the session's envs are gone, make new ones";
    broken_ = Status::Unavailable(std::move(what));
  } else {
    broken_ = Status(static_cast<StatusCode>(code), std::move(what));
  }
  return broken_;
}

Status Session::Finish() {
  if (finished_) return broken_;
  finished_ = true;
  if (!writes_done_) {
    writes_done_ = true;
    stream_->WritesDone();
  }
  // Replies still in flight must be read before the final status can arrive.
  v1::SessionResponse discard;
  while (stream_->Read(&discard)) {
  }
  pending_ = 0;
  const grpc::Status status = stream_->Finish();
  if (!status.ok()) broken_ = wire::FromGrpc(status);
  return broken_;
}

void Session::Abandon() {
  if (finished_) return;
  context_.TryCancel();
  (void)Finish();
}

}  // namespace lander
