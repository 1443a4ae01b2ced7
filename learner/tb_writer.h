#pragma once
// A TensorBoard event file writer (events.out.tfevents.*), written by our code: TFRecord framing
// (little-endian uint64 length, masked CRC-32C of the length, the record, masked CRC-32C of
// the record) around hand-encoded tensorflow.Event protos carrying scalar summaries.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace socnav {

// CRC-32C (Castagnoli), and TFRecord's masked form of it.
uint32_t Crc32c(std::string_view data);
inline uint32_t MaskedCrc32c(std::string_view data) {
  const uint32_t c = Crc32c(data);
  return ((c >> 15) | (c << 17)) + 0xa282ead8u;
}

// One TFRecord: the framed bytes of `payload`.
std::string FrameRecord(std::string_view payload);

// tensorflow.Event protos: the file-version event, and one scalar (Summary.Value.simple_value).
std::string EncodeFileVersionEvent(double wall_time);
std::string EncodeScalarEvent(double wall_time, int64_t step, std::string_view tag, float value);

class TensorBoardWriter {
 public:
  // Creates dir/events.out.tfevents.<unix seconds>.<host>.<pid> and writes the version event.
  explicit TensorBoardWriter(const std::filesystem::path& dir);
  ~TensorBoardWriter();
  TensorBoardWriter(const TensorBoardWriter&) = delete;
  TensorBoardWriter& operator=(const TensorBoardWriter&) = delete;
  void Scalar(const std::string& tag, int64_t step, double value);
  void Flush();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

}  // namespace socnav
