// Copyright 2026 The Lunar Lander Service Authors.
//
// Pushes the trainer's metrics to a Prometheus Pushgateway (prometheus-cpp's push library), so
// that a run's final values outlive the process: every `every_seconds` while training and once
// more at the end (MetricsPusher::Finish). Each push replaces the group
// job="lander-train",instance=<instance> on the gateway with the registry's current samples.
//
// A push that fails (no gateway, an HTTP error) is logged as a warning and changes nothing
// else: training goes on. Pushes run on the pusher's own thread, so a slow or silent gateway
// never stalls training; Finish waits for the final push at most its timeout.
//
// Thread-safety: Start and Finish from one thread; the registry is read from the pusher's
// thread (prometheus-cpp registries may be collected concurrently with updates).

#ifndef LANDER_TRAINER_PUSH_H_
#define LANDER_TRAINER_PUSH_H_

#include <prometheus/registry.h>

#include <memory>
#include <string>
#include <thread>

#include "server/sim/status.h"

namespace lander::trainer {

inline constexpr char kPushJob[] = "lander-train";

// Where a gateway is: `scheme://host` (as curl takes it) and the port, from a URL of the form
// http[s]://HOST[:PORT][/], HOST a name, an IPv4 address or a bracketed IPv6 one; PORT defaults
// to the Pushgateway's 9091. INVALID_ARGUMENT, naming the URL and the expected form, otherwise.
struct PushgatewayAddress {
  std::string host;  // with the scheme, e.g. "http://127.0.0.1"
  std::string port;
};
Status ParsePushgatewayUrl(const std::string& url, PushgatewayAddress* out);

struct PushOptions {
  std::string url;            // the gateway, see ParsePushgatewayUrl
  std::string instance;       // the instance label; empty = DefaultClientId() (HOSTNAME-PID)
  double every_seconds = 15;  // between periodic pushes; 0 = only the final push
};

class MetricsPusher {
 public:
  // Parses the URL, checks the instance label (no '/'), and starts the periodic pushes (the
  // first one `every_seconds` from now). INVALID_ARGUMENT for a bad URL, label or period.
  static Status Start(const PushOptions& options, std::shared_ptr<prometheus::Registry> registry,
                      std::unique_ptr<MetricsPusher>* out);
  // Finish(kDefaultFinishTimeout) unless Finish was called.
  ~MetricsPusher();
  MetricsPusher(const MetricsPusher&) = delete;
  MetricsPusher& operator=(const MetricsPusher&) = delete;

  static constexpr double kDefaultFinishTimeout = 10;
  // Ends the periodic pushes and pushes the final values, waiting at most `timeout_seconds`.
  // True if that push was accepted; false (after a warning) if it failed or timed out, in
  // which case the pusher's thread is left to finish on its own.
  // Once only: later calls return false.
  bool Finish(double timeout_seconds = kDefaultFinishTimeout);
  // Ends the periodic pushes without a final one (for a run that never started: its zeros
  // must not replace what an earlier run of the same instance left on the gateway).
  void Stop();

  // The group's URL, e.g. http://127.0.0.1:9091/metrics/job/lander-train/instance/host-42.
  const std::string& group_url() const { return group_url_; }

 private:
  struct Shared;
  MetricsPusher(std::shared_ptr<Shared> shared, std::string group_url);

  std::shared_ptr<Shared> shared_;  // also held by the thread, which may outlive a Finish
  std::thread thread_;
  std::string group_url_;
  bool finished_ = false;
};

}  // namespace lander::trainer

#endif  // LANDER_TRAINER_PUSH_H_
