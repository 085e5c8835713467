// Copyright 2026 The Lunar Lander Service Authors.
//
// The server's operational behaviour against real lander-server processes: leases, capacity
// and quotas, session envs freed when the stream is cancelled, many concurrent clients,
// metrics (checked by promtool), health checking, reflection, and graceful shutdown with
// calls in flight.

#include <google/protobuf/wrappers.pb.h>
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/server_test_util.h"
#include "tests/support/metrics_scrape.h"
#include "tests/support/promtool.h"

namespace lander::testing {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

double Metric(const ServerProcess& server, const std::string& series) {
  std::string text;
  const Status status = ScrapeMetrics(server.metrics_address(), &text);
  EXPECT_TRUE(status.ok()) << status.ToString();
  const auto value = FindSample(text, series);
  EXPECT_TRUE(value.has_value()) << series << " missing from the scrape";
  return value.value_or(-1.0);
}

// Polls until `series` reads `want` (metrics of a stream's end are updated asynchronously).
bool WaitForMetric(const ServerProcess& server, const std::string& series, double want,
                   milliseconds timeout = milliseconds(5000)) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (Metric(server, series) == want) return true;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return false;
}

grpc::Status UnaryMake(v1::LanderService::Stub* stub, const std::string& client,
                       const v1::MakeRequest& request, uint64_t* id = nullptr) {
  auto context = ClientContextFor(client);
  v1::MakeResponse response;
  grpc::Status status = stub->Make(context.get(), request, &response);
  if (id != nullptr) *id = response.vector_id();
  return status;
}

grpc::Status UnaryReset(v1::LanderService::Stub* stub, const std::string& client, uint64_t id) {
  auto context = ClientContextFor(client);
  v1::ResetRequest request;
  request.set_vector_id(id);
  v1::ResetResponse response;
  return stub->Reset(context.get(), request, &response);
}

grpc::Status UnaryStep(v1::LanderService::Stub* stub, const std::string& client,
                       const v1::StepRequest& request, v1::StepResponse* response = nullptr) {
  auto context = ClientContextFor(client);
  v1::StepResponse local;
  return stub->Step(context.get(), request, response != nullptr ? response : &local);
}

grpc::Status UnaryClose(v1::LanderService::Stub* stub, const std::string& client, uint64_t id) {
  auto context = ClientContextFor(client);
  v1::CloseRequest request;
  request.set_vector_id(id);
  v1::CloseResponse response;
  return stub->Close(context.get(), request, &response);
}

// grpc.health.v1 without its generated code: HealthCheckRequest {string service = 1} and
// HealthCheckResponse {ServingStatus status = 1} have the wire form of StringValue and
// Int32Value. ServingStatus: 1 SERVING, 2 NOT_SERVING.
using HealthStub =
    grpc::TemplatedGenericStub<google::protobuf::StringValue, google::protobuf::Int32Value>;
constexpr int kServing = 1;
constexpr int kNotServing = 2;

std::shared_ptr<grpc::Channel> ChannelTo(const std::string& address) {
  return grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
}

// Health Check: the status, or -code on RPC failure.
int HealthCheck(const std::string& address, const std::string& service) {
  HealthStub stub(ChannelTo(address));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::CompletionQueue cq;
  google::protobuf::StringValue request;
  request.set_value(service);
  google::protobuf::Int32Value response;
  grpc::Status status;
  auto call = stub.PrepareUnaryCall(&context, "/grpc.health.v1.Health/Check", request, &cq);
  call->StartCall();
  call->Finish(&response, &status, nullptr);
  void* tag;
  bool ok;
  EXPECT_TRUE(cq.Next(&tag, &ok));
  return status.ok() ? response.value() : -static_cast<int>(status.error_code());
}

