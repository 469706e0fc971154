#pragma once
// Shared by the fuzz targets: bad input must end in ConfigError or DataError
// (the CLI's exit code 2); any other exception escapes LLVMFuzzerTestOneInput
// and libFuzzer reports it as a crash, as it does sanitizer reports.

#include <spdlog/spdlog.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/errors.h"

namespace trnsim::fuzz {

inline void QuietLogs() { spdlog::set_level(spdlog::level::off); }

inline std::string_view AsText(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Runs `f`; the typed errors of bad input are the expected outcome.
template <typename F>
bool ExpectOnlyTypedErrors(F&& f) {
  try {
    f();
    return true;
  } catch (const ConfigError&) {
  } catch (const DataError&) {
  }
  return false;
}

}  // namespace trnsim::fuzz
