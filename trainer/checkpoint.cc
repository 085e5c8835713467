// Copyright 2026 The Lunar Lander Service Authors.

#include "trainer/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string_view>
#include <vector>

namespace lander::trainer {
namespace {

constexpr char kMagic[8] = {'L', 'A', 'N', 'D', 'E', 'R', 'C', 'K'};

template <typename U>
void Put(std::string* out, U value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(U));
}

// Reads fixed-size fields off a byte range, failing (not crashing) on a short buffer.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename U>
  bool Get(U* value) {
    if (bytes_.size() - pos_ < sizeof(U)) return false;
    std::memcpy(value, bytes_.data() + pos_, sizeof(U));
    pos_ += sizeof(U);
    return true;
  }
  bool GetBytes(size_t n, std::string_view* out) {
    if (bytes_.size() - pos_ < n) return false;
    *out = bytes_.substr(pos_, n);
    pos_ += n;
    return true;
  }
  bool done() const { return pos_ == bytes_.size(); }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

uint32_t Crc32(std::string_view bytes) {
  return static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

}  // namespace

Status WriteCheckpoint(const std::string& path, const Checkpoint& checkpoint) {
  std::string bytes(kMagic, sizeof(kMagic));
  Put<uint32_t>(&bytes, kCheckpointFormatVersion);
  const std::string json = checkpoint.header.dump();
  Put<uint64_t>(&bytes, json.size());
  bytes += json;
  Put<uint32_t>(&bytes, static_cast<uint32_t>(checkpoint.tensors.size()));
  for (const auto& [name, m] : checkpoint.tensors) {
    Put<uint32_t>(&bytes, static_cast<uint32_t>(name.size()));
    bytes += name;
    Put<uint32_t>(&bytes, static_cast<uint32_t>(m.rows()));
    Put<uint32_t>(&bytes, static_cast<uint32_t>(m.cols()));
    bytes.append(reinterpret_cast<const char*>(m.data()), m.size() * sizeof(float));
  }
  Put<uint32_t>(&bytes, Crc32(bytes));

  const std::filesystem::path target(path);
  const std::string temp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return Status::Internal("cannot write checkpoint " + temp + ": " + std::strerror(errno));
  }
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string error = std::strerror(errno);
      ::close(fd);
      ::unlink(temp.c_str());
      return Status::Internal("cannot write checkpoint " + temp + ": " + error);
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string error = std::strerror(errno);
    ::unlink(temp.c_str());
    return Status::Internal("cannot flush checkpoint " + temp + ": " + error);
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string error = std::strerror(errno);
    ::unlink(temp.c_str());
    return Status::Internal("cannot rename " + temp + " to " + path + ": " + error);
  }
  // Make the rename itself durable.
  const std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
  return Status::Ok();
}

// True if every floating-point number in `j` is finite and below 2^31 in magnitude. Settings
// and counters are read with nlohmann's get<int>/get<int64_t>, which casts a float value, and
// that cast is undefined for a value out of the target's range; no writer stores such a float.
bool FloatsInIntRange(const nlohmann::json& j) {
  if (j.is_number_float()) {
    const double x = j.get<double>();
    return std::isfinite(x) && std::fabs(x) < 2147483648.0;
  }
  if (j.is_structured()) {
    for (const auto& element : j) {
      if (!FloatsInIntRange(element)) return false;
    }
  }
  return true;
}

