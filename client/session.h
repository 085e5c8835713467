// Copyright 2026 The Lunar Lander Service Authors.
//
// Session is one LanderService.Session stream: requests go out in order, exactly one response
// per request comes back in the same order, and any number of requests may be in flight
// (pipelining: send the next step before the previous reply has been read). Vectors made on
// the stream die with it, so a Session owns the envs it made.
//
// Errors: a request the server refused comes back from Receive as its Status (the code and
// message the server sent in-band; the stream goes on). When the stream itself breaks (server
// gone, connection lost, cancelled) every later call returns the same sticky UNAVAILABLE
// status, whose message says what happened; the envs of the session are gone and a new
// Session is needed. A stream the server finished with an error status of its own keeps that
// code instead.
//
// Thread-safety: one thread at a time (gRPC allows one reader and one writer concurrently, but
// the pending-response bookkeeping here is not synchronised).

#ifndef LANDER_CLIENT_SESSION_H_
#define LANDER_CLIENT_SESSION_H_

#include <grpcpp/channel.h>
#include <grpcpp/client_context.h>
#include <grpcpp/support/sync_stream.h>

#include <chrono>
#include <memory>
#include <string>

#include "lander/v1/lander.grpc.pb.h"
#include "server/sim/status.h"

namespace lander {

class Session {
 public:
  // Opens the stream. Does not wait for the server: a server that cannot be reached shows as
  // UNAVAILABLE from the first Send or Receive. A `reply_timeout` above zero bounds every
  // Send and Receive (and Finish's drain): a write the transport has not taken, or a reply
  // that has not come, by then cancels the stream, which breaks as UNAVAILABLE saying so.
  // That is how a silent peer (a frozen host, a connection that swallows bytes without
  // closing, a server that accepts TCP but never completes the HTTP/2 handshake) is noticed
  // with keepalive off; it costs a mutex and a map entry per call on a process-wide watchdog
  // thread.
  static std::unique_ptr<Session> Open(const std::shared_ptr<grpc::Channel>& channel,
                                       std::chrono::milliseconds reply_timeout = {});
  explicit Session(const std::shared_ptr<grpc::Channel>& channel,
                   std::chrono::milliseconds reply_timeout = {});  // as Open

  // Half-closes, drains and finishes the stream if that has not happened (Finish), so that
  // the server frees the session's envs at once.
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Queues one request. `last_of_burst` = false lets gRPC hold the message back to share a
  // write with the next one (set it false for all but the last of several requests sent
  // back-to-back; a request whose reply you wait for must be sent with true).
  Status Send(const v1::SessionRequest& request, bool last_of_burst = true);

  // Blocks for the response to the oldest unanswered request. OK with `response` filled, or
  // the in-band error of that request, or the sticky stream error. FAILED_PRECONDITION if
  // nothing is pending. A server that dies is seen at once (its connection closes); a peer
  // that vanishes without closing the connection is seen after the reply timeout (Open), or
  // with keepalive on (ChannelConfig::keepalive_ms), and otherwise never.
  Status Receive(v1::SessionResponse* response);

  // Requests sent whose responses have not been received.
  int pending() const { return pending_; }
  // OK while the stream is usable; otherwise the sticky error.
  const Status& stream_status() const { return broken_; }
  // The server's address as gRPC sees it ("ipv4:127.0.0.1:50051"); empty before the first
  // reply.
  std::string peer() const { return context_.peer(); }

  // Half-closes, reads and discards pending responses, and returns the stream's final
  // status (OK after a clean end). Idempotent.
  Status Finish();
  // Cancels the call and finishes it without waiting for the server: for a session being
  // replaced, whose pending requests are re-sent elsewhere. Idempotent.
  void Abandon();

 private:
  // Collects the final status of a stream that failed a read or write and makes it sticky.
  Status Break(const char* during);
  // Runs `io` (a blocking read or drain) under the reply timeout, if any; notes a timeout.
  template <typename Io>
  bool WithinReplyTimeout(Io io);

  std::unique_ptr<v1::LanderService::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::SessionRequest, v1::SessionResponse>> stream_;
  std::string peer_target_;
  const std::chrono::milliseconds reply_timeout_;
  bool timed_out_ = false;  // the watchdog cancelled the stream
  int pending_ = 0;
  bool writes_done_ = false;
  bool finished_ = false;
  bool answered_any_ = false;  // distinguishes "never reached the server" from "lost it"
  Status broken_;
};

}  // namespace lander

#endif  // LANDER_CLIENT_SESSION_H_