void ExpectHealthAndReflection(const std::vector<std::string>& args) {
  auto server = StartServerOrDie(args);
  EXPECT_EQ(HealthCheck(server->grpc_address(), ""), kServing);
  EXPECT_EQ(HealthCheck(server->grpc_address(), "lander.v1.LanderService"), kServing);
  EXPECT_EQ(HealthCheck(server->grpc_address(), "no.such.Service"),
            -static_cast<int>(grpc::StatusCode::NOT_FOUND));

  // Reflection (v1alpha, the only version gRPC 1.51 serves): list_services (field 7, empty).
  grpc::GenericStub stub(ChannelTo(server->grpc_address()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag;
  bool ok;
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  const char request_bytes[] = {0x3a, 0x00};
  grpc::Slice slice(request_bytes, sizeof request_bytes);
  grpc::ByteBuffer request(&slice, 1);
  call->Write(request, reinterpret_cast<void*>(2));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  grpc::ByteBuffer response;
  call->Read(&response, reinterpret_cast<void*>(3));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  EXPECT_NE(bytes.find("lander.v1.LanderService"), std::string::npos);
  EXPECT_NE(bytes.find("grpc.health.v1.Health"), std::string::npos);
  context.TryCancel();
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(4));
  ASSERT_TRUE(cq.Next(&tag, &ok));
}

TEST(ServerLifecycleTest, HealthAndReflectionAreServed) { ExpectHealthAndReflection({}); }

// Probes and grpcurl carry no token: health and reflection stay open with --auth-tokens (here
// an empty file, so no LanderService call at all would be let in).
TEST(ServerLifecycleTest, HealthAndReflectionNeedNoToken) {
  char path[] = "/tmp/lander-no-tokens-XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  close(fd);
  ExpectHealthAndReflection({"--auth-tokens", path});
  unlink(path);
}

TEST(ServerLifecycleTest, LeasedVectorsAreReclaimedWhenIdle) {
  // A lease long enough that a busy vector's 50 ms steps stay well inside it even on a
  // loaded machine (sanitizer builds, parallel tests).
  auto server = StartServerOrDie({"--lease-timeout", "1"});
  auto stub = NewStub(server->grpc_address());
  uint64_t idle = 0;
  uint64_t busy = 0;
  const auto idle_made = Clock::now();  // no later than `idle`'s last use
  ASSERT_TRUE(UnaryMake(stub.get(), "c", MakeRequestFor(3, 1), &idle).ok());
  ASSERT_TRUE(UnaryMake(stub.get(), "c", MakeRequestFor(2, 2), &busy).ok());
  ASSERT_TRUE(UnaryReset(stub.get(), "c", busy).ok());
  SessionClient session(stub.get(), "c");
  v1::SessionResponse made = session.Call(AsSession(MakeRequestFor(4, 3)));
  ASSERT_TRUE(made.has_make());
  EXPECT_EQ(Metric(*server, "lander_envs_live"), 9.0);

  // Keep `busy` in use while `idle` and the session vector sit, until the reaper has taken
  // `idle` (at least one lease period; at most 30 s, so a reaper that never runs fails here
  // rather than hanging), then one lease period more, so that the session vector has had its
  // chance to be wrongly reclaimed too.
  auto until = Clock::now() + seconds(30);
  bool reclaimed = false;
  while (Clock::now() < until) {
    ASSERT_TRUE(UnaryStep(stub.get(), "c", DiscreteStep(busy, {0, 0})).ok());
    std::this_thread::sleep_for(milliseconds(50));
    if (!reclaimed && Metric(*server, "lander_envs_reclaimed_total") >= 3.0) {
      reclaimed = true;
      EXPECT_GE(Clock::now() - idle_made, seconds(1)) << "reclaimed before its lease expired";
      until = Clock::now() + seconds(1);
    }
  }
  ASSERT_TRUE(reclaimed) << "the idle vector was not reclaimed within 30 s";
  grpc::Status status = UnaryReset(stub.get(), "c", idle);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(status.error_message().find("lease"), std::string::npos) << status.error_message();
  EXPECT_EQ(Metric(*server, "lander_envs_reclaimed_total"), 3.0);
  EXPECT_EQ(Metric(*server, "lander_envs_live"), 6.0);
  EXPECT_TRUE(UnaryClose(stub.get(), "c", busy).ok());

  v1::ResetRequest reset;
  reset.set_vector_id(made.make().vector_id());
  EXPECT_TRUE(session.Call(AsSession(reset)).has_reset()) << "session vectors have no lease";
  EXPECT_TRUE(session.Finish().ok());
}

TEST(ServerLifecycleTest, CapacityAndQuotasAreEnforced) {
  auto server =
      StartServerOrDie({"--max-envs", "16", "--max-envs-per-client", "8", "--max-batch", "8"});
  auto stub = NewStub(server->grpc_address());
  EXPECT_EQ(Metric(*server, "lander_envs_capacity"), 16.0);
  uint64_t a1 = 0;
  ASSERT_TRUE(UnaryMake(stub.get(), "a", MakeRequestFor(5, 1), &a1).ok());
  ASSERT_TRUE(UnaryMake(stub.get(), "a", MakeRequestFor(3, 1)).ok());
  grpc::Status status = UnaryMake(stub.get(), "a", MakeRequestFor(1, 1));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("quota"), std::string::npos) << status.error_message();
  status = UnaryMake(stub.get(), "b", MakeRequestFor(9, 1));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("--max-batch"), std::string::npos);
  ASSERT_TRUE(UnaryMake(stub.get(), "b", MakeRequestFor(8, 1)).ok());
  status = UnaryMake(stub.get(), "c", MakeRequestFor(1, 1));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(status.error_message().find("capacity"), std::string::npos) << status.error_message();
  // Sessions count against the same limits, answered in-band.
  {
    SessionClient session(stub.get(), "c");
    v1::SessionResponse r = session.Call(AsSession(MakeRequestFor(1, 1)));
    ASSERT_TRUE(r.has_error());
    EXPECT_EQ(r.error().code(), static_cast<int>(grpc::StatusCode::RESOURCE_EXHAUSTED));
    EXPECT_TRUE(session.Finish().ok());
  }
  EXPECT_EQ(Metric(*server, "lander_envs_live"), 16.0);
  EXPECT_TRUE(UnaryClose(stub.get(), "a", a1).ok());
  EXPECT_TRUE(UnaryMake(stub.get(), "c", MakeRequestFor(5, 1)).ok())
      << "freed capacity is reusable";
  EXPECT_EQ(Metric(*server,
                   "lander_rpc_errors_total{code=\"RESOURCE_EXHAUSTED\",method=\"Make\","
                   "transport=\"unary\"}"),
            3.0);
}

