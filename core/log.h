#pragma once
// Logging through spdlog: console (stderr) plus an optional run.log.

#include <spdlog/spdlog.h>

#include <filesystem>
#include <string_view>

namespace trnsim {

/// Sets up the default logger: stderr at `level` ("trace".."off"), and, when
/// `log_file` is not empty, that file at debug level (truncated).
/// Throws ConfigError on an unknown level name.
void InitLogging(std::string_view level, const std::filesystem::path& log_file = {});

/// Adds (or replaces) the run.log file sink of the default logger.
void SetLogFile(const std::filesystem::path& log_file);

/// Removes the file sink (flushes it first).
void CloseLogFile();

}  // namespace trnsim
