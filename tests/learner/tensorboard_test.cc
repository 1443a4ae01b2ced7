// The TensorBoard event files of a training run: TFRecord framing and CRCs.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "engine/hdf5.h"
#include "engine/local_policy.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/sac_planner.h"
#include "learner/tb_writer.h"
#include "learner/train.h"
#include "tests/learner/train_fixture.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

// Reads TFRecords back, checking every length and CRC; returns the payloads.
std::vector<std::string> ReadRecords(const std::string& data) {
  std::vector<std::string> out;
  size_t p = 0;
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, data.data() + at, 4);
    return v;
  };
  while (p < data.size()) {
    EXPECT_LE(p + 12, data.size());
    if (p + 12 > data.size()) break;
    uint64_t len;
    std::memcpy(&len, data.data() + p, 8);
    EXPECT_EQ(u32(p + 8), MaskedCrc32c(std::string_view(data.data() + p, 8)));
    EXPECT_LE(p + 12 + len + 4, data.size());
    if (p + 12 + len + 4 > data.size()) break;
    const std::string payload = data.substr(p + 12, len);
    EXPECT_EQ(u32(p + 12 + len), MaskedCrc32c(payload));
    out.push_back(payload);
    p += 12 + len + 4;
  }
  return out;
}

TEST(TensorBoardTest, Crc32cKnownValue) {
  // The CRC-32C check value of "123456789" (RFC 3720, iSCSI).
  EXPECT_EQ(Crc32c("123456789"), 0xe3069283u);
}

TEST_F(TrainTest, TensorBoardEventFileHasValidFraming) {
  fs::path events;
  for (const auto& e : fs::directory_iterator(*dir_))
    if (e.path().filename().string().rfind("events.out.tfevents.", 0) == 0) events = e.path();
  ASSERT_FALSE(events.empty());
  const auto records = ReadRecords(ReadFile(events));
  ASSERT_GT(records.size(), 10u);
  EXPECT_NE(records[0].find("brain.Event:2"), std::string::npos);
  bool sr = false, val = false;
  for (const auto& r : records) {
    sr |= r.find("train/sr") != std::string::npos;
    val |= r.find("val/sr") != std::string::npos;
  }
  EXPECT_TRUE(sr);
  EXPECT_TRUE(val);
  // A scalar event decodes to the value written.
  const std::string e = EncodeScalarEvent(1.5, 7, "x", 0.25f);
  float v;
  std::memcpy(&v, e.data() + e.size() - 4, 4);
  EXPECT_EQ(v, 0.25f);
}

}  // namespace
}  // namespace socnav