TEST(ServerLifecycleTest, SessionEnvsAreFreedWhenTheStreamIsCancelled) {
  auto server = StartServerOrDie({"--max-envs", "8"});
  auto stub = NewStub(server->grpc_address());
  auto session = std::make_unique<SessionClient>(stub.get(), "s");
  v1::SessionResponse made = session->Call(AsSession(MakeRequestFor(8, 1)));
  ASSERT_TRUE(made.has_make());
  v1::ResetRequest reset;
  reset.set_vector_id(made.make().vector_id());
  ASSERT_TRUE(session->Call(AsSession(reset)).has_reset());
  EXPECT_EQ(Metric(*server, "lander_envs_live"), 8.0);
  EXPECT_EQ(Metric(*server, "lander_sessions_live"), 1.0);
  EXPECT_EQ(UnaryMake(stub.get(), "other", MakeRequestFor(1, 1)).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);

  // Cancel with a step in flight.
  ASSERT_TRUE(
      session->Send(AsSession(DiscreteStep(made.make().vector_id(), std::vector<int32_t>(8, 2)))));
  session->context()->TryCancel();
  session.reset();
  EXPECT_TRUE(WaitForMetric(*server, "lander_envs_live", 0.0));
  EXPECT_TRUE(WaitForMetric(*server, "lander_sessions_live", 0.0));
  EXPECT_TRUE(UnaryMake(stub.get(), "other", MakeRequestFor(8, 1)).ok());
}

