// Copyright 2026 The Lunar Lander Service Authors.

#include "client/tools/load.h"

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include "client/metrics_scrape.h"
#include "client/tools/bench_support.h"
#include "lander/v1/lander.grpc.pb.h"

namespace lander {
namespace {

using bench::ActionSource;
using Clock = std::chrono::steady_clock;
constexpr int kNumCodes = 17;  // grpc::StatusCode values 0..16
// Longest the sessions get to make and reset their vectors before stepping time starts anyway.
constexpr double kSetupSeconds = 120;

double SecondsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Latencies in log-spaced buckets (1% wide, 1 us to ~100 s), lock-free: any thread records,
// quantiles are read once the run is over.
class LatencyHistogram {
 public:
  void Record(double micros) {
    const double clamped = std::max(micros, 1.0);
    const int i = std::min(static_cast<int>(std::log(clamped) / kLogWidth), kBuckets - 1);
    buckets_[i].fetch_add(1, std::memory_order_relaxed);
  }
  uint64_t count() const {
    uint64_t n = 0;
    for (const auto& b : buckets_) n += b.load(std::memory_order_relaxed);
    return n;
  }
  // Upper edge of the bucket holding the q-quantile (0 if empty).
  double Quantile(double q) const {
    const uint64_t n = count();
    if (n == 0) return 0;
    const uint64_t rank = std::max<uint64_t>(1, static_cast<uint64_t>(std::ceil(q * n)));
    uint64_t seen = 0;
    for (int i = 0; i < kBuckets; ++i) {
      seen += buckets_[i].load(std::memory_order_relaxed);
      if (seen >= rank) return std::exp((i + 1) * kLogWidth);
    }
    return std::exp(kBuckets * kLogWidth);
  }

 private:
  static constexpr int kBuckets = 1900;
  static inline const double kLogWidth = std::log(1.01);
  std::array<std::atomic<uint64_t>, kBuckets> buckets_{};
};

// What every stream reports into. Counters are atomics (streams run on gRPC's threads); the
// queue of finished slots is for the driving thread.
struct Shared {
  const LoadOptions* options = nullptr;
  // End of the stepping time: `seconds` after the window starts (every session stepping), or
  // kSetupSeconds past that if the sessions never all get going. Any thread reads it.
  std::atomic<Clock::rep> deadline_ticks{0};
  Clock::time_point deadline() const {
    return Clock::time_point(Clock::duration(deadline_ticks.load(std::memory_order_relaxed)));
  }
  void SetDeadline(Clock::time_point t) {
    deadline_ticks.store(t.time_since_epoch().count(), std::memory_order_relaxed);
  }
  // The stream that completes the set of first lives opens the window.
  void FirstLifeReady() {
    if (first_lives_running.fetch_add(1) + 1 != options->sessions) return;
    const Clock::time_point now = Clock::now();
    steps_at_window_start.store(env_steps.load());
    window_start_ns.store(now.time_since_epoch().count());
    SetDeadline(now + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>(options->seconds)));
  }
  LatencyHistogram step_latency;
  std::atomic<int64_t> env_steps{0};
  std::atomic<int64_t> requests{0};
  std::atomic<int> running{0};  // streams that have made and reset their vector
  // Slots whose first stream reached stepping (or failed before it).
  std::atomic<int> first_lives_running{0};
  // Set by the stream that completes the set: from here on every session is stepping.
  std::atomic<int64_t> window_start_ns{0};
  std::atomic<int64_t> steps_at_window_start{0};
  std::array<std::atomic<int64_t>, kNumCodes> request_errors{};  // in-band, by code
  std::array<std::atomic<int64_t>, kNumCodes> stream_errors{};   // final status, by code
  std::atomic<int64_t> churned{0};                               // lives cut short on purpose
  std::atomic<int64_t> streams_clean{0};  // streams closed and finished with OK
  std::atomic<int64_t> streams_started{0};

