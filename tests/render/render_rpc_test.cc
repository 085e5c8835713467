// Copyright 2026 The Lunar Lander Service Authors.
//
// The Render RPC over a real lander-server on loopback, unary and in a Session stream: frames of
// a render=true vector are Gymnasium-style 600 x 400 pictures, identical to what lander_render
// draws for an in-process twin fed the same seed and actions (particles included, which also
// shows the server ages them once per Render); vectors made without render are refused.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "lander/v1/lander.grpc.pb.h"
#include "server/render/frame_renderer.h"
#include "server/render/png_codec.h"
#include "server/sim/heuristic.h"
#include "server/sim/lunar_lander.h"
#include "tests/support/server_process.h"

namespace lander {
namespace {

constexpr char kClientId[] = "render-test";
constexpr uint64_t kSeed = 21;

class RenderRpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Status started = testing::ServerProcess::Start({"--workers", "2"}, &server_);
    ASSERT_TRUE(started.ok()) << started.ToString();
    stub_ = v1::LanderService::NewStub(
        grpc::CreateChannel(server_->grpc_address(), grpc::InsecureChannelCredentials()));
  }

  std::unique_ptr<grpc::ClientContext> Context() const {
    auto context = std::make_unique<grpc::ClientContext>();
    context->AddMetadata("x-lander-client-id", kClientId);
    context->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    return context;
  }