// 32 clients at once, each on its own Session, each checked against its local twin.
TEST(ServerLifecycleTest, ManyConcurrentSessionsWithoutErrors) {
  auto server = StartServerOrDie();
  constexpr int kClients = 32;
  constexpr int kSteps = 60;
  constexpr int kEnvs = 4;
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int c = 0; c < 4; ++c) channels.push_back(ChannelTo(server->grpc_address()));
  std::atomic<int> failures{0};
  std::atomic<int> steps{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] {
      auto stub = v1::LanderService::NewStub(channels[i % channels.size()]);
      SessionClient session(stub.get(), "client-" + std::to_string(i));
      v1::MakeRequest make = MakeRequestFor(kEnvs, 1000 + i, i % 2 == 1);
      v1::SessionResponse r = session.Call(AsSession(make));
      if (!r.has_make()) {
        ++failures;
        return;
      }
      const uint64_t id = r.make().vector_id();
      auto local = LocalTwin(make);
      VectorStep expected;
      (void)local->Reset(ResetArgs{}, &expected);
      v1::ResetRequest reset;
      reset.set_vector_id(id);
      r = session.Call(AsSession(reset));
      if (!r.has_reset()) ++failures;
      std::mt19937 rng(i);
      for (int t = 0; t < kSteps; ++t) {
        if (make.options().continuous()) {
          std::uniform_real_distribution<float> d(-1, 1);
          std::vector<float> a(2 * kEnvs);
          for (auto& x : a) x = d(rng);
          (void)local->StepContinuous(a, &expected);
          r = session.Call(AsSession(ContinuousStep(id, a)));
        } else {
          std::uniform_int_distribution<int32_t> d(0, 3);
          std::vector<int32_t> a(kEnvs);
          for (auto& x : a) x = d(rng);
          (void)local->StepDiscrete(a, &expected);
          r = session.Call(AsSession(DiscreteStep(id, a)));
        }
        if (!r.has_step() ||
            !std::equal(expected.observations.begin(), expected.observations.end(),
                        r.step().observations().begin()) ||
            !std::equal(expected.rewards.begin(), expected.rewards.end(),
                        r.step().rewards().begin())) {
          ++failures;
          return;
        }
        ++steps;
      }
      if (!session.Finish().ok()) ++failures;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(steps.load(), kClients * kSteps);
  EXPECT_TRUE(WaitForMetric(*server, "lander_sessions_live", 0.0));
  EXPECT_EQ(Metric(*server, "lander_envs_live"), 0.0);
  EXPECT_EQ(Metric(*server, "lander_env_steps_total"), kClients * kSteps * kEnvs);
}

TEST(ServerLifecycleTest, MetricsCountTheWorkAndPassPromtool) {
  auto server = StartServerOrDie();
  auto stub = NewStub(server->grpc_address());
  SessionClient session(stub.get(), "m");
  v1::MakeRequest make = MakeRequestFor(4, 5);
  make.mutable_options()->set_max_episode_steps(30);
  v1::SessionResponse r = session.Call(AsSession(make));
  ASSERT_TRUE(r.has_make());
  const uint64_t id = r.make().vector_id();
  v1::ResetRequest reset;
  reset.set_vector_id(id);
  ASSERT_TRUE(session.Call(AsSession(reset)).has_reset());
  int episodes = 0;
  int truncated = 0;
  for (int t = 0; t < 100; ++t) {
    r = session.Call(AsSession(DiscreteStep(id, {0, 1, 2, 3})));
    ASSERT_TRUE(r.has_step());
    for (int i = 0; i < 4; ++i) {
      episodes += r.step().terminated(i) || r.step().truncated(i);
      truncated += r.step().truncated(i) && !r.step().terminated(i);
    }
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(UnaryStep(stub.get(), "m", DiscreteStep(id, {7, 0, 0, 0})).error_code(),
              grpc::StatusCode::INVALID_ARGUMENT);
  }
  std::string text;
  ASSERT_TRUE(ScrapeMetrics(server->metrics_address(), &text).ok());
  EXPECT_EQ(FindSample(text, "lander_env_steps_total"), 400.0);
  EXPECT_EQ(FindSample(text, "lander_env_resets_total"), 4.0);
  EXPECT_EQ(FindSample(text, "lander_step_batch_size_count"), 100.0);
  EXPECT_EQ(FindSample(text, "lander_step_batch_size_sum"), 400.0);
  EXPECT_EQ(FindSample(text, "lander_envs_live"), 4.0);
  EXPECT_EQ(FindSample(text, "lander_vectors_live"), 1.0);
  EXPECT_EQ(FindSample(text, "lander_sessions_live"), 1.0);
  EXPECT_EQ(FindSample(text,
                       "lander_rpc_duration_seconds_count{method=\"Step\","
                       "transport=\"session\"}"),
            100.0);
  EXPECT_EQ(FindSample(text,
                       "lander_rpc_errors_total{code=\"INVALID_ARGUMENT\",method=\"Step\","
                       "transport=\"unary\"}"),
            3.0);
  double counted = 0;
  for (const char* outcome : {"landed", "crashed", "out_of_bounds", "truncated"}) {
    counted += FindSample(text, std::string("lander_episodes_total{outcome=\"") + outcome + "\"}")
                   .value_or(-1000);
  }
  EXPECT_EQ(counted, episodes);
  EXPECT_GT(episodes, 4);
  EXPECT_EQ(FindSample(text, "lander_episodes_total{outcome=\"truncated\"}"), truncated);
  EXPECT_EQ(FindSample(text, "lander_episode_length_steps_count"), episodes);
  EXPECT_EQ(FindSample(text, "lander_episode_return_count"), episodes);
  EXPECT_EQ(FindSample(text, "lander_server_info{version=\"0.1.0\"}"), 1.0);

  const PromtoolVerdict promtool = PromtoolCheckMetrics(text);
  EXPECT_EQ(promtool.exit_code, 0) << "promtool check metrics:\n" << promtool.output;
  EXPECT_TRUE(session.Finish().ok());
}

