#include "core/config.h"

#include <algorithm>
#include <sstream>

#include "core/files.h"

namespace socnav {

std::string NearestKey(const std::string& key, const std::vector<std::string>& valid) {
  std::string best;
  size_t best_d = std::string::npos;
  for (const auto& v : valid) {
    // Levenshtein distance, one row at a time.
    std::vector<size_t> row(v.size() + 1);
    for (size_t j = 0; j <= v.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= key.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= v.size(); ++j) {
        const size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (key[i - 1] != v[j - 1])});
        diag = up;
      }
    }
    if (row[v.size()] < best_d) {
      best_d = row[v.size()];
      best = v;
    }
  }
  // Suggest only when the edit is small relative to the key.
  if (best_d == std::string::npos || best_d > std::max<size_t>(2, key.size() / 2)) return "";
  return best;
}

namespace config_detail {

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Scalar:
      return "'" + node.Scalar() + "'";
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "an undefined value";
  }
}

void Fail(const std::string& key, const std::string& message) {
  throw ConfigError("config key '" + key + "': " + message);
}

}  // namespace config_detail

void ConfigReader::CheckUnknown() const {
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
    std::string msg = "config: unknown key '" + prefix_ + k + "'";
    const std::string near = NearestKey(k, known_);
    if (!near.empty()) msg += " (did you mean '" + prefix_ + near + "'?)";
    throw ConfigError(msg);
  }
}

void ConfigReader::CheckRange(const std::string& key, double v, const Range& r) {
  if (std::isnan(v) || v < r.lo || v > r.hi) {
    std::ostringstream ss;
    ss << "value " << v << " is out of range [" << r.lo << ", " << r.hi << "]";
    config_detail::Fail(key, ss.str());
  }
}

namespace {

// Recursively merges `over` onto `base` (maps merge, everything else replaces).
YAML::Node Merge(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string k = kv.first.as<std::string>();
    out[k] = out[k].IsDefined() ? Merge(out[k], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

YAML::Node LoadFileTree(const std::filesystem::path& path, int depth) {
  if (depth > 8) throw ConfigError(path.string() + ": 'extends' chain too deep (a cycle?)");
  const std::string text = ReadFile(path);
  YAML::Node node;
  try {
    node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path.string(),
                     "invalid YAML: " + e.msg + " at line " + std::to_string(e.mark.line + 1));
  }
  if (node.IsNull()) return YAML::Node(YAML::NodeType::Map);
  if (!node.IsMap()) throw InputError(path.string(), "the top level must be a map of sections");
  if (node["extends"]) {
    const auto base_path = path.parent_path() / node["extends"].as<std::string>();
    node.remove("extends");
    return Merge(LoadFileTree(base_path, depth + 1), node);
  }
  return node;
}

}  // namespace

namespace {

void Flatten(const YAML::Node& node, const std::string& prefix,
             std::map<std::string, std::string>* out) {
  for (const auto& kv : node) {
    const std::string key = prefix + kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      Flatten(kv.second, key + ".", out);
    } else if (kv.second.IsScalar()) {
      (*out)[key] = kv.second.as<std::string>();
    } else {
      YAML::Emitter e;
      e << YAML::Flow << kv.second;
      (*out)[key] = e.c_str();
    }
  }
}

}  // namespace

std::map<std::string, std::string> FlattenYaml(const std::string& yaml) {
  std::map<std::string, std::string> out;
  if (!yaml.empty()) Flatten(YAML::Load(yaml), "", &out);
  return out;
}

void ApplyOverride(YAML::Node& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("override '" + assignment + "': expected key.sub=value");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError("override '" + assignment + "': value is not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  // Walk the dotted path, creating maps as needed (unknown keys are caught when decoding).
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw ConfigError("override '" + assignment + "': empty key component");
    parts.push_back(p);
  }
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (next.IsDefined() && !next.IsNull() && !next.IsMap())
      throw ConfigError("override '" + assignment + "': '" + parts[i] + "' is not a section");
    if (!next.IsDefined() || next.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[parts[i]];
    }
    chain.push_back(next);
  }
  chain.back()[parts.back()] = parsed;
}

YAML::Node LoadYamlTree(const std::filesystem::path& path,
                        const std::vector<std::string>& overrides) {
  YAML::Node root = path.empty() ? YAML::Node(YAML::NodeType::Map) : LoadFileTree(path, 0);
  for (const auto& o : overrides) ApplyOverride(root, o);
  return root;
}

}  // namespace socnav
