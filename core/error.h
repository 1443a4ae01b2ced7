#pragma once
// Typed errors raised at the boundaries (files, config, CLI, checkpoints). The CLI turns any
// socnav::Error into one line on stderr and exit status 2. Hot loops never throw.
#include <stdexcept>
#include <string>

namespace socnav {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad or missing input file (map, image, scenario, checkpoint).
class InputError : public Error {
 public:
  InputError(const std::string& path, const std::string& problem)
      : Error(path.empty() ? problem : path + ": " + problem) {}
};

// A configuration key, type or value that is not valid.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// A bad command-line argument (a start outside the map, an unknown option value).
class UsageError : public Error {
 public:
  using Error::Error;
};

}  // namespace socnav
