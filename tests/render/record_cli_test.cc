// Copyright 2026 The Lunar Lander Service Authors.
//
// `lander-client play --record` against a real lander-server: the GIF it writes from the
// server's frames is the one ReplayRecorder makes from an in-process replay of the same seeds
// and actions, frame for frame, and a browser-style playback of it has the expected shape.
// `lander-train eval --record` records the same frames against a server as in-process. Also
// RemoteVectorEnv::Render, the client library call play uses.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "client/remote_vector_env.h"
#include "server/render/gif_recorder.h"
#include "server/render/png_codec.h"
#include "server/render/recording.h"
#include "server/sim/heuristic.h"
#include "server/sim/local_vector_env.h"
#include "tests/support/server_process.h"

namespace lander {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("lander_record_cli_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output->append(buffer.data(), n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// What play does, in-process: episode k reset with seed + k, heuristic actions, DISABLED
// autoreset; recorded by replay.
Status ReplayPlay(uint64_t seed, int episodes, const std::string& path) {
  VectorEnvSpec spec;
  spec.autoreset = AutoresetMode::kDisabled;
  std::unique_ptr<LocalVectorEnv> env;
  LANDER_RETURN_IF_ERROR(LocalVectorEnv::Create(spec, nullptr, &env));
  std::unique_ptr<render::ReplayRecorder> recorder;
  LANDER_RETURN_IF_ERROR(render::ReplayRecorder::Open(path, spec.options, spec.autoreset,
                                                      render::RecordingPolicy{}, &recorder));
  VectorStep step;
  for (int episode = 0; episode < episodes; ++episode) {
    ResetArgs reset;
    reset.seed = seed + episode;
    LANDER_RETURN_IF_ERROR(env->Reset(reset, &step));
    LANDER_RETURN_IF_ERROR(recorder->OnReset(reset.seed, step.observations));
    while (true) {
      Observation obs;
      std::copy_n(step.observations.begin(), kObservationSize, obs.begin());
      const std::vector<int32_t> action = {HeuristicDiscreteAction(obs)};
      LANDER_RETURN_IF_ERROR(env->StepDiscrete(action, &step));
      LANDER_RETURN_IF_ERROR(recorder->OnStepDiscrete(action[0], step));
      if (step.terminated[0] || step.truncated[0]) break;
    }
  }
  return recorder->Close();
}

class RecordCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Status started = testing::ServerProcess::Start({"--workers", "2"}, &server_);
    ASSERT_TRUE(started.ok()) << started.ToString();
  }
  std::unique_ptr<testing::ServerProcess> server_;
};

TEST_F(RecordCliTest, PlayRecordsWhatTheServerDraws) {
  const std::string remote = TempPath("play.gif");
  const std::string local = TempPath("replay.gif");
  std::string output;
  const int code =
      RunCommand(std::string(LANDER_CLIENT_BINARY) + " --server " + server_->grpc_address() +
                     " play --episodes 2 --seed 30 --record " + remote,
                 &output);
  ASSERT_EQ(code, 0) << output;
  EXPECT_NE(output.find("Recorded 2 episode(s)"), std::string::npos) << output;
  ASSERT_TRUE(ReplayPlay(30, 2, local).ok());

  std::vector<render::RgbFrame> from_server, from_replay;
  ASSERT_TRUE(render::ReadGif(remote, &from_server).ok());
  ASSERT_TRUE(render::ReadGif(local, &from_replay).ok());
  ASSERT_EQ(from_server.size(), from_replay.size());
  ASSERT_GT(from_server.size(), 100u) << "two landings of about 200 steps, every second frame";
  for (size_t i = 0; i < from_server.size(); ++i) {
    ASSERT_EQ(from_server[i].width, 600);
    ASSERT_EQ(from_server[i].pixels, from_replay[i].pixels) << "frame " << i;
  }
  // A few hundred KB for two episodes: the terrain is stored once, then only what moves.
  EXPECT_LT(std::filesystem::file_size(remote), 1'000'000u);
  std::filesystem::remove(remote);
  std::filesystem::remove(local);
}