// Random, half-valid and invalid requests of every kind, with vector ids that are live, closed
// or never existed (the generator learns the ids the server hands out).
class HostileRequests {
 public:
  explicit HostileRequests(uint64_t seed) : rng_(seed) {}

  v1::SessionRequest Next() {
    v1::SessionRequest r;
    switch (Pick(0, 6)) {
      case 0:
        RandomMake(r.mutable_make());
        break;
      case 1:
        RandomReset(r.mutable_reset());
        break;
      case 2:
      case 3:
        RandomStep(r.mutable_step());
        break;
      case 4:
        r.mutable_close()->set_vector_id(RandomId());
        break;
      case 5:
        r.mutable_render()->set_vector_id(RandomId());
        r.mutable_render()->set_env_index(Pick(-2, 40));
        r.mutable_render()->set_format(static_cast<v1::ImageFormat>(Pick(-1, 2)));
        break;
      default:
        break;  // empty request
    }
    return r;
  }

  void Learn(uint64_t id) { ids_.push_back(id); }

 private:
  static constexpr double kNasty[] = {0.0,
                                      -1.0,
                                      -10.0,
                                      -11.99,
                                      -12.0,
                                      5.0,
                                      1e300,
                                      -1e300,
                                      std::numeric_limits<double>::quiet_NaN(),
                                      std::numeric_limits<double>::infinity()};

  int Pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double Nasty() { return kNasty[Pick(0, 9)]; }
  uint64_t RandomId() { return ids_[Pick(0, static_cast<int>(ids_.size()) - 1)]; }

  void RandomMake(v1::MakeRequest* m) {
    m->set_num_envs(Pick(-2, 40));
    if (Pick(0, 1)) m->set_seed(rng_());
    m->set_autoreset_mode(static_cast<v1::AutoresetMode>(Pick(-1, 3)));
    auto* o = m->mutable_options();
    o->set_continuous(Pick(0, 1));
    if (Pick(0, 2) == 0) o->set_gravity(Nasty());
    o->set_enable_wind(Pick(0, 1));
    if (Pick(0, 2) == 0) o->set_wind_power(Nasty());
    if (Pick(0, 2) == 0) o->set_turbulence_power(Nasty());
    if (Pick(0, 2) == 0) o->set_max_episode_steps(Pick(-3, 50));
    o->set_render(Pick(0, 3) == 0);
  }

  void RandomReset(v1::ResetRequest* q) {
    q->set_vector_id(RandomId());
    if (Pick(0, 2) == 0) q->set_seed(rng_());
    for (int k = Pick(0, 3) == 0 ? Pick(0, 40) : 0; k > 0; --k) q->add_seeds(rng_());
    for (int k = Pick(0, 3) == 0 ? Pick(0, 40) : 0; k > 0; --k) q->add_mask(Pick(0, 1));
  }

