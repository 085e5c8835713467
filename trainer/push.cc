// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/push.h"

#include <prometheus/gateway.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <utility>

#include "client/channel.h"
#include "server/sim/quoted.h"

namespace lander::trainer {
namespace {

Status BadUrl(const std::string& url, const std::string& why) {
  return Status::InvalidArgument("--pushgateway " + Quoted(url) + ": " + why +
                                 "; expected http://HOST[:PORT], e.g. http://127.0.0.1:9091");
}

// What a Gateway::Push result means: an HTTP status, or a negated curl error code.
std::string DescribePushResult(int code) {
  if (code >= 0) return "HTTP status " + std::to_string(code);
  switch (-code) {
    case 6:
      return "cannot resolve the host (curl error 6)";
    case 7:
      return "cannot connect (curl error 7)";
    case 28:
      return "timed out (curl error 28)";
    default:
      return "curl error " + std::to_string(-code);
  }
}

}  // namespace

Status ParsePushgatewayUrl(const std::string& url, PushgatewayAddress* out) {
  const size_t scheme_end = url.find("://");
  if (scheme_end == std::string::npos) return BadUrl(url, "no scheme");
  const std::string scheme = url.substr(0, scheme_end);
  if (scheme != "http" && scheme != "https") return BadUrl(url, "the scheme must be http or https");
  std::string rest = url.substr(scheme_end + 3);
  if (!rest.empty() && rest.back() == '/') rest.pop_back();
  if (rest.find_first_of("/?#@") != std::string::npos) {
    return BadUrl(url, "a path, query or user name cannot be given (the gateway's API is at /)");
  }
  std::string host, port = "9091";
  if (!rest.empty() && rest.front() == '[') {  // [IPv6]:port
    const size_t close = rest.find(']');
    if (close == std::string::npos) return BadUrl(url, "unclosed '[' in the host");
    host = rest.substr(0, close + 1);
    const std::string after = rest.substr(close + 1);
    if (!after.empty()) {
      if (after.front() != ':') return BadUrl(url, "unexpected characters after the IPv6 address");
      port = after.substr(1);
    }
  } else {
    const size_t colon = rest.find(':');
    host = rest.substr(0, colon);
    if (colon != std::string::npos) port = rest.substr(colon + 1);
  }
  if (host.empty() || host == "[]") return BadUrl(url, "no host");
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) < 1 ||
      std::stoi(port) > 65535) {
    return BadUrl(url, "the port must be a number in 1..65535");
  }
  out->host = scheme + "://" + host;
  out->port = port;
  return Status::Ok();
}

// What the caller and the pusher's thread share. The thread holds it too, so a Finish that
// times out can leave the thread (and the Gateway it is using) to end on their own.
struct MetricsPusher::Shared {
  Shared(const PushgatewayAddress& address, const std::string& instance)
      : gateway(address.host, address.port, kPushJob, {{"instance", instance}}) {}

  // One push; a failure is a warning (the first of a series, then quiet until one succeeds).
  bool PushOnce(bool final) {
    const int code = gateway.Push();
    const bool ok = code >= 200 && code < 300;
    if (!ok && (final || !failing)) {
      spdlog::warn("{}push of the metrics to the Pushgateway failed ({}){}", final ? "final " : "",
                   DescribePushResult(code), final ? "" : "; training goes on, retrying later");
    } else if (ok && failing) {
      spdlog::info("metrics pushed to the Pushgateway again");
    }
    failing = !ok;
    return ok;
  }

  // Pushes every `every` (never if zero) until the final push is asked for, then pushes once
  // more and reports.
  void Loop(std::chrono::duration<double> every) {
    std::unique_lock<std::mutex> lock(mu);
    while (true) {
      if (every.count() > 0) {
        cv.wait_for(lock, every, [&] { return final_requested; });
      } else {
        cv.wait(lock, [&] { return final_requested; });
      }
      const bool final = final_requested;
      if (final && !push_final) {
        final_done = true;
        cv.notify_all();
        return;
      }
      lock.unlock();
      const bool ok = PushOnce(final);
      lock.lock();
      if (final) {
        final_done = true;
        final_ok = ok;
        cv.notify_all();
        return;
      }
    }
  }

  prometheus::Gateway gateway;  // used by the thread only (after construction)
  bool failing = false;         // the thread's own
  std::mutex mu;
  std::condition_variable cv;
  bool final_requested = false;  // guarded by mu
  bool push_final = true;        // guarded by mu
  bool final_done = false;       // guarded by mu
  bool final_ok = false;         // guarded by mu
};

Status MetricsPusher::Start(const PushOptions& options,
                            std::shared_ptr<prometheus::Registry> registry,
                            std::unique_ptr<MetricsPusher>* out) {
  PushgatewayAddress address;
  LANDER_RETURN_IF_ERROR(ParsePushgatewayUrl(options.url, &address));
  const std::string instance = options.instance.empty() ? DefaultClientId() : options.instance;
  if (instance.find('/') != std::string::npos) {
    return Status::InvalidArgument("--push-instance " + Quoted(instance) + " must not contain '/'");
  }
  if (!(options.every_seconds >= 0)) {
    return Status::InvalidArgument("--push-every must be >= 0 seconds (0 = only at the end)");
  }
  auto shared = std::make_shared<Shared>(address, instance);
  shared->gateway.RegisterCollectable(registry);
  out->reset(new MetricsPusher(shared, address.host + ":" + address.port + "/metrics/job/" +
                                           kPushJob + "/instance/" + instance));
  (*out)->thread_ =
      std::thread([shared, every = std::chrono::duration<double>(options.every_seconds)] {
        shared->Loop(every);
      });
  return Status::Ok();
}

MetricsPusher::MetricsPusher(std::shared_ptr<Shared> shared, std::string group_url)
    : shared_(std::move(shared)), group_url_(std::move(group_url)) {}

MetricsPusher::~MetricsPusher() {
  if (!finished_) Finish();
}

void MetricsPusher::Stop() {
  {
    std::lock_guard<std::mutex> lock(shared_->mu);
    shared_->push_final = false;
  }
  Finish();
}

bool MetricsPusher::Finish(double timeout_seconds) {
  if (finished_) return false;
  finished_ = true;
  bool done = false, ok = false;
  {
    std::unique_lock<std::mutex> lock(shared_->mu);
    shared_->final_requested = true;
    shared_->cv.notify_all();
    done = shared_->cv.wait_for(lock, std::chrono::duration<double>(timeout_seconds),
                                [&] { return shared_->final_done; });
    ok = shared_->final_ok;
  }
  if (done) {
    thread_.join();
    return ok;
  }
  spdlog::warn("the final push to {} did not finish within {} s; exiting without it", group_url_,
               timeout_seconds);
  thread_.detach();
  return false;
}

}  // namespace lander::trainer
