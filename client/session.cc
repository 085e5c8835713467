// Copyright 2026 The Lunar Lander Service Authors.

#include "client/session.h"

#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "client/wire.h"

namespace lander {
namespace {

using Clock = std::chrono::steady_clock;

// Cancels the calls of blocking reads that outlast their deadline. One thread for the
// process, started on first use, asleep until the earliest armed deadline. Thread-safe.
class ReplyWatchdog {
 public:
  static ReplyWatchdog& Get() {
    static ReplyWatchdog watchdog;
    return watchdog;
  }

  // Until Disarm(ticket), `context` is cancelled once `deadline` passes.
  uint64_t Arm(grpc::ClientContext* context, Clock::time_point deadline) {
    std::lock_guard<std::mutex> lock(mu_);
    const uint64_t ticket = next_ticket_++;
    armed_.emplace(ticket, Armed{context, deadline});
    if (deadline < wake_at_) cv_.notify_one();
    return ticket;
  }
  // True if the call was cancelled. Once this returns the watchdog no longer touches it.
  bool Disarm(uint64_t ticket) {
    std::lock_guard<std::mutex> lock(mu_);
    if (armed_.erase(ticket) > 0) return false;
    return fired_.erase(ticket) > 0;
  }

  ~ReplyWatchdog() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }

 private:
  struct Armed {
    grpc::ClientContext* context;
    Clock::time_point deadline;
  };

  ReplyWatchdog() : thread_([this] { Run(); }) {}

  void Run() {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stop_) {
      const Clock::time_point now = Clock::now();
      wake_at_ = Clock::time_point::max();
      for (auto it = armed_.begin(); it != armed_.end();) {
        if (it->second.deadline <= now) {
          it->second.context->TryCancel();  // thread-safe; the reader returns false
          fired_.insert(it->first);
          it = armed_.erase(it);
        } else {
          wake_at_ = std::min(wake_at_, it->second.deadline);
          ++it;
        }
      }
      if (wake_at_ == Clock::time_point::max()) {
        cv_.wait(lock);
      } else {
        cv_.wait_until(lock, wake_at_);
      }
    }
  }

  std::mutex mu_;
  std::condition_variable cv_;
  std::map<uint64_t, Armed> armed_;
  std::set<uint64_t> fired_;
  Clock::time_point wake_at_ = Clock::time_point::max();
  uint64_t next_ticket_ = 1;
  bool stop_ = false;
  std::thread thread_;  // last: starts once the rest is built
};

}  // namespace

Session::Session(const std::shared_ptr<grpc::Channel>& channel,
                 std::chrono::milliseconds reply_timeout)
    : stub_(v1::LanderService::NewStub(channel)), reply_timeout_(reply_timeout) {
  // The initial metadata rides on the first request instead of costing a separate write.
  context_.set_initial_metadata_corked(true);
  stream_ = stub_->Session(&context_);
}

std::unique_ptr<Session> Session::Open(const std::shared_ptr<grpc::Channel>& channel,
                                       std::chrono::milliseconds reply_timeout) {
  return std::make_unique<Session>(channel, reply_timeout);
}

template <typename Io>
bool Session::WithinReplyTimeout(Io io) {
  if (reply_timeout_.count() <= 0) return io();
  ReplyWatchdog& watchdog = ReplyWatchdog::Get();
  const uint64_t ticket = watchdog.Arm(&context_, Clock::now() + reply_timeout_);
  const bool ok = io();
  if (watchdog.Disarm(ticket)) timed_out_ = true;
  return ok && !timed_out_;
}

Session::~Session() { (void)Finish(); }

Status Session::Send(const v1::SessionRequest& request, bool last_of_burst) {
  if (!broken_.ok()) return broken_;
  if (writes_done_) {
    return Status::FailedPrecondition("session stream is already half-closed; open a new one");
  }
  grpc::WriteOptions options;
  if (!last_of_burst) options.set_buffer_hint();
  // A write blocks while the transport cannot take it: before the first one, until the
  // connection is up (gRPC's own connect timeout is 20 s); later, while a stuck peer's flow
  // control window is full. The reply timeout bounds both.
  if (!WithinReplyTimeout([&] { return stream_->Write(request, options); })) {
    return Break("sending a request");
  }
  ++pending_;
  return Status::Ok();
}

Status Session::Receive(v1::SessionResponse* response) {
  if (!broken_.ok()) return broken_;
  if (pending_ == 0) {
    return Status::FailedPrecondition("Receive called with no request pending on the session");
  }
  if (!WithinReplyTimeout([&] { return stream_->Read(response); })) {
    return Break("waiting for a reply");
  }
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
  if (timed_out_) {
    what = "no reply from " + peer + " within " + std::to_string(reply_timeout_.count()) +
           " ms (a silent connection or a stuck server): the session stream was cancelled";
  } else if (!answered_any_) {
    what = "cannot open a session with " + peer + ": " + detail;
  } else {
    what = "session stream to " + peer + " broke while " + during + " (" +
           std::to_string(unanswered) + " request(s) unanswered): " + detail;
  }
  const auto code = status.error_code();
  if (timed_out_ || code == grpc::StatusCode::OK || code == grpc::StatusCode::CANCELLED ||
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
  // Replies still in flight must be read before the final status can arrive; a silent peer
  // gets the reply timeout for all of it.
  (void)WithinReplyTimeout([&] {
    if (!writes_done_) {
      writes_done_ = true;
      stream_->WritesDone();
    }
    v1::SessionResponse discard;
    while (stream_->Read(&discard)) {
    }
    return true;
  });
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