  void RandomStep(v1::StepRequest* q) {
    q->set_vector_id(RandomId());
    for (int k = Pick(0, 40); k > 0; --k) q->add_discrete_actions(Pick(-2, 5));
    if (Pick(0, 2) == 0) {
      q->clear_discrete_actions();
      for (int k = Pick(0, 80); k > 0; --k) {
        q->add_continuous_actions(static_cast<float>(Nasty()));
      }
    }
  }

  std::mt19937_64 rng_;
  std::vector<uint64_t> ids_ = {0, 1, ~0ull};
};

// Whether `a` answers `q` in kind: the response of its request's type, or an error with a code
// and a message (an empty request must get an error).
bool AnswersInKind(const v1::SessionRequest& q, const v1::SessionResponse& a) {
  if (a.has_error()) return a.error().code() != 0 && !a.error().message().empty();
  switch (q.request_case()) {
    case v1::SessionRequest::kMake:
      return a.has_make();
    case v1::SessionRequest::kReset:
      return a.has_reset();
    case v1::SessionRequest::kStep:
      return a.has_step();
    case v1::SessionRequest::kClose:
      return a.has_close();
    case v1::SessionRequest::kRender:
      return a.has_render();
    default:
      return false;
  }
}

// Sends `q` as the unary call of its kind; nullopt for kinds the test does not send unary.
std::optional<grpc::Status> CallUnary(v1::LanderService::Stub* stub, const std::string& client,
                                      const v1::SessionRequest& q) {
  auto context = ClientContextFor(client);
  if (q.has_reset()) {
    v1::ResetResponse r;
    return stub->Reset(context.get(), q.reset(), &r);
  }
  if (q.has_step()) {
    v1::StepResponse r;
    return stub->Step(context.get(), q.step(), &r);
  }
  if (q.has_close()) {
    v1::CloseResponse r;
    return stub->Close(context.get(), q.close(), &r);
  }
  return std::nullopt;
}

// Calls `method` with bytes that are not a protobuf message; returns the call's status.
grpc::Status CallWithUndecodableBytes(const std::string& address, const std::string& method) {
  grpc::GenericStub generic(ChannelTo(address));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::CompletionQueue cq;
  const char garbage[] = "\xff\xff\xff\xff\x0f\x12\x34 not a message";
  grpc::Slice slice(garbage, sizeof garbage);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  grpc::Status status;
  auto call = generic.PrepareUnaryCall(&context, method, request, &cq);
  call->StartCall();
  call->Finish(&response, &status, nullptr);
  void* tag;
  bool ok;
  EXPECT_TRUE(cq.Next(&tag, &ok));
  return status;
}

// A hostile client: thousands of random, half-valid and invalid requests on a session and
// as unary calls, and undecodable bytes. Every request gets exactly one answer of its own kind
// or an error, the server keeps serving, and its accounting stays exact.
TEST(ServerLifecycleTest, RandomAndMalformedRequestsNeverHurtTheServer) {
  auto server = StartServerOrDie({"--max-envs", "256", "--max-batch", "32"});
  auto stub = NewStub(server->grpc_address());
  HostileRequests requests(20260101);
  {
    SessionClient session(stub.get(), "hostile");
    std::map<uint64_t, int> live;  // vectors of the session, with their sizes
    for (int i = 0; i < 1500; ++i) {
      const v1::SessionRequest q = requests.Next();
      const v1::SessionResponse a = session.Call(q);
      ASSERT_TRUE(AnswersInKind(q, a)) << q.DebugString() << " -> " << a.DebugString();
      if (a.has_make()) {
        requests.Learn(a.make().vector_id());
        live[a.make().vector_id()] = a.make().num_envs();
      }
      if (a.has_close()) live.erase(q.close().vector_id());
    }
    int expected_envs = 0;
    for (const auto& [id, n] : live) expected_envs += n;
    EXPECT_GT(live.size(), 0u);
    EXPECT_EQ(Metric(*server, "lander_envs_live"), expected_envs);
    // The same kind of traffic as unary calls from another client, which owns nothing.
    for (int i = 0; i < 300; ++i) {
      const std::optional<grpc::Status> status =
          CallUnary(stub.get(), "hostile-unary", requests.Next());
      if (!status) continue;
      EXPECT_EQ(status->error_code(), grpc::StatusCode::NOT_FOUND) << "not its vectors";
    }
    EXPECT_EQ(Metric(*server, "lander_envs_live"), expected_envs) << "no one else's envs moved";
    EXPECT_TRUE(session.Finish().ok());
  }
  EXPECT_FALSE(
      CallWithUndecodableBytes(server->grpc_address(), "/lander.v1.LanderService/Step").ok());
  EXPECT_TRUE(WaitForMetric(*server, "lander_envs_live", 0.0));
  EXPECT_EQ(HealthCheck(server->grpc_address(), ""), kServing);
  uint64_t id = 0;
  ASSERT_TRUE(UnaryMake(stub.get(), "fine", MakeRequestFor(32, 1), &id).ok());
  EXPECT_TRUE(UnaryReset(stub.get(), "fine", id).ok());
  EXPECT_TRUE(UnaryStep(stub.get(), "fine", DiscreteStep(id, std::vector<int32_t>(32, 1))).ok());
}

