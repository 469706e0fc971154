#include "core/output.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <system_error>

#include "core/errors.h"

namespace trnsim {

AtomicOutputFile::AtomicOutputFile(std::filesystem::path path)
    : path_(std::move(path)), partial_(path_.string() + ".partial") {
  std::error_code ec;
  if (path_.has_parent_path()) std::filesystem::create_directories(path_.parent_path(), ec);
  out_.open(partial_, std::ios::binary | std::ios::trunc);
  if (!out_)
    throw DataError(partial_, std::string("cannot open for writing: ") + std::strerror(errno));
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(partial_, ec);
  }
}

void AtomicOutputFile::Commit() {
  out_.flush();
  if (!out_) throw DataError(partial_, std::string("write failed: ") + std::strerror(errno));
  out_.close();
  // close() writes what is still buffered: a full disk may show only here.
  if (!out_) throw DataError(partial_, std::string("write failed: ") + std::strerror(errno));
  CommitFile(partial_, path_);
  committed_ = true;
}

void CommitFile(const std::filesystem::path& partial, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) throw DataError(path, "cannot rename from " + partial.string() + ": " + ec.message());
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  AtomicOutputFile file(path);
  file.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  file.Commit();
}

bool PathExists(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec) && !ec;
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, "cannot open (does the file exist?)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string FormatDouble(double value) { return fmt::format("{:.17g}", value); }

double ParseCsvNumber(const std::filesystem::path& path, int line, const std::string& column,
                      const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(begin, &end);
  if (text.empty() || end == begin || *end != '\0' || errno == ERANGE) {
    throw DataError(path,
                    fmt::format("line {}, column {}: '{}' is not a number", line, column, text));
  }
  return value;
}

}  // namespace trnsim