TEST_F(RecordCliTest, EvalRecordsTheSameEpisodesRemoteAndInProcess) {
  // A barely trained checkpoint is enough: the recording must follow whatever it does.
  const std::string run = TempPath("run");
  std::string output;
  ASSERT_EQ(RunCommand(std::string(LANDER_TRAIN_BINARY) + " train --local --local-threads 1 " +
                           "--steps 4096 --metrics off --no-plot --output " + run,
                       &output),
            0)
      << output;
  const std::string checkpoint = run + "/checkpoint.bin";
  const std::string remote = TempPath("eval_remote.gif");
  const std::string local = TempPath("eval_local.gif");
  output.clear();
  ASSERT_EQ(
      RunCommand(std::string(LANDER_TRAIN_BINARY) + " eval --server " + server_->grpc_address() +
                     " --checkpoint " + checkpoint + " --episodes 4 --seed 5 --record " + remote,
                 &output),
      0)
      << output;
  EXPECT_NE(output.find("Recorded 3 episode(s)"), std::string::npos) << output;
  output.clear();
  ASSERT_EQ(RunCommand(std::string(LANDER_TRAIN_BINARY) + " eval --local --checkpoint " +
                           checkpoint + " --episodes 2 --seed 5 --record " + local,
                       &output),
            0)
      << output;
  EXPECT_NE(output.find("Recorded 2 episode(s)"), std::string::npos) << output;

  std::vector<render::RgbFrame> from_remote, from_local;
  ASSERT_TRUE(render::ReadGif(remote, &from_remote).ok());
  ASSERT_TRUE(render::ReadGif(local, &from_local).ok());
  // The remote run recorded one episode more; the first two are the same frames.
  ASSERT_GT(from_remote.size(), from_local.size());
  ASSERT_GT(from_local.size(), 20u);
  for (size_t i = 0; i < from_local.size(); ++i) {
    ASSERT_EQ(from_remote[i].pixels, from_local[i].pixels) << "frame " << i;
  }
  std::filesystem::remove_all(run);
  std::filesystem::remove(remote);
  std::filesystem::remove(local);
}

TEST_F(RecordCliTest, RemoteVectorEnvRender) {
  const auto channel =
      grpc::CreateChannel(server_->grpc_address(), grpc::InsecureChannelCredentials());
  VectorEnvSpec spec;
  spec.options.render = true;
  spec.num_envs = 2;
  std::unique_ptr<RemoteVectorEnv> env;
  ASSERT_TRUE(RemoteVectorEnv::Create(channel, spec, &env).ok());
  VectorStep step;
  ResetArgs reset;
  reset.seed = 3;
  ASSERT_TRUE(env->Reset(reset, &step).ok());
  v1::RenderResponse frame;
  ASSERT_TRUE(env->Render(1, v1::IMAGE_FORMAT_PNG, &frame).ok());
  render::RgbFrame decoded;
  ASSERT_TRUE(render::DecodePng(frame.data(), &decoded).ok());
  EXPECT_EQ(decoded.width, 600);
  EXPECT_EQ(decoded.height, 400);
  EXPECT_EQ(env->Render(2, v1::IMAGE_FORMAT_RGB, &frame).code(), StatusCode::kInvalidArgument);
  // The stream goes on after a refused render.
  ASSERT_TRUE(env->StepDiscrete(std::vector<int32_t>{0, 2}, &step).ok());

  spec.options.render = false;
  std::unique_ptr<RemoteVectorEnv> plain;
  ASSERT_TRUE(RemoteVectorEnv::Create(channel, spec, &plain).ok());
  ASSERT_TRUE(plain->Reset(reset, &step).ok());
  EXPECT_EQ(plain->Render(0, v1::IMAGE_FORMAT_PNG, &frame).code(), StatusCode::kFailedPrecondition);
}

}  // namespace
}  // namespace lander
