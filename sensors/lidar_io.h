#pragma once
// Files of a flash-LIDAR frame. A frame folder holds
//   range.tif      float32 GeoTIFF-less TIFF (GDAL GTiff driver), metres, NaN = no return
//   range_preview.png  16-bit grey PNG: 0 = no return, 1..65535 linear from
//                  the frame's min to max range (both in frame.json)
//   cloud_S.pcd    binary PCD v0.7, fields x y z (float32, sensor frame S,
//                  boresight +z) and t (float32, pixel time offset [s])
//   cloud_M.pcd    binary PCD v0.7, fields x y z (float64, Moon-fixed M: float32
//                  would round to 0.125 m at 1.7e6 m) and t (float32)
//   cloud_S.ply, cloud_M.ply  binary little-endian PLY with the same properties
//                  (when FlashLidarConfig::write_ply)
//   frame.json     sidecar: sensor name, time, pose X_MS (and X_LS when given),
//                  intrinsics, scan timing, preview scaling, counts, files
// Every file is written to NAME.partial and renamed (core/output.h), frame.json
// last, so a frame folder with frame.json is complete.
//
// PCD and PLY are written (and read back, for tests and tools) here rather than
// with PCL: PCL lives only in hda/, and its io component pulls in VTK; both
// formats are a short text header followed by packed little-endian records.

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/frames.h"
#include "sensors/flash_lidar.h"
#include "sensors/point_cloud_io.h"

namespace trnsim {

/// Float32 TIFF of rows x cols values (row-major), NaN as no-data. Atomic.
void WriteRangeTiff(const std::filesystem::path& path, const std::vector<float>& values, int rows,
                    int cols);
/// Reads a single-band float32 raster (tests and tools). Throws DataError.
std::vector<float> ReadRangeTiff(const std::filesystem::path& path, int* rows, int* cols);
/// 16-bit PNG preview (see above); returns the [min, max] range used (NaN, NaN if empty).
Eigen::Vector2d WriteRangePreviewPng(const std::filesystem::path& path,
                                     const std::vector<float>& values, int rows, int cols);

/// Extra facts for the sidecar.
struct FrameMetadata {
  std::optional<Pose> X_LS;  ///< pose in the landing frame (offline frames)
  double site_lat_rad = std::numeric_limits<double>::quiet_NaN();
  double site_lon_rad = std::numeric_limits<double>::quiet_NaN();
  uint64_t seed = 0;
  std::string terrain;  ///< description of the terrain source
};

/// Writes the frame's files into `dir` (created when missing). Throws DataError.
void WriteFlashLidarFrame(const std::filesystem::path& dir, const FlashLidarFrame& frame,
                          const FlashLidar& sensor, const FrameMetadata& meta = {});

}  // namespace trnsim
