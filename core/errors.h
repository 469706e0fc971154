#pragma once
// Typed errors for bad input and the one macro for internal invariants.
//
// Bad user input (a YAML key, a data file) throws ConfigError or DataError; the
// CLI turns either into one line on stderr and exit code 2. Library code never
// calls exit() or abort() for bad input. TRNSIM_DEMAND(cond) guards internal
// invariants: when it fails it is a bug, and it aborts with file and line.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace trnsim {

/// A configuration value is wrong. what() reads "FILE:LINE: key 'a.b': message".
/// Code that validates a struct without its YAML (a Validate() method) throws
/// it with an empty file, line 0 and the dotted YAML key; the caller holding
/// the YAML node re-throws it there with ConfigNode::Fail(e.key(), e.message()).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, std::string key, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  /// The message alone, without file, line and key.
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
  std::string message_;
};

/// A data file (DEM, gravity field, CSV) is missing or malformed.
/// what() reads "PATH: message".
class DataError : public std::runtime_error {
 public:
  DataError(const std::filesystem::path& path, const std::string& message);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

namespace internal {
[[noreturn]] void DemandFailed(const char* condition, const char* file, int line, const char* func);
}  // namespace internal

}  // namespace trnsim

/// Internal invariant; always checked (also in Release); aborts with a message.
#define TRNSIM_DEMAND(condition)                                                  \
  do {                                                                            \
    if (!(condition)) {                                                           \
      ::trnsim::internal::DemandFailed(#condition, __FILE__, __LINE__, __func__); \
    }                                                                             \
  } while (0)
