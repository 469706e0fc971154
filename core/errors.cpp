#include "core/errors.h"

#include <cstdio>
#include <cstdlib>

namespace trnsim {
namespace {
std::string FormatConfigMessage(const std::string& file, int line, const std::string& key,
                                const std::string& message) {
  std::string out = file.empty() ? std::string("<config>") : file;
  if (line > 0) out += ":" + std::to_string(line);
  out += ": ";
  if (!key.empty()) out += "key '" + key + "': ";
  out += message;
  return out;
}
}  // namespace

ConfigError::ConfigError(std::string file, int line, std::string key, const std::string& message)
    : std::runtime_error(FormatConfigMessage(file, line, key, message)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)),
      message_(message) {}

DataError::DataError(const std::filesystem::path& path, const std::string& message)
    : std::runtime_error(path.string() + ": " + message), path_(path) {}

namespace internal {
void DemandFailed(const char* condition, const char* file, int line, const char* func) {
  std::fprintf(stderr, "trnsim: internal failure: TRNSIM_DEMAND(%s) failed in %s at %s:%d\n",
               condition, func, file, line);
  std::abort();
}
}  // namespace internal
}  // namespace trnsim
