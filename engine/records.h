#pragma once
// Episode records as JSON objects and CSV rows (one schema, so files and tools agree).
#include <nlohmann/json.hpp>
#include <string>

#include "envs/batch_env.h"

namespace socnav {

nlohmann::json RecordToJson(const EpisodeRecord& record);
// The CSV header line (no newline) and one row for a record, same column order as the JSON.
std::string RecordCsvHeader();
std::string RecordCsvRow(const EpisodeRecord& record);

}  // namespace socnav