  std::mutex mu;
  std::condition_variable cv;
  std::deque<int> finished_slots;  // guarded by mu
};

// One Session stream: Make, Reset, Step until the deadline (or the churn moment), Close.
// One request is in flight at a time; its reply triggers the next. Thread-safety: gRPC may
// run OnReadDone and OnWriteDone concurrently, so the write bookkeeping is under mu_.
class LoadStream final : public grpc::ClientBidiReactor<v1::SessionRequest, v1::SessionResponse> {
 public:
  LoadStream(Shared* shared, v1::LanderService::Stub* stub, int slot, bool first_life,
             uint64_t seed, std::optional<Clock::time_point> life_end, bool abrupt)
      : shared_(shared),
        slot_(slot),
        first_life_(first_life),
        seed_(seed),
        life_end_(life_end),
        abrupt_(abrupt),
        actions_(seed, shared->options->envs, /*continuous=*/false) {
    stub->async()->Session(&context_, this);
  }

  void Start() {
    shared_->streams_started.fetch_add(1, std::memory_order_relaxed);
    v1::SessionRequest make;
    make.mutable_make()->set_num_envs(shared_->options->envs);
    make.mutable_make()->set_seed(seed_);
    Send(std::move(make));
    StartRead(&response_);
    StartCall();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mu_);
    write_busy_ = false;
    if (ok) FlushLocked();
  }

  void OnReadDone(bool ok) override {
    if (!ok) return;  // the stream is over; OnDone follows with its status
    double micros = 0;
    {
      std::lock_guard lock(mu_);
      micros = std::chrono::duration<double, std::micro>(Clock::now() - sent_at_).count();
    }
    shared_->requests.fetch_add(1, std::memory_order_relaxed);
    if (response_.has_error()) {
      const int code = std::clamp(response_.error().code(), 0, kNumCodes - 1);
      shared_->request_errors[code].fetch_add(1, std::memory_order_relaxed);
      ReportReady();  // the window must not wait for a session that failed
      EndStream();
      return;
    }
    if (response_.has_make()) {
      vector_id_ = response_.make().vector_id();
      v1::SessionRequest reset;
      reset.mutable_reset()->set_vector_id(vector_id_);
      Send(std::move(reset));
    } else if (response_.has_reset()) {
      shared_->running.fetch_add(1, std::memory_order_relaxed);
      ReportReady();
      SendStep();
    } else if (response_.has_step() || response_.has_spec()) {
      shared_->step_latency.Record(micros);
      // A floor round trip counts as one "step" of the vector: the rate reads as what the
      // server could step at one request per vector if physics cost nothing.
      shared_->env_steps.fetch_add(shared_->options->envs, std::memory_order_relaxed);
      const Clock::time_point now = Clock::now();
      const bool life_over = life_end_.has_value() && now >= *life_end_;
      if (life_over && abrupt_) {
        SendStep();  // in flight when the call is cut: the server sees a mid-request end
        churned_ = true;
        context_.TryCancel();
        return;
      }
      if (life_over || now >= shared_->deadline()) {
        v1::SessionRequest close;
        close.mutable_close()->set_vector_id(vector_id_);
        Send(std::move(close));
      } else {
        SendStep();
      }
    } else if (response_.has_close()) {
      closed_ = true;
      EndStream();
      return;
    }
    StartRead(&response_);
  }

  void OnDone(const grpc::Status& status) override {
    ReportReady();
    if (churned_) {
      shared_->churned.fetch_add(1, std::memory_order_relaxed);
    } else if (!status.ok()) {
      const int code = std::clamp(static_cast<int>(status.error_code()), 0, kNumCodes - 1);
      shared_->stream_errors[code].fetch_add(1, std::memory_order_relaxed);
    } else if (closed_) {
      shared_->streams_clean.fetch_add(1, std::memory_order_relaxed);
    }
    if (ran_) shared_->running.fetch_sub(1, std::memory_order_relaxed);
    // Last use of this object: the driving thread may destroy it once it sees the slot.
    std::lock_guard lock(shared_->mu);
    shared_->finished_slots.push_back(slot_);
    shared_->cv.notify_one();
  }

 private:
  // The first stream of a slot counts towards the window once, stepping or failed.
  void ReportReady() {
    if (!first_life_ || ready_reported_) return;
    ready_reported_ = true;
    shared_->FirstLifeReady();
  }

  void SendStep() {
    ran_ = true;
    if (shared_->options->rpc_floor) {
      v1::SessionRequest spec;
      spec.mutable_get_spec();
      Send(std::move(spec));
      return;
    }
    actions_.Next();
    v1::SessionRequest step;
    step.mutable_step()->set_vector_id(vector_id_);
    const auto discrete = actions_.discrete();
    step.mutable_step()->mutable_discrete_actions()->Add(discrete.begin(), discrete.end());
    Send(std::move(step));
  }

