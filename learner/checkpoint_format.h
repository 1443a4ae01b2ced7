#pragma once
// The learner checkpoint's container (torch-free): magic, format version, a YAML header (the
// config, the observation, counters), the torch archive as an opaque payload, and a checksum
// over header and payload. learner/sac.cc writes and reads the payload.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "learner/config.h"

namespace socnav {

inline constexpr uint32_t kCkptVersion = 1;
inline constexpr char kLearnerKind[] = "sac_learner";
inline constexpr char kPolicyKind[] = "sac_policy";  // an actor-only export

struct ParsedCheckpoint {
  YAML::Node header;
  SacConfig config;
  ObsSpec spec;
  std::string payload;
};

// The container around `body` (the torch archive), with `header` as written.
std::string WriteContainer(const YAML::Node& header, const std::string& body);

// Validates magic, version, lengths and the checksum; parses the header (renamed keys of older
// checkpoints moved to their new names) and its config. InputError naming `source` otherwise.
ParsedCheckpoint ParseCheckpoint(const std::string& data, const std::string& source);

// The header's `rays` section: the rays encoder's sensor values, which the config section
// leaves out (they are configured as sensor.*, not learner.rays.*).
YAML::Node RaysHeader(const RaysConfig& rays);

// The architecture part of a config: what must match for weights to load (the rest may change).
YAML::Node ArchitectureNode(const SacConfig& c, const ObsSpec& spec);
// What differs between the checkpoint's architecture and ours, or "" when they match.
std::string ArchitectureMismatch(const ParsedCheckpoint& p, const SacConfig& c,
                                 const ObsSpec& spec);

// One-line flow YAML of a node, and a 64-bit digest of bytes as 16 hex digits (the header's
// architecture and config digests).
std::string EmitFlow(const YAML::Node& n);
std::string DigestHex(std::string_view bytes);

}  // namespace socnav
