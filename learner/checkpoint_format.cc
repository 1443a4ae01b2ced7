#include "learner/checkpoint_format.h"

#include <cstring>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "learner/sac.h"

namespace socnav {
namespace {

constexpr char kCkptMagic[8] = {'S', 'N', 'S', 'A', 'C', 'C', 'K', 'P'};

uint64_t HashBytes(std::string_view s, uint64_t h = 0x9ae16a3b2f90404fULL) {
  for (unsigned char ch : s) h = (h ^ ch) * 0x100000001b3ULL;
  return Mix64(h);
}

void PutU64(std::string& s, uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }

// Keys renamed since older checkpoints were written (learner.bc, sensor.memory): an old
// header is read under the new names, so every checkpoint ever written still loads.
void MoveKey(YAML::Node node, const char* old_key, const char* section, const char* key) {
  if (!node.IsMap() || !node[old_key]) return;
  node[section][key] = node[old_key];
  node.remove(old_key);
}

// The rays encoder's sensor values (learner.rays.fov_deg, range_m, cell_m), configured as
// sensor.* since, were once in the config section; they live in the header's `rays` now.
void MoveRaysSensorKeys(YAML::Node& header) {
  YAML::Node rays = header["config"]["rays"];
  if (!rays.IsMap()) return;
  for (const char* key : {"fov_deg", "range_m", "cell_m"})
    if (rays[key]) {
      header["rays"][key] = rays[key];
      rays.remove(key);
    }
}

void UpgradeHeader(YAML::Node& header) {
  MoveKey(header["config"], "bc_weight", "bc", "weight");
  MoveKey(header["config"], "bc_decay_updates", "bc", "decay_updates");
  if (header["config"].IsMap()) MoveRaysSensorKeys(header);
  // Which transitions count as demonstrations is the collector's (train.collect.demos) now;
  // the policy never read it.
  if (header["config"]["bc"].IsMap()) header["config"]["bc"].remove("demos");
  if (header["sensor"]) {
    MoveKey(header["sensor"], "ped_memory_steps", "memory", "steps");
    MoveKey(header["sensor"], "ped_memory_in_slots", "memory", "in_slots");
  }
}

}  // namespace

std::string EmitFlow(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string DigestHex(std::string_view bytes) {
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(HashBytes(bytes)));
  return b;
}

YAML::Node ArchitectureNode(const SacConfig& c, const ObsSpec& spec) {
  YAML::Node n;
  n["encoder"] = c.encoder;
  n["map_cells"] = spec.map_cells;
  n["vector_size"] = spec.vector_size;
  YAML::Node hidden;
  for (int h : c.hidden) hidden.push_back(h);
  n["hidden"] = hidden;
  if (c.encoder == "cnn" || c.encoder == "paper") n["feature_dim"] = c.feature_dim;
  if (c.encoder == "rays") {
    n["rays.count"] = c.rays.count;
    n["rays.fov_deg"] = c.rays.fov_deg;
    n["rays.range_m"] = c.rays.range_m;
    n["rays.cell_m"] = c.rays.cell_m;
  }
  n["log_std_min"] = c.log_std_min;
  n["log_std_max"] = c.log_std_max;
  return n;
}

YAML::Node RaysHeader(const RaysConfig& rays) {
  YAML::Node n;
  n["fov_deg"] = rays.fov_deg;
  n["range_m"] = rays.range_m;
  n["cell_m"] = rays.cell_m;
  return n;
}

std::string WriteContainer(const YAML::Node& header_node, const std::string& body) {
  YAML::Emitter e;
  e << header_node;
  const std::string header = e.c_str();
  std::string out(kCkptMagic, 8);
  out.append(reinterpret_cast<const char*>(&kCkptVersion), 4);
  PutU64(out, header.size());
  out += header;
  PutU64(out, body.size());
  out += body;
  PutU64(out, HashBytes(body, HashBytes(header)));
  return out;
}

ParsedCheckpoint ParseCheckpoint(const std::string& data, const std::string& source) {
  auto fail = [&](const std::string& why) -> void { throw InputError(source, why); };
  if (data.size() < 8 + 4 + 8 || std::memcmp(data.data(), kCkptMagic, 8) != 0)
    fail("not a socnav SAC learner checkpoint");
  uint32_t version;
  std::memcpy(&version, data.data() + 8, 4);
  if (version != kCkptVersion)
    fail("checkpoint format version " + std::to_string(version) + ", this build reads version " +
         std::to_string(kCkptVersion));
  uint64_t header_len, payload_len, hash;
  size_t at = 12;
  std::memcpy(&header_len, data.data() + at, 8);
  at += 8;
  if (header_len > data.size() - at) fail("truncated checkpoint (header)");
  const std::string header_text = data.substr(at, header_len);
  at += header_len;
  if (data.size() - at < 8) fail("truncated checkpoint");
  std::memcpy(&payload_len, data.data() + at, 8);
  at += 8;
  if (payload_len > data.size() - at || data.size() - at - payload_len != 8)
    fail("truncated checkpoint (payload)");
  ParsedCheckpoint p;
  p.payload = data.substr(at, payload_len);
  std::memcpy(&hash, data.data() + at + payload_len, 8);
  if (hash != HashBytes(p.payload, HashBytes(header_text)))
    fail("checkpoint checksum mismatch: the file is corrupt");
  try {
    p.header = YAML::Load(header_text);
    UpgradeHeader(p.header);
    p.config = ConfigFromYaml<SacConfig>(p.header["config"]);
    if (const YAML::Node rays = p.header["rays"]) {
      p.config.rays.fov_deg = rays["fov_deg"].as<double>(p.config.rays.fov_deg);
      p.config.rays.range_m = rays["range_m"].as<double>(p.config.rays.range_m);
      p.config.rays.cell_m = rays["cell_m"].as<double>(p.config.rays.cell_m);
    }
    p.spec.map_cells = p.header["map_cells"].as<int>();
    p.spec.vector_size = p.header["vector_size"].as<int>();
    if (p.header["sensor"]) p.spec.sensor = EmitFlow(p.header["sensor"]);
  } catch (const std::exception& e) {
    fail(std::string("bad checkpoint header: ") + e.what());
  }
  return p;
}

std::string ArchitectureMismatch(const ParsedCheckpoint& p, const SacConfig& c,
                                 const ObsSpec& spec) {
  const YAML::Node theirs = ArchitectureNode(p.config, p.spec), ours = ArchitectureNode(c, spec);
  std::string diff;
  auto add = [&](const std::string& key, const std::string& a, const std::string& b) {
    diff += (diff.empty() ? "" : "; ") + key + " is " + a + " in the checkpoint, " + b + " here";
  };
  for (const auto& kv : ours) {
    const std::string key = kv.first.as<std::string>();
    const std::string mine = EmitFlow(kv.second);
    const std::string other = theirs[key] ? EmitFlow(theirs[key]) : "absent";
    if (mine != other) add(key, other, mine);
  }
  for (const auto& kv : theirs)
    if (!ours[kv.first.as<std::string>()])
      add(kv.first.as<std::string>(), EmitFlow(kv.second), "absent");
  return diff;
}

std::string CheckpointSensorYaml(const std::filesystem::path& checkpoint) {
  const ParsedCheckpoint p = ParseCheckpoint(ReadFile(checkpoint), checkpoint.string());
  return p.spec.sensor;
}

}  // namespace socnav
