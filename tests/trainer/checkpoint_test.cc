// Copyright 2026 The Lunar Lander Service Authors.
//
// The checkpoint file: round trip, atomic replacement, and a clear error for every way a file
// can be wrong (missing, foreign, another format version, truncated, damaged).

#include "trainer/checkpoint.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace lander::trainer {
namespace {

namespace fs = std::filesystem;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("lander_ckpt_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "c.bin").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  static Checkpoint Sample() {
    Checkpoint c;
    c.header = {{"preset", "fast"}, {"counters", {{"env_steps", 123}}}};
    nn::Matrix<float> w(3, 2);
    w << 1, 2, 3, 4, 5, 6;
    c.tensors["actor/0/weight"] = w;
    c.tensors["log_std"] = nn::Matrix<float>::Constant(2, 1, -0.5f);
    return c;
  }

  std::string ReadBytes() const {
    std::ifstream in(path_, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  void WriteBytes(const std::string& bytes) const {
    std::ofstream(path_, std::ios::binary | std::ios::trunc) << bytes;
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(CheckpointTest, RoundTripsHeaderAndTensorsExactly) {
  const Checkpoint c = Sample();
  ASSERT_TRUE(WriteCheckpoint(path_, c).ok());
  Checkpoint back;
  ASSERT_TRUE(ReadCheckpoint(path_, &back).ok());
  EXPECT_EQ(back.header, c.header);
  ASSERT_EQ(back.tensors.size(), 2u);
  EXPECT_EQ(back.tensors.at("actor/0/weight"), c.tensors.at("actor/0/weight"));
  EXPECT_EQ(back.tensors.at("log_std"), c.tensors.at("log_std"));
  EXPECT_EQ(ReadBytes().substr(0, 8), "LANDERCK");
}

// An empty tensor (found by fuzz_checkpoint: reading it copied from a null pointer, which
// UBSan reports) reads back as an empty tensor of the same shape.
TEST_F(CheckpointTest, RoundTripsAnEmptyTensor) {
  Checkpoint c = Sample();
  c.tensors["empty"] = nn::Matrix<float>(0, 3);
  ASSERT_TRUE(WriteCheckpoint(path_, c).ok());
  Checkpoint back;
  ASSERT_TRUE(ReadCheckpoint(path_, &back).ok());
  ASSERT_EQ(back.tensors.count("empty"), 1u);
  EXPECT_EQ(back.tensors.at("empty").rows(), 0);
  EXPECT_EQ(back.tensors.at("empty").cols(), 3);
}

TEST_F(CheckpointTest, ReplacesAtomicallyAndLeavesNoTemporaryFile) {
  Checkpoint c = Sample();
  ASSERT_TRUE(WriteCheckpoint(path_, c).ok());
  c.header["counters"]["env_steps"] = 456;
  ASSERT_TRUE(WriteCheckpoint(path_, c).ok());
  Checkpoint back;
  ASSERT_TRUE(ReadCheckpoint(path_, &back).ok());
  EXPECT_EQ(back.header["counters"]["env_steps"], 456);
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    ++files;
    EXPECT_EQ(entry.path().filename(), "c.bin");
  }
  EXPECT_EQ(files, 1);
}

TEST_F(CheckpointTest, WriteIntoAMissingFolderIsAnError) {
  const Status s = WriteCheckpoint((dir_ / "no" / "such" / "c.bin").string(), Sample());
  EXPECT_EQ(s.code(), StatusCode::kInternal);
  EXPECT_NE(s.message().find("cannot write checkpoint"), std::string::npos);
}

TEST_F(CheckpointTest, MissingFileIsNotFound) {
  Checkpoint c;
  const Status s = ReadCheckpoint((dir_ / "absent.bin").string(), &c);
  EXPECT_EQ(s.code(), StatusCode::kNotFound);
  EXPECT_NE(s.message().find("absent.bin"), std::string::npos);
}

TEST_F(CheckpointTest, ForeignFileIsInvalidArgument) {
  WriteBytes("PNG\x89 this is not a checkpoint at all");
  Checkpoint c;
  const Status s = ReadCheckpoint(path_, &c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("not a lander-train checkpoint"), std::string::npos);
}

TEST_F(CheckpointTest, OtherFormatVersionIsFailedPrecondition) {
  ASSERT_TRUE(WriteCheckpoint(path_, Sample()).ok());
  std::string bytes = ReadBytes();
  bytes[8] = 7;  // format version 7
  WriteBytes(bytes);
  Checkpoint c;
  const Status s = ReadCheckpoint(path_, &c);
  EXPECT_EQ(s.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("format version 7"), std::string::npos) << s.ToString();
}

TEST_F(CheckpointTest, TruncatedFileIsDataLoss) {
  ASSERT_TRUE(WriteCheckpoint(path_, Sample()).ok());
  const std::string bytes = ReadBytes();
  for (size_t keep : {size_t{10}, size_t{20}, bytes.size() / 2, bytes.size() - 1}) {
    WriteBytes(bytes.substr(0, keep));
    Checkpoint c;
    EXPECT_EQ(ReadCheckpoint(path_, &c).code(), StatusCode::kDataLoss) << "kept " << keep;
  }
}

TEST_F(CheckpointTest, FlippedByteIsDataLoss) {
  ASSERT_TRUE(WriteCheckpoint(path_, Sample()).ok());
  std::string bytes = ReadBytes();
  bytes[bytes.size() - 10] ^= 0x40;  // inside the last tensor's data
  WriteBytes(bytes);
  Checkpoint c;
  const Status s = ReadCheckpoint(path_, &c);
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_NE(s.message().find("corrupt"), std::string::npos);
}

TEST_F(CheckpointTest, RestoreTensorChecksNameAndShape) {
  const Checkpoint c = Sample();
  nn::Matrix<float> right(3, 2), wrong(2, 3);
  EXPECT_TRUE(RestoreTensor(c, "actor/0/weight", &right).ok());
  EXPECT_EQ(right, c.tensors.at("actor/0/weight"));
  const Status shape = RestoreTensor(c, "actor/0/weight", &wrong);
  EXPECT_EQ(shape.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(shape.message().find("3x2"), std::string::npos);
  EXPECT_EQ(RestoreTensor(c, "critic/0/weight", &right).code(), StatusCode::kNotFound);
}

TEST_F(CheckpointTest, CompareIgnoresOnlyWallClockFields) {
  Checkpoint a = Sample(), b = Sample();
  a.header["counters"]["wall_seconds"] = 1.5;
  b.header["counters"]["wall_seconds"] = 9.25;
  b.header["counters"]["solved_at_wall_seconds"] = 3.0;
  EXPECT_TRUE(CompareCheckpoints(a, b).ok());

  b.header["counters"]["env_steps"] = 124;
  const Status header = CompareCheckpoints(a, b);
  EXPECT_EQ(header.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(header.message().find("env_steps"), std::string::npos) << header.ToString();

  b = Sample();
  b.tensors["log_std"](1, 0) = std::nextafter(-0.5f, 0.0f);  // one ulp
  const Status tensor = CompareCheckpoints(a, b);
  EXPECT_NE(tensor.message().find("log_std"), std::string::npos) << tensor.ToString();

  b = Sample();
  b.tensors["extra"] = nn::Matrix<float>::Zero(1, 1);
  EXPECT_FALSE(CompareCheckpoints(a, b).ok());
  EXPECT_FALSE(CompareCheckpoints(b, a).ok());
}

}  // namespace
}  // namespace lander::trainer
