#include "learner/tb_writer.h"

#include <unistd.h>

#include <array>
#include <chrono>
#include <cstring>

#include "core/error.h"

namespace socnav {
namespace {

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82f63b78u : c >> 1;  // reflected
    t[i] = c;
  }
  return t;
}

void PutVarint(std::string& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(char(uint8_t(v) | 0x80));
    v >>= 7;
  }
  out.push_back(char(v));
}
template <class T>
void PutFixed(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // x86 and ARM: little-endian, as protobuf and TFRecord want
  out.append(b, sizeof(T));
}
// Field keys: (number << 3) | wire type (0 varint, 1 fixed64, 2 bytes, 5 fixed32).
void PutBytesField(std::string& out, int field, std::string_view bytes) {
  PutVarint(out, uint64_t(field) << 3 | 2);
  PutVarint(out, bytes.size());
  out.append(bytes);
}

double WallTime() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

uint32_t Crc32c(std::string_view data) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  uint32_t c = 0xffffffffu;
  for (unsigned char b : data) c = table[(c ^ b) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

std::string FrameRecord(std::string_view payload) {
  std::string out, len;
  PutFixed<uint64_t>(len, payload.size());
  out += len;
  PutFixed<uint32_t>(out, MaskedCrc32c(len));
  out.append(payload);
  PutFixed<uint32_t>(out, MaskedCrc32c(payload));
  return out;
}

std::string EncodeFileVersionEvent(double wall_time) {
  std::string e;
  PutVarint(e, 1 << 3 | 1);  // Event.wall_time (double)
  PutFixed<double>(e, wall_time);
  PutBytesField(e, 3, "brain.Event:2");  // Event.file_version
  return e;
}

std::string EncodeScalarEvent(double wall_time, int64_t step, std::string_view tag, float value) {
  std::string v;
  PutBytesField(v, 1, tag);  // Summary.Value.tag
  PutVarint(v, 2 << 3 | 5);  // Summary.Value.simple_value (float)
  PutFixed<float>(v, value);
  std::string summary;
  PutBytesField(summary, 1, v);  // Summary.value
  std::string e;
  PutVarint(e, 1 << 3 | 1);
  PutFixed<double>(e, wall_time);
  PutVarint(e, 2 << 3 | 0);  // Event.step
  PutVarint(e, uint64_t(step));
  PutBytesField(e, 5, summary);  // Event.summary
  return e;
}

TensorBoardWriter::TensorBoardWriter(const std::filesystem::path& dir) {
  char host[256] = "localhost";
  gethostname(host, sizeof host - 1);
  std::filesystem::create_directories(dir);
  path_ = dir / ("events.out.tfevents." + std::to_string(int64_t(WallTime())) + "." + host + "." +
                 std::to_string(::getpid()));
  file_ = std::fopen(path_.c_str(), "wb");
  if (!file_) throw InputError(path_.string(), "cannot create the TensorBoard event file");
  const std::string r = FrameRecord(EncodeFileVersionEvent(WallTime()));
  std::fwrite(r.data(), 1, r.size(), file_);
  std::fflush(file_);
}

TensorBoardWriter::~TensorBoardWriter() {
  if (file_) std::fclose(file_);
}

void TensorBoardWriter::Scalar(const std::string& tag, int64_t step, double value) {
  const std::string r = FrameRecord(EncodeScalarEvent(WallTime(), step, tag, float(value)));
  std::fwrite(r.data(), 1, r.size(), file_);
}

void TensorBoardWriter::Flush() { std::fflush(file_); }

}  // namespace socnav