// A grpc.health.v1 Watch stream of the server's overall status.
class HealthWatch {
 public:
  explicit HealthWatch(const std::string& address) : stub_(ChannelTo(address)) {
    call_ = stub_.PrepareCall(&context_, "/grpc.health.v1.Health/Watch", &cq_);
    call_->StartCall(nullptr);
    if (!NextOk()) return;
    call_->WriteLast(google::protobuf::StringValue(), grpc::WriteOptions(), nullptr);
    started_ = NextOk();
  }
  ~HealthWatch() {
    context_.TryCancel();
    grpc::Status status;
    call_->Finish(&status, nullptr);
    NextOk();
  }
  HealthWatch(const HealthWatch&) = delete;
  HealthWatch& operator=(const HealthWatch&) = delete;

  bool started() const { return started_; }

  // Blocks for the next status the stream reports; nullopt once the stream has ended.
  std::optional<int> Read() {
    google::protobuf::Int32Value status;
    call_->Read(&status, nullptr);
    if (!NextOk()) return std::nullopt;
    return status.value();
  }

 private:
  bool NextOk() {
    void* tag;
    bool ok = false;
    return cq_.Next(&tag, &ok) && ok;
  }

  HealthStub stub_;
  grpc::ClientContext context_;
  grpc::CompletionQueue cq_;
  std::unique_ptr<
      grpc::ClientAsyncReaderWriter<google::protobuf::StringValue, google::protobuf::Int32Value>>
      call_;
  bool started_ = false;
};

// Steps an 8-env vector on a session until the stream is cut or `stop` is set; every reply
// that arrives must be a step. Thread-safe counters, read while Run runs on another thread.
struct SessionStepper {
  std::atomic<int> steps{0};
  std::atomic<int> errors{0};

  void Run(v1::LanderService::Stub* stub, const std::atomic<bool>& stop) {
    SessionClient session(stub, "drain");
    const v1::SessionResponse made = session.Call(AsSession(MakeRequestFor(8, 1)));
    if (!made.has_make()) {
      ++errors;
      return;
    }
    const uint64_t id = made.make().vector_id();
    v1::ResetRequest reset;
    reset.set_vector_id(id);
    session.Call(AsSession(reset));
    while (!stop.load()) {
      if (!session.Send(AsSession(DiscreteStep(id, std::vector<int32_t>(8, 0))))) break;
      v1::SessionResponse reply;
      if (!session.Receive(&reply)) break;
      ++(reply.has_step() ? steps : errors);
    }
  }
};

// Unary steps of 1,024 envs, each several milliseconds of physics, one after another until
// one is refused or `stop` is set. MarkTheCallInFlight picks the call running at a moment, to
// check afterwards how it ended. Calls refused during a drain may be UNAVAILABLE, or
// CANCELLED when they race the server's GOAWAY; any other error is a failure.
class UnaryStepper {
 public:
  std::atomic<int> calls_started{0};
  std::atomic<int> ok{0};
  std::atomic<int> unexpected{0};
  std::atomic<int> in_flight_code{-1};  // the code of the call marked in flight

