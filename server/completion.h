// Copyright 2026 The Lunar Lander Service Authors.
//
// Completion is how an asynchronous request reports back: RequestRunner calls OnComplete
// exactly once per request, inline for requests that fail validation, otherwise on the
// worker-pool thread that finished the physics. Implementations finish the RPC (unary) or
// queue the reply (session) from there, so no thread ever waits for physics.

#ifndef LANDER_SERVER_COMPLETION_H_
#define LANDER_SERVER_COMPLETION_H_

#include "server/sim/status.h"

namespace lander::server {

class Completion {
 public:
  virtual void OnComplete(const Status& status) = 0;

 protected:
  ~Completion() = default;
};

}  // namespace lander::server

#endif  // LANDER_SERVER_COMPLETION_H_
