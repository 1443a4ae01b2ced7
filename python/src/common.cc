#include "python/src/common.h"

#include <pybind11/stl.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>

#include "core/error.h"
#include "core/files.h"
#include "engine/eval.h"
#include "learner/train.h"

namespace socnav::py {
namespace fs = std::filesystem;
namespace pyb = pybind11;

void DefineCommon(pyb::module_& m) {
  pyb::register_exception_translator([](std::exception_ptr p) {
    if (!p) return;
    // The classes live in Python (socnav/_errors.py) so that both extensions raise the same ones.
    auto raise = [](const char* name, const std::exception& e) {
      const pyb::object cls = pyb::module_::import("socnav._errors").attr(name);
      PyErr_SetString(cls.ptr(), e.what());
    };
    try {
      std::rethrow_exception(p);
    } catch (const ConfigError& e) {
      raise("ConfigError", e);
    } catch (const MissingFileError& e) {
      raise("MissingFileError", e);
    } catch (const InputError& e) {
      raise("InputError", e);
    } catch (const UsageError& e) {
      raise("UsageError", e);
    } catch (const Error& e) {
      raise("Error", e);
    }
  });
  m.def("evaluate", &Evaluate, pyb::arg("config"), pyb::arg("local"), pyb::arg("global_"),
        pyb::arg("overrides"), pyb::arg("out"), pyb::arg("force"));
}

namespace {

bool HasAny(const YAML::Node& root, std::initializer_list<const char*> keys) {
  if (!root.IsMap()) return false;
  for (const char* k : keys)
    if (root[k]) return true;
  return false;
}

YAML::Node LoadRoot(const std::string& path, const std::vector<std::string>& overrides) {
  if (!path.empty() && !fs::is_regular_file(path))
    throw MissingFileError(path, "no such config file");
  YAML::Node root = LoadYamlTree(path, overrides);
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError("config: the top level must be a map of sections");
  return root;
}

}  // namespace

WorldConfig LoadWorldConfig(const std::string& path, const std::vector<std::string>& overrides,
                            const std::string& policy_sensor, const std::string& policy) {
  YAML::Node root = LoadRoot(path, overrides);
  ApplyPolicySensor(root, policy_sensor, policy);
  if (HasAny(root, {"learner", "replay", "train", "checkpoint", "validation"}))
    return ConfigFromYaml<TrainConfig>(root);
  if (HasAny(root, {"eval"})) {
    RefuseKeysEvalSets(root);
    return ResolveEvalConfig(ConfigFromYaml<EvalRunConfig>(root)).config;
  }
  if (HasAny(root, {"dwa"})) return ConfigFromYaml<EvalRunConfig>(root);
  return ConfigFromYaml<WorldConfig>(root);
}

pyb::object Evaluate(const std::string& config_path, const std::string& local,
                     const std::string& global, const std::vector<std::string>& overrides,
                     const std::string& out, bool force) {
  YAML::Node root = LoadRoot(config_path, overrides);
  RefuseKeysEvalSets(root);
  // As `socnav eval --local L --global G`: the arguments win over the file and the overrides.
  if (!local.empty()) root["eval"]["local"] = local;
  if (!global.empty()) root["global"]["planner"] = global;
  ApplyLocalPolicySensor(root);
  const EvalRunConfig config = ConfigFromYaml<EvalRunConfig>(root);
  EvalOptions options;
  options.force = force;
  options.progress = false;
  const bool temporary = out.empty();
  static std::atomic<int> serial{0};
  options.out_dir =
      temporary ? fs::temp_directory_path() /
                      ("socnav-eval-" + std::to_string(getpid()) + "-" + std::to_string(serial++))
                : fs::path(out);
  std::string summary;
  {
    pyb::gil_scoped_release release;
    try {
      const EvalResult result = RunEval(config, options);
      if (!result.complete) throw Error("evaluate: stopped before the end");
      summary = ReadFile(options.out_dir / "summary.json");
    } catch (...) {
      std::error_code ec;
      if (temporary) fs::remove_all(options.out_dir, ec);
      throw;
    }
    std::error_code ec;
    if (temporary) fs::remove_all(options.out_dir, ec);
  }
  return pyb::module_::import("json").attr("loads")(summary);
}

}  // namespace socnav::py
