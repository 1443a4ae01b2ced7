#pragma once
// What both extensions (socnav._core and socnav._learner) share: socnav's C++ errors as the
// Python exceptions of socnav/_errors.py, config loading and `evaluate`.
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "envs/batch_env.h"

namespace socnav::py {

// What both modules define: the translation of socnav::ConfigError, InputError, UsageError
// and Error into socnav.ConfigError, socnav.InputError (socnav.MissingFileError, also a
// FileNotFoundError, for the C++ MissingFileError), socnav.UsageError and socnav.Error, with the
// message the CLI prints after "socnav: error: "; and m.evaluate (Evaluate below).
void DefineCommon(pybind11::module_& m);

// The world sections of a config file ("" = the defaults) with `key.sub=value` overrides. A
// train config (learner/train/... sections) gives its world (env.split train, its crowd); an
// eval config the world its evaluation runs (ResolveEvalConfig: its scene set and split).
// `policy_sensor` (a policy's recorded sensor settings, named `policy`) is applied as
// `socnav eval --local sac:` applies a checkpoint's (ApplyPolicySensor).
WorldConfig LoadWorldConfig(const std::string& path, const std::vector<std::string>& overrides,
                            const std::string& policy_sensor = "", const std::string& policy = "");

// `socnav eval` in-process: summary.json's content as a Python dict. `out` "" evaluates into a
// temporary folder that is removed afterwards. Releases the GIL while it runs.
pybind11::object Evaluate(const std::string& config, const std::string& local,
                          const std::string& global, const std::vector<std::string>& overrides,
                          const std::string& out, bool force);

}  // namespace socnav::py
