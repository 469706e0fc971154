#pragma once
// Crash-safe output files: everything is written to "NAME.partial" and renamed
// to NAME on Commit(), so a killed run never leaves a half-written file that
// looks complete. An uncommitted file is removed when the writer is destroyed.

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace trnsim {

class AtomicOutputFile {
 public:
  /// Opens "path.partial" for writing (binary); creates parent folders.
  /// Throws DataError when it cannot.
  explicit AtomicOutputFile(std::filesystem::path path);
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  std::ofstream& stream() { return out_; }
  /// Flushes, closes and renames to the final path. Throws DataError on I/O failure.
  void Commit();
  const std::filesystem::path& path() const { return path_; }
  /// The temporary path (for libraries that write by file name, e.g. GDAL).
  const std::filesystem::path& partial_path() const { return partial_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path partial_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Writes `contents` to `path` atomically.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// Renames a finished temporary file onto `path` (same folder); throws DataError.
void CommitFile(const std::filesystem::path& partial, const std::filesystem::path& path);

/// Whether `path` exists, never throwing: a path the system refuses (a name
/// too long, a loop of links, no permission on a folder) counts as missing,
/// so a reader reports it as its own missing-file error. (The throwing
/// std::filesystem::exists would escape as a filesystem_error.)
bool PathExists(const std::filesystem::path& path);

/// Reads a whole text file; throws DataError naming the path when it cannot.
std::string ReadTextFile(const std::filesystem::path& path);

/// A double printed with %.17g (round-trips exactly).
std::string FormatDouble(double value);

/// The number in field `column` of line `line` (1-based) of the CSV file
/// `path`: the whole text must be a number ("nan" and "inf" included);
/// anything else is a DataError naming the path, the line and the column.
double ParseCsvNumber(const std::filesystem::path& path, int line, const std::string& column,
                      const std::string& text);

}  // namespace trnsim
