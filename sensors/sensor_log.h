#pragma once
// CSV logs of the sensor samples, truth and measured side by side, for the run
// directory (DESIGN.md: sensors/<name>.csv). Numbers are %.17g; invalid
// samples carry valid=0 and "nan" measured values. Rows stream to
// "NAME.partial" and the file is renamed to NAME on Commit(), so a killed run
// never leaves a complete-looking log. An uncommitted log is removed when the
// writer is destroyed.
//
//   sensors/altimeter.csv:   t_s,valid,truth_range_m,measured_range_m,truth_height_m
//   sensors/velocimeter.csv: t_s,valid,truth_e_mps,truth_n_mps,truth_u_mps,
//                            measured_e_mps,measured_n_mps,measured_u_mps

#include <cstdint>
#include <filesystem>
#include <memory>

#include "sensors/altimeter.h"
#include "sensors/velocimeter.h"

namespace trnsim {

class AtomicOutputFile;

/// Streams altimeter samples to `path` (typically RUN_DIR/sensors/altimeter.csv).
class AltimeterLog {
 public:
  /// Opens path.partial and writes the header. Throws DataError when it cannot.
  explicit AltimeterLog(const std::filesystem::path& path);
  ~AltimeterLog();
  AltimeterLog(const AltimeterLog&) = delete;
  AltimeterLog& operator=(const AltimeterLog&) = delete;

  void Append(const AltimeterSample& sample);
  /// Flushes and renames to the final path. Throws DataError on I/O failure.
  void Commit();
  int64_t rows() const { return rows_; }

  static constexpr const char* kHeader = "t_s,valid,truth_range_m,measured_range_m,truth_height_m";

 private:
  std::unique_ptr<AtomicOutputFile> file_;
  int64_t rows_ = 0;
};

/// Streams velocimeter samples to `path` (typically RUN_DIR/sensors/velocimeter.csv).
class VelocimeterLog {
 public:
  explicit VelocimeterLog(const std::filesystem::path& path);
  ~VelocimeterLog();
  VelocimeterLog(const VelocimeterLog&) = delete;
  VelocimeterLog& operator=(const VelocimeterLog&) = delete;

  void Append(const VelocimeterSample& sample);
  void Commit();
  int64_t rows() const { return rows_; }

  static constexpr const char* kHeader =
      "t_s,valid,truth_e_mps,truth_n_mps,truth_u_mps,measured_e_mps,measured_n_mps,measured_u_mps";

 private:
  std::unique_ptr<AtomicOutputFile> file_;
  int64_t rows_ = 0;
};

}  // namespace trnsim