  // Half-closes after the last reply; the read that follows sees the server's end.
  void EndStream() {
    {
      std::lock_guard lock(mu_);
      writes_done_wanted_ = true;
      FlushLocked();
    }
    StartRead(&response_);
  }

  void Send(v1::SessionRequest request) {
    std::lock_guard lock(mu_);
    next_ = std::move(request);
    has_next_ = true;
    FlushLocked();
  }

  // Starts the queued write (or the half-close) unless a write is still outstanding.
  void FlushLocked() {
    if (write_busy_) return;
    if (has_next_) {
      writing_ = std::move(next_);
      has_next_ = false;
      write_busy_ = true;
      sent_at_ = Clock::now();
      StartWrite(&writing_);
    } else if (writes_done_wanted_ && !writes_done_started_) {
      writes_done_started_ = true;
      write_busy_ = true;
      StartWritesDone();
    }
  }

  Shared* shared_;
  const int slot_;
  const bool first_life_;
  const uint64_t seed_;
  const std::optional<Clock::time_point> life_end_;  // churn: this life ends here
  const bool abrupt_;  // ... by cancelling the call mid-request (else by a clean close)
  ActionSource actions_;
  grpc::ClientContext context_;
  v1::SessionResponse response_;
  uint64_t vector_id_ = 0;
  bool churned_ = false;  // set before TryCancel, read in OnDone (ordered by gRPC)
  bool closed_ = false;
  bool ran_ = false;
  bool ready_reported_ = false;  // reactions run one at a time for reads; OnDone comes last

  std::mutex mu_;
  v1::SessionRequest writing_;  // guarded by mu_ (owned by gRPC while write_busy_)
  v1::SessionRequest next_;
  bool has_next_ = false;
  bool write_busy_ = false;
  bool writes_done_wanted_ = false;
  bool writes_done_started_ = false;
  Clock::time_point sent_at_;  // written under mu_ before the write; read after its reply
};

struct Sample {
  double t = 0;
  double rss = 0, fds = 0, envs = 0, sessions = 0;
};

std::optional<Sample> TakeSample(const std::string& metrics, Clock::time_point start) {
  std::string body;
  if (metrics.empty() || !ScrapeMetrics(metrics, &body).ok()) return std::nullopt;
  Sample s;
  s.t = SecondsBetween(start, Clock::now());
  s.rss = FindSample(body, "process_resident_memory_bytes").value_or(NAN);
  s.fds = FindSample(body, "process_open_fds").value_or(NAN);
  s.envs = FindSample(body, "lander_envs_live").value_or(NAN);
  s.sessions = FindSample(body, "lander_sessions_live").value_or(NAN);
  return s;
}

std::string Fmt1(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", value);
  return buffer;
}

std::string Describe(const Sample& s) {
  char line[160];
  std::snprintf(line, sizeof(line), "RSS %8.1f MiB  fds %5.0f  envs %6.0f  sessions %5.0f",
                s.rss / (1024.0 * 1024.0), s.fds, s.envs, s.sessions);
  return line;
}

// Prints "name: count (CODE), ..." for nonzero codes; returns the total.
int64_t PrintCodes(std::ostream& out, const char* name,
                   const std::array<std::atomic<int64_t>, kNumCodes>& counts) {
  static constexpr const char* kNames[kNumCodes] = {"OK",
                                                    "CANCELLED",
                                                    "UNKNOWN",
                                                    "INVALID_ARGUMENT",
                                                    "DEADLINE_EXCEEDED",
                                                    "NOT_FOUND",
                                                    "ALREADY_EXISTS",
                                                    "PERMISSION_DENIED",
                                                    "RESOURCE_EXHAUSTED",
                                                    "FAILED_PRECONDITION",
                                                    "ABORTED",
                                                    "OUT_OF_RANGE",
                                                    "UNIMPLEMENTED",
                                                    "INTERNAL",
                                                    "UNAVAILABLE",
                                                    "DATA_LOSS",
                                                    "UNAUTHENTICATED"};
  int64_t total = 0;
  out << name << ":";
  for (int c = 0; c < kNumCodes; ++c) {
    const int64_t n = counts[c].load();
    if (n == 0) continue;
    total += n;
    out << " " << kNames[c] << " " << n;
  }
  out << (total == 0 ? " none\n" : "\n");
  return total;
}

