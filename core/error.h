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

// An input file that does not exist (a map, scene set, config, checkpoint): its own kind so that
// callers (Python's socnav.MissingFileError) need not read the message.
class MissingFileError : public InputError {
 public:
  using InputError::InputError;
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
