// engine/records.h: one schema for the JSON record and the CSV row.
#include "engine/records.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

namespace socnav {
namespace {

std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> out;
  std::stringstream ss(row);
  std::string c;
  while (std::getline(ss, c, ',')) out.push_back(c);
  return out;
}

EpisodeRecord Sample() {
  EpisodeRecord r;
  r.scene = "Beechwood_1";
  r.seed = 123;
  r.index = 77;
  r.env = 5;
  r.num_peds = 4;
  r.cooperative = false;
  r.success = true;
  r.steps = 210;
  r.psv_steps = 12;
  r.wall_contacts = 3;
  r.path_length_m = 7.123456;
  r.geodesic_m = 6.5;
  r.min_ped_dist_m = 0.81;
  return r;
}

TEST(Records, CsvHeaderAndRowFollowTheJsonColumns) {
  const EpisodeRecord r = Sample();
  const nlohmann::json j = RecordToJson(r);
  const std::vector<std::string> header = Cells(RecordCsvHeader()), row = Cells(RecordCsvRow(r));
  ASSERT_EQ(header.size(), row.size());
  ASSERT_EQ(header.size(), j.size());
  for (size_t i = 0; i < header.size(); ++i) {
    SCOPED_TRACE(header[i]);
    ASSERT_TRUE(j.contains(header[i]));
    const nlohmann::json& v = j[header[i]];
    if (v.is_boolean()) {
      EXPECT_EQ(row[i], v.get<bool>() ? "1" : "0");
    } else if (v.is_number_float()) {
      EXPECT_NEAR(std::stod(row[i]), v.get<double>(), 5e-5);
    } else if (v.is_string()) {
      EXPECT_EQ(row[i], v.get<std::string>());
    } else {
      EXPECT_EQ(row[i], v.dump());
    }
  }
  EXPECT_EQ(j["scene"], "Beechwood_1");
  EXPECT_EQ(j["coop"], false);
  EXPECT_EQ(j["collision"], false);
  EXPECT_EQ(j["path_length_m"].get<double>(), 7.123456);
}

// Without pedestrians the closest distance means nothing: -1, not the 1e9 placeholder.
TEST(Records, MinPedestrianDistanceWithoutPedestriansIsMinusOne) {
  EpisodeRecord r = Sample();
  r.num_peds = 0;
  EXPECT_EQ(RecordToJson(r)["min_ped_dist_m"].get<double>(), -1.0);
  EXPECT_EQ(RecordToJson(Sample())["min_ped_dist_m"].get<double>(), 0.81);
}

}  // namespace
}  // namespace socnav