  uint64_t Make(bool render, int num_envs) {
    v1::MakeRequest request;
    request.mutable_options()->set_render(render);
    request.set_num_envs(num_envs);
    request.set_seed(kSeed);
    request.set_autoreset_mode(v1::AUTORESET_MODE_DISABLED);
    v1::MakeResponse response;
    const grpc::Status status = stub_->Make(Context().get(), request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.vector_id();
  }

  grpc::Status Render(uint64_t id, int env_index, v1::ImageFormat format,
                      v1::RenderResponse* response) {
    v1::RenderRequest request;
    request.set_vector_id(id);
    request.set_env_index(env_index);
    request.set_format(format);
    return stub_->Render(Context().get(), request, response);
  }

  std::unique_ptr<testing::ServerProcess> server_;
  std::unique_ptr<v1::LanderService::Stub> stub_;
};

render::RgbFrame Decode(const v1::RenderResponse& response) {
  render::RgbFrame frame;
  EXPECT_EQ(response.width(), 600);
  EXPECT_EQ(response.height(), 400);
  if (response.format() == v1::IMAGE_FORMAT_PNG) {
    const Status s = render::DecodePng(response.data(), &frame);
    EXPECT_TRUE(s.ok()) << s.ToString();
  } else {
    EXPECT_EQ(response.data().size(), 600u * 400 * 3);
    frame.Resize(response.width(), response.height());
    std::copy(response.data().begin(), response.data().end(), frame.pixels.begin());
  }
  return frame;
}

TEST_F(RenderRpcTest, UnaryFramesMatchAnInProcessTwin) {
  const uint64_t id = Make(true, 2);
  // Env 1 of the vector is seeded kSeed + 1; the twin is the same env in-process.
  EnvOptions options;
  options.render = true;
  LunarLander twin(options);
  Observation obs = twin.Reset(kSeed + 1);
  render::FrameRenderer renderer;

  v1::ResetRequest reset;
  reset.set_vector_id(id);
  v1::ResetResponse reset_response;
  ASSERT_TRUE(stub_->Reset(Context().get(), reset, &reset_response).ok());

  int frames = 0;
  for (int t = 0; t < 40; ++t) {
    const int action = HeuristicDiscreteAction(obs);
    StepResult result;
    ASSERT_TRUE(twin.StepDiscrete(action, &result).ok());
    obs = result.observation;
    v1::StepRequest step;
    step.set_vector_id(id);
    step.add_discrete_actions(0);
    step.add_discrete_actions(action);
    v1::StepResponse step_response;
    ASSERT_TRUE(stub_->Step(Context().get(), step, &step_response).ok());
    ASSERT_EQ(step_response.observations(8), obs[0]) << "remote and twin agree";
    if (t % 10 != 9) continue;
    const v1::ImageFormat format = t % 20 == 9 ? v1::IMAGE_FORMAT_PNG : v1::IMAGE_FORMAT_RGB;
    v1::RenderResponse response;
    const grpc::Status status = Render(id, 1, format, &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_EQ(response.format(), format);
    const render::RgbFrame remote = Decode(response);
    render::RgbFrame local;
    ASSERT_TRUE(renderer.Render(&twin, &local).ok());
    EXPECT_EQ(remote.pixels, local.pixels) << "frame after step " << t + 1;
    ++frames;
  }
  EXPECT_EQ(frames, 4);
  EXPECT_FALSE(twin.particles().empty()) << "the frames had particles to compare";
  v1::CloseRequest close;
  close.set_vector_id(id);
  v1::CloseResponse closed;
  EXPECT_TRUE(stub_->Close(Context().get(), close, &closed).ok());
}

TEST_F(RenderRpcTest, RefusedWithoutRenderOrBeforeReset) {
  const uint64_t plain = Make(false, 1);
  v1::RenderResponse response;
  grpc::Status status = Render(plain, 0, v1::IMAGE_FORMAT_PNG, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("render = true"), std::string::npos)
      << status.error_message();

  const uint64_t drawn = Make(true, 1);
  status = Render(drawn, 0, v1::IMAGE_FORMAT_PNG, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("before reset"), std::string::npos)
      << status.error_message();
}

TEST_F(RenderRpcTest, RendersInASessionStream) {
  auto context = Context();
  auto stream = stub_->Session(context.get());
  auto call = [&](const v1::SessionRequest& request) {
    v1::SessionResponse response;
    EXPECT_TRUE(stream->Write(request));
    EXPECT_TRUE(stream->Read(&response));
    return response;
  };
  v1::SessionRequest request;
  auto* make = request.mutable_make();
  make->set_num_envs(1);
  make->set_seed(kSeed);
  v1::SessionResponse response = call(request);
  ASSERT_TRUE(response.has_make()) << response.DebugString();
  const uint64_t plain = response.make().vector_id();
  make->mutable_options()->set_render(true);
  response = call(request);
  ASSERT_TRUE(response.has_make()) << response.DebugString();
  const uint64_t drawn = response.make().vector_id();

  request.Clear();
  request.mutable_reset()->set_vector_id(drawn);
  ASSERT_TRUE(call(request).has_reset());
  request.Clear();
  request.mutable_render()->set_vector_id(drawn);
  request.mutable_render()->set_format(v1::IMAGE_FORMAT_PNG);
  response = call(request);
  ASSERT_TRUE(response.has_render()) << response.DebugString();
  const render::RgbFrame remote = Decode(response.render());

  EnvOptions options;
  options.render = true;
  LunarLander twin(options);
  twin.Reset(kSeed);
  render::FrameRenderer renderer;
  render::RgbFrame local;
  ASSERT_TRUE(renderer.Render(&twin, &local).ok());
  EXPECT_EQ(remote.pixels, local.pixels);

  // A vector made without render: an in-band FAILED_PRECONDITION, and the stream goes on.
  request.mutable_render()->set_vector_id(plain);
  response = call(request);
  ASSERT_TRUE(response.has_error()) << response.DebugString();
  EXPECT_EQ(response.error().code(), static_cast<int>(grpc::StatusCode::FAILED_PRECONDITION));
  request.mutable_render()->set_vector_id(drawn);
  EXPECT_TRUE(call(request).has_render());

  stream->WritesDone();
  v1::SessionResponse extra;
  EXPECT_FALSE(stream->Read(&extra));
  EXPECT_TRUE(stream->Finish().ok());
}

}  // namespace
}  // namespace lander