  void Run(v1::LanderService::Stub* stub, const std::atomic<bool>& stop) {
    uint64_t id = 0;
    if (!UnaryMake(stub, "drain-unary", MakeRequestFor(1024, 2), &id).ok()) return;
    (void)UnaryReset(stub, "drain-unary", id);
    const v1::StepRequest step = DiscreteStep(id, std::vector<int32_t>(1024, 0));
    while (!stop.load()) {
      const int index = calls_started.load();
      call_started_ns_ = NowNs();
      in_call_ = true;
      const grpc::Status s = UnaryStep(stub, "drain-unary", step);
      in_call_ = false;
      calls_started = index + 1;
      if (index == in_flight_call_.load()) in_flight_code = s.error_code();
      if (s.ok()) {
        ++ok;
        continue;
      }
      if (s.error_code() != grpc::StatusCode::UNAVAILABLE &&
          s.error_code() != grpc::StatusCode::CANCELLED) {
        ++unexpected;
        ADD_FAILURE() << "unary step ended with " << s.error_code() << ": " << s.error_message();
      }
      break;
    }
  }

  // Waits (at most 5 s) until a call has been running for 2 ms, so that the server is
  // executing it, and marks that call as the one in flight.
  void MarkTheCallInFlight() {
    const auto give_up = Clock::now() + milliseconds(5000);
    while (!(in_call_.load() && NowNs() - call_started_ns_.load() > 2'000'000) &&
           Clock::now() < give_up) {
      std::this_thread::yield();
    }
    in_flight_call_ = calls_started.load();
  }

 private:
  static int64_t NowNs() { return Clock::now().time_since_epoch().count(); }

  std::atomic<bool> in_call_{false};
  std::atomic<int64_t> call_started_ns_{0};
  std::atomic<int> in_flight_call_{-1};
};

// SIGTERM while a session streams and unary calls run: health turns NOT_SERVING, in-flight
// calls finish within the grace period, and the server exits 0.
TEST(ServerLifecycleTest, GracefulShutdownWithCallsInFlight) {
  auto server = StartServerOrDie({"--grace-period", "1.5", "--max-batch", "1024"});
  auto stub = NewStub(server->grpc_address());
  HealthWatch watch(server->grpc_address());
  ASSERT_TRUE(watch.started());
  EXPECT_EQ(watch.Read(), kServing);

  std::atomic<bool> stop{false};
  SessionStepper session;
  UnaryStepper unary;
  std::thread session_thread([&] { session.Run(stub.get(), stop); });
  std::thread unary_thread([&] { unary.Run(stub.get(), stop); });
  // Both loops must be under way before SIGTERM. A 1,024-env Make, Reset and first Step take
  // a few hundred ms in Release, several times that under a sanitizer or on a loaded machine.
  const auto warm_up_deadline = Clock::now() + milliseconds(20000);
  while ((session.steps.load() == 0 || unary.calls_started.load() == 0) &&
         Clock::now() < warm_up_deadline) {
    std::this_thread::sleep_for(milliseconds(10));
  }
  const bool warmed_up = session.steps.load() > 0 && unary.calls_started.load() > 0;
  unary.MarkTheCallInFlight();
  const auto sigterm_at = Clock::now();
  server->Signal(SIGTERM);

  const std::optional<int> draining = watch.Read();
  const std::optional<int> exit_code = server->Wait(milliseconds(8000));
  const double took = std::chrono::duration<double>(Clock::now() - sigterm_at).count();
  stop = true;
  session_thread.join();
  unary_thread.join();
  ASSERT_TRUE(warmed_up) << "the session and the unary calls did not start within 20 s";
  EXPECT_EQ(draining, kNotServing) << "the Watch stream should report NOT_SERVING before it ends";
  ASSERT_TRUE(exit_code.has_value()) << "server still running after SIGTERM";
  EXPECT_EQ(*exit_code, 0);
  EXPECT_LT(took, 1.5 + 2.0) << "drain must end within the grace period";
  EXPECT_EQ(session.errors.load(), 0);
  EXPECT_EQ(unary.unexpected.load(), 0);
  EXPECT_GT(unary.ok.load(), 0);
  EXPECT_EQ(unary.in_flight_code.load(), 0) << "the unary call in flight at SIGTERM must complete";
}

}  // namespace
}  // namespace lander::testing