// Slot bookkeeping for the driving thread: which stream runs in each slot and when a new one
// may be started.
class Driver {
 public:
  Driver(const LoadOptions& options, Shared* shared) : options_(options), shared_(shared) {
    for (int i = 0; i < std::max(options.connections, 1); ++i) {
      ChannelConfig config = options.channel;
      config.connection_index = i;
      stubs_.push_back(v1::LanderService::NewStub(CreateLanderChannel(config)));
    }
    slots_.resize(options.sessions);
    slots_started_.resize(options.sessions, 0);
  }

  void StartSlot(int slot) {
    const uint64_t seed = 1 + static_cast<uint64_t>(slot) * 1000003u + generation_++;
    // With churn every life has a random length; a `churn` share of them end abruptly.
    std::optional<Clock::time_point> life_end;
    bool abrupt = false;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (options_.churn > 0) {
      life_end = Clock::now() +
                 std::chrono::duration_cast<Clock::duration>(
                     std::chrono::duration<double>(2.0 * options_.churn_mean_seconds * unit(rng_)));
      abrupt = unit(rng_) < options_.churn;
    }
    auto* stub = stubs_[slot % stubs_.size()].get();
    const bool first_life = slots_started_[slot]++ == 0;
    slots_[slot] =
        std::make_unique<LoadStream>(shared_, stub, slot, first_life, seed, life_end, abrupt);
    slots_[slot]->Start();
    ++live_;
  }

  // A stream has finished: destroy it and, with churn and while time remains, reconnect.
  void OnFinished(int slot, bool reconnect) {
    slots_[slot].reset();
    --live_;
    if (reconnect && Clock::now() < shared_->deadline()) StartSlot(slot);
  }

  int live() const { return live_; }

 private:
  const LoadOptions& options_;
  Shared* shared_;
  std::vector<std::unique_ptr<v1::LanderService::Stub>> stubs_;
  std::vector<std::unique_ptr<LoadStream>> slots_;
  std::vector<int> slots_started_;
  std::mt19937_64 rng_{12345};
  uint64_t generation_ = 0;
  int live_ = 0;
};

struct RunResult {
  std::vector<Sample> samples;  // during the run
  double window_seconds = 0;
  int64_t window_steps = 0;
};

// Drives the slots until every stream is over, sampling the metrics endpoint on the way.
RunResult Drive(const LoadOptions& options, Shared* shared, Driver* driver,
                Clock::time_point start) {
  RunResult result;
  bool window_closed = false;
  Clock::time_point next_sample = start;
  const auto sample_period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(std::max(options.sample_every, 0.05)));
  std::unique_lock lock(shared->mu);
  while (driver->live() > 0) {
    shared->cv.wait_until(lock, std::min(next_sample, shared->deadline()),
                          [&] { return !shared->finished_slots.empty(); });
    while (!shared->finished_slots.empty()) {
      const int slot = shared->finished_slots.front();
      shared->finished_slots.pop_front();
      lock.unlock();
      // With churn, every life that ends is followed by a new one while time remains.
      driver->OnFinished(slot, /*reconnect=*/options.churn > 0);
      lock.lock();
    }
    const Clock::time_point now = Clock::now();
    if (!window_closed && now >= shared->deadline()) {
      window_closed = true;
      const int64_t start_ns = shared->window_start_ns.load();
      if (start_ns != 0) {  // else some session never got to step: no throughput window
        const Clock::time_point from{Clock::duration(start_ns)};
        result.window_seconds = SecondsBetween(from, now);
        result.window_steps = shared->env_steps.load() - shared->steps_at_window_start.load();
      }
    }
    if (now >= next_sample) {
      lock.unlock();
      if (auto s = TakeSample(options.metrics, start)) result.samples.push_back(*s);
      lock.lock();
      next_sample += sample_period;
    }
  }
  return result;
}

void WriteSamplesCsv(const std::string& path, const std::vector<Sample>& samples) {
  std::ofstream csv(path);
  csv << "seconds,rss_bytes,open_fds,envs_live,sessions_live\n";
  for (const Sample& s : samples) {
    csv << s.t << "," << s.rss << "," << s.fds << "," << s.envs << "," << s.sessions << "\n";
  }
}

