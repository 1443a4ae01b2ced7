#pragma once
// Configuration: YAML files map onto plain structs with default member initialisers.
//
// A config struct lists its fields once, in a Visit method:
//
//   struct RobotConfig {
//     double max_speed_mps = 0.5;
//     std::string mode = "coop";
//     template <class V> void Visit(V& v) {
//       v.Field("max_speed_mps", max_speed_mps, Range{0.0, 5.0});
//       v.Field("mode", mode, OneOf{{"coop", "uncoop", "mixed"}});
//     }
//   };
//
// and the same list serves reading (unknown keys are errors with the nearest valid key),
// range and type checks, command-line overrides (`robot.max_speed_mps=0.4`) and writing the
// fully resolved config next to a run's outputs. A section is a field whose type has Visit.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace socnav {

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
};
struct OneOf {
  std::vector<std::string> choices;
};

// The valid key nearest to `key` by edit distance, or "" when none is close.
std::string NearestKey(const std::string& key, const std::vector<std::string>& valid);

namespace config_detail {

template <class T>
struct IsVector : std::false_type {};
template <class E>
struct IsVector<std::vector<E>> : std::true_type {};

std::string Describe(const YAML::Node& node);
[[noreturn]] void Fail(const std::string& key, const std::string& message);

template <class T>
T ScalarAs(const YAML::Node& node, const std::string& key, const char* type_name) {
  if (!node.IsScalar()) Fail(key, std::string("expected ") + type_name + ", got " + Describe(node));
  try {
    if constexpr (std::is_same_v<T, bool>) {
      return node.as<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      // Reject "2.5" for an integer rather than truncating it.
      const double d = node.as<double>();
      if (d != std::floor(d)) throw YAML::BadConversion(node.Mark());
      return node.as<T>();
    } else {
      return node.as<T>();
    }
  } catch (const YAML::Exception&) {
    Fail(key, std::string("expected ") + type_name + ", got '" + node.Scalar() + "'");
  }
}

template <class T>
constexpr const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>)
    return "a boolean";
  else if constexpr (std::is_integral_v<T>)
    return "an integer";
  else if constexpr (std::is_floating_point_v<T>)
    return "a number";
  else
    return "a string";
}

}  // namespace config_detail

// Reads a YAML node into a config struct. Tracks the keys it knows so unknown ones are errors.
class ConfigReader {
 public:
  ConfigReader(const YAML::Node& node, std::string prefix)
      : node_(node), prefix_(std::move(prefix)) {}

  template <class T>
  void Field(const char* name, T& value, Range range = {}) {
    known_.push_back(name);
    const YAML::Node child = node_[name];
    if (!child.IsDefined() || child.IsNull()) return;
    const std::string key = prefix_ + name;
    if constexpr (requires { value.Visit(*this); }) {
      if (!child.IsMap())
        config_detail::Fail(key,
                            "expected a section (a map), got " + config_detail::Describe(child));
      ConfigReader sub(child, key + ".");
      value.Visit(sub);
      sub.CheckUnknown();
    } else if constexpr (config_detail::IsVector<T>::value) {
      using E = typename T::value_type;
      if (!child.IsSequence())
        config_detail::Fail(key, "expected a list, got " + config_detail::Describe(child));
      value.clear();
      for (size_t i = 0; i < child.size(); ++i) {
        const std::string ik = key + "[" + std::to_string(i) + "]";
        E e = config_detail::ScalarAs<E>(child[i], ik, config_detail::TypeName<E>());
        if constexpr (std::is_arithmetic_v<E>) CheckRange(ik, double(e), range);
        value.push_back(e);
      }
    } else {
      value = config_detail::ScalarAs<T>(child, key, config_detail::TypeName<T>());
      if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>)
        CheckRange(key, double(value), range);
    }
  }

  void Field(const char* name, std::string& value, const OneOf& one_of) {
    Field(name, value);
    for (const auto& c : one_of.choices)
      if (c == value) return;
    std::string list;
    for (const auto& c : one_of.choices) list += (list.empty() ? "" : ", ") + c;
    config_detail::Fail(prefix_ + name, "'" + value + "' is not one of: " + list);
  }

  // A key that moved: its use is an error naming its new place (old run folders and command
  // lines then say what to write instead).
  void Moved(const char* name, const std::string& new_key) {
    Refused(name, "has moved: use '" + new_key + "'");
  }
  // A key that is not the user's to set (the command sets it): its use is an error saying why.
  void Refused(const char* name, const std::string& why) {
    known_.push_back(name);
    if (node_[name].IsDefined()) throw ConfigError("config key '" + prefix_ + name + "' " + why);
  }

  // Every key in the node that no Field asked for is an error naming the nearest valid key.
  void CheckUnknown() const;

 private:
  static void CheckRange(const std::string& key, double v, const Range& r);
  const YAML::Node& node_;
  std::string prefix_;
  std::vector<std::string> known_;
};

// Writes a config struct as YAML (the fully resolved config of a run).
class ConfigWriter {
 public:
  explicit ConfigWriter(YAML::Emitter& out) : out_(out) {}
  template <class T>
  void Field(const char* name, T& value, Range = {}) {
    out_ << YAML::Key << name << YAML::Value;
    if constexpr (requires { value.Visit(*this); }) {
      out_ << YAML::BeginMap;
      value.Visit(*this);
      out_ << YAML::EndMap;
    } else if constexpr (config_detail::IsVector<T>::value) {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& e : value) out_ << e;
      out_ << YAML::EndSeq;
    } else if constexpr (std::is_floating_point_v<T>) {
      out_ << YAML::Precision(10) << value;
    } else {
      out_ << value;
    }
  }
  void Field(const char* name, std::string& value, const OneOf&) { Field(name, value); }
  void Moved(const char*, const std::string&) {}
  void Refused(const char*, const std::string&) {}

 private:
  YAML::Emitter& out_;
};

// Loads a YAML file (empty path: no file, defaults only) and applies `key.sub=value` overrides.
// A file may start with `extends: other.yaml` (relative to itself) to inherit another preset.
YAML::Node LoadYamlTree(const std::filesystem::path& path,
                        const std::vector<std::string>& overrides);

// A YAML document as dotted keys and their values ("learner.hidden" -> "[256, 256]"): lists and
// scalars as YAML text.
std::map<std::string, std::string> FlattenYaml(const std::string& yaml);

// Sets `dotted.key` to `value` (parsed as YAML) in `root`; a malformed override is an error.
void ApplyOverride(YAML::Node& root, const std::string& assignment);

template <class C>
C ConfigFromYaml(const YAML::Node& root) {
  C config;
  if (root.IsDefined() && !root.IsNull()) {
    if (!root.IsMap()) throw ConfigError("config: the top level must be a map of sections");
    ConfigReader reader(root, "");
    config.Visit(reader);
    reader.CheckUnknown();
  }
  return config;
}

template <class C>
C LoadConfig(const std::filesystem::path& path, const std::vector<std::string>& overrides = {}) {
  return ConfigFromYaml<C>(LoadYamlTree(path, overrides));
}

template <class C>
std::string ConfigToYaml(const C& config) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  ConfigWriter writer(out);
  const_cast<C&>(config).Visit(writer);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace socnav
