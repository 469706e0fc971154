#pragma once
// Temporary files of the fuzz targets whose readers take a path: one per
// process under TMPDIR (the fuzz tree's build folder under ctest).

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace trnsim::fuzz {

inline std::filesystem::path TempPath(const std::string& name) {
  const char* dir = std::getenv("TMPDIR");
  return std::filesystem::path(dir ? dir : "/tmp") /
         ("trnsim_fuzz_" + std::to_string(getpid()) + "_" + name);
}

inline void WriteBytes(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

/// Writes the input to the temporary file `name`, runs f(path), removes it.
template <typename F>
void WithTempFile(const std::string& name, const uint8_t* data, size_t size, F&& f) {
  const std::filesystem::path path = TempPath(name);
  WriteBytes(path, data, size);
  f(path);
  std::error_code ec;
  std::filesystem::remove(path, ec);
}

}  // namespace trnsim::fuzz
