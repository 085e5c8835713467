// Copyright 2026 The Lunar Lander Service Authors.
//
// Status is the one error type of the project. A Status is either OK or carries a code and a
// message meant for a person: it says what was wrong and what to do about it. Codes share their
// numeric values with grpc::StatusCode, so the service boundary converts with a cast and nothing
// below it depends on gRPC.
//
// Thread-safety: a Status is a value; distinct objects may be used from different threads
// without synchronisation, const methods of one object may be called concurrently.

#ifndef LANDER_SIM_STATUS_H_
#define LANDER_SIM_STATUS_H_

#include <string>
#include <string_view>
#include <utility>

namespace lander {

enum class StatusCode : int {
  kOk = 0,
  kCancelled = 1,
  kUnknown = 2,
  kInvalidArgument = 3,
  kDeadlineExceeded = 4,
  kNotFound = 5,
  kAlreadyExists = 6,
  kPermissionDenied = 7,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kOutOfRange = 11,
  kUnimplemented = 12,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,
  kUnauthenticated = 16,
};

// The canonical upper-case name ("INVALID_ARGUMENT"), as gRPC spells it.
std::string_view StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  static Status InvalidArgument(std::string m) {
    return {StatusCode::kInvalidArgument, std::move(m)};
  }
  static Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
  static Status FailedPrecondition(std::string m) {
    return {StatusCode::kFailedPrecondition, std::move(m)};
  }
  static Status ResourceExhausted(std::string m) {
    return {StatusCode::kResourceExhausted, std::move(m)};
  }
  static Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
  static Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
  static Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
  static Status Aborted(std::string m) { return {StatusCode::kAborted, std::move(m)}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // "OK" or "INVALID_ARGUMENT: <message>".
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

}  // namespace lander

// Returns from the enclosing function if `expr` yields a non-OK Status.
#define LANDER_RETURN_IF_ERROR(expr)                 \
  do {                                               \
    ::lander::Status lander_status_ = (expr);        \
    if (!lander_status_.ok()) return lander_status_; \
  } while (0)

#endif  // LANDER_SIM_STATUS_H_