Status ReadCheckpoint(const std::string& path, Checkpoint* checkpoint) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return Status::NotFound("cannot open checkpoint " + path + ": " + std::strerror(errno));
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string corrupt = "checkpoint " + path + " is corrupt: ";
  if (bytes.size() < sizeof(kMagic) || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return Status::InvalidArgument(path + " is not a lander-train checkpoint (no LANDERCK header)");
  }
  Reader header(std::string_view(bytes).substr(sizeof(kMagic)));
  uint32_t version = 0;
  if (!header.Get(&version)) return Status::DataLoss(corrupt + "truncated header");
  if (version != kCheckpointFormatVersion) {
    return Status::FailedPrecondition(
        "checkpoint " + path + " has format version " + std::to_string(version) +
        ", but this lander-train reads version " + std::to_string(kCheckpointFormatVersion) +
        "; use the lander-train that wrote it");
  }
  if (bytes.size() < sizeof(kMagic) + 4 + 4) return Status::DataLoss(corrupt + "truncated");
  const std::string_view body(bytes.data(), bytes.size() - 4);
  uint32_t stored_crc = 0;
  std::memcpy(&stored_crc, bytes.data() + bytes.size() - 4, 4);
  if (Crc32(body) != stored_crc) {
    return Status::DataLoss(corrupt + "CRC mismatch (the file was truncated or damaged)");
  }

  Reader r(body.substr(sizeof(kMagic) + 4));
  uint64_t json_size = 0;
  std::string_view json;
  if (!r.Get(&json_size) || !r.GetBytes(json_size, &json)) {
    return Status::DataLoss(corrupt + "bad header length");
  }
  Checkpoint result;
  result.header = nlohmann::json::parse(json, nullptr, /*allow_exceptions=*/false);
  if (result.header.is_discarded()) return Status::DataLoss(corrupt + "header is not JSON");
  if (!result.header.is_object()) return Status::DataLoss(corrupt + "header is not an object");
  if (!FloatsInIntRange(result.header)) {
    return Status::DataLoss(corrupt +
                            "header holds a number that is not finite or of magnitude "
                            "2^31 or more, which no setting takes");
  }
  uint32_t count = 0;
  if (!r.Get(&count)) return Status::DataLoss(corrupt + "missing tensor count");
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t name_size = 0, rows = 0, cols = 0;
    std::string_view name, data;
    if (!r.Get(&name_size) || !r.GetBytes(name_size, &name) || !r.Get(&rows) || !r.Get(&cols) ||
        !r.GetBytes(static_cast<size_t>(rows) * cols * sizeof(float), &data)) {
      return Status::DataLoss(corrupt + "tensor " + std::to_string(i) + " is cut short");
    }
    nn::Matrix<float> m(rows, cols);
    // An empty tensor (0 rows or columns) has no storage: memcpy must not see its null data().
    if (!data.empty()) std::memcpy(m.data(), data.data(), data.size());
    result.tensors.emplace(std::string(name), std::move(m));
  }
  if (!r.done()) return Status::DataLoss(corrupt + "trailing bytes after the tensors");
  *checkpoint = std::move(result);
  return Status::Ok();
}

Status RestoreTensor(const Checkpoint& checkpoint, const std::string& name,
                     nn::Matrix<float>* out) {
  const auto it = checkpoint.tensors.find(name);
  if (it == checkpoint.tensors.end()) {
    return Status::NotFound("checkpoint has no tensor " + name);
  }
  if (it->second.rows() != out->rows() || it->second.cols() != out->cols()) {
    return Status::FailedPrecondition(
        "checkpoint tensor " + name + " is " + std::to_string(it->second.rows()) + "x" +
        std::to_string(it->second.cols()) + " but the network expects " +
        std::to_string(out->rows()) + "x" + std::to_string(out->cols()));
  }
  *out = it->second;
  return Status::Ok();
}

namespace {

nlohmann::json WithoutWallClock(nlohmann::json header) {
  if (header.contains("counters") && header["counters"].is_object()) {
    header["counters"].erase("wall_seconds");
    header["counters"].erase("solved_at_wall_seconds");
  }
  return header;
}

}  // namespace

Status CompareCheckpoints(const Checkpoint& a, const Checkpoint& b) {
  const nlohmann::json ha = WithoutWallClock(a.header), hb = WithoutWallClock(b.header);
  if (ha != hb) {
    const nlohmann::json patch = nlohmann::json::diff(ha, hb);
    return Status::FailedPrecondition("headers differ (apart from wall-clock fields): " +
                                      patch.dump().substr(0, 400));
  }
  for (const auto& [name, tensor] : a.tensors) {
    const auto other = b.tensors.find(name);
    if (other == b.tensors.end()) return Status::FailedPrecondition("tensor " + name + " missing");
    const nn::Matrix<float>& t = other->second;
    if (t.rows() != tensor.rows() || t.cols() != tensor.cols() ||
        std::memcmp(t.data(), tensor.data(), sizeof(float) * tensor.size()) != 0) {
      return Status::FailedPrecondition("tensor " + name + " differs");
    }
  }
  if (a.tensors.size() != b.tensors.size()) {
    return Status::FailedPrecondition("tensor counts differ: " + std::to_string(a.tensors.size()) +
                                      " vs " + std::to_string(b.tensors.size()));
  }
  return Status::Ok();
}

}  // namespace lander::trainer