Status ReportLoad(const LoadOptions& options, const Shared& shared, const RunResult& run,
                  const std::optional<Sample>& before, const std::optional<Sample>& after,
                  std::ostream& out) {
  char line[256];
  std::snprintf(line, sizeof(line),
                "load: %d session(s) x %d env(s), %.1f s, %d connection(s), churn %.2f "
                "(mean life %.1f s)\n",
                options.sessions, options.envs, options.seconds, options.connections, options.churn,
                options.churn_mean_seconds);
  out << line;
  if (options.rpc_floor) out << "rpc floor: in-session GetSpec instead of Step (no physics)\n";
  const double rate = run.window_seconds > 0 ? run.window_steps / run.window_seconds : 0;
  std::snprintf(line, sizeof(line),
                "env steps/s: %.0f  (%lld env steps in the %.2f s window with every session "
                "stepping)\n",
                rate, static_cast<long long>(run.window_steps), run.window_seconds);
  out << line;
  const LatencyHistogram& h = shared.step_latency;
  std::snprintf(line, sizeof(line),
                "step requests: %llu  latency p50 %.0f us  p99 %.0f us  p999 %.0f us\n",
                static_cast<unsigned long long>(h.count()), h.Quantile(0.50), h.Quantile(0.99),
                h.Quantile(0.999));
  out << line;
  const int64_t request_errors = PrintCodes(out, "request errors", shared.request_errors);
  const int64_t stream_errors =
      PrintCodes(out, "stream errors (churn's own cancels apart)", shared.stream_errors);
  out << "streams: " << shared.streams_started.load() << " started, " << shared.streams_clean.load()
      << " closed cleanly, " << shared.churned.load() << " cut short mid-request by churn\n";
  if (before) out << "server before: " << Describe(*before) << "\n";
  if (!run.samples.empty()) {
    const auto peak_envs =
        std::max_element(run.samples.begin(), run.samples.end(),
                         [](const Sample& a, const Sample& b) { return a.envs < b.envs; });
    const auto peak_rss =
        std::max_element(run.samples.begin(), run.samples.end(),
                         [](const Sample& a, const Sample& b) { return a.rss < b.rss; });
    out << "server during (peak envs, t=" << Fmt1(peak_envs->t) << " s): " << Describe(*peak_envs)
        << "\nserver peak RSS " << Fmt1(peak_rss->rss / (1024.0 * 1024.0))
        << " MiB at t=" << Fmt1(peak_rss->t) << " s\n";
  }
  if (after) out << "server after: " << Describe(*after) << "\n";
  if (!options.samples_csv.empty()) WriteSamplesCsv(options.samples_csv, run.samples);

  if (request_errors + stream_errors > 0) {
    return Status::Internal(std::to_string(request_errors) + " request(s) and " +
                            std::to_string(stream_errors) + " stream(s) failed (see above)");
  }
  if (before && (!after || after->envs > before->envs || after->sessions > before->sessions)) {
    return Status::FailedPrecondition("the server still holds envs or sessions of this run " +
                                      std::to_string(options.settle_seconds) +
                                      " s after it ended (see 'server after')");
  }
  return Status::Ok();
}

}  // namespace

Status RunLoad(const LoadOptions& options, std::ostream& out) {
  if (options.sessions < 1 || options.envs < 1 || options.seconds <= 0) {
    return Status::InvalidArgument("load needs --sessions >= 1, --envs >= 1, --seconds > 0");
  }
  const std::optional<Sample> before = TakeSample(options.metrics, Clock::now());
  if (!options.metrics.empty() && !before) {
    return Status::Unavailable("cannot read the server's metrics on " + options.metrics);
  }
  Shared shared;
  shared.options = &options;
  const Clock::time_point start = Clock::now();
  shared.SetDeadline(start + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options.seconds + kSetupSeconds)));
  Driver driver(options, &shared);
  for (int slot = 0; slot < options.sessions; ++slot) driver.StartSlot(slot);
  RunResult run = Drive(options, &shared, &driver, start);

  // After: give the server time to free what the streams held.
  std::optional<Sample> after;
  const Clock::time_point settle_end =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options.settle_seconds));
  while (before) {
    after = TakeSample(options.metrics, start);
    const bool settled =
        after && after->envs <= before->envs && after->sessions <= before->sessions;
    if (settled || Clock::now() >= settle_end) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return ReportLoad(options, shared, run, before, after, out);
}

}  // namespace lander
