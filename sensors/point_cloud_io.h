#pragma once
// Point-cloud files: binary PCD v0.7 and binary little-endian PLY, the layout
// the flash LIDAR writes (x y z as float32 or float64, an optional float32 t).
// Both are a short text header followed by packed little-endian records; they
// are written (atomically, core/output.h) and read back here rather than with
// PCL, which lives only in hda/.
//
// The readers accept the common binary variants of that layout: fields of
// type F (4 or 8 bytes), U and I (4 bytes) in PCD, float/float32,
// double/float64, int/int32 and uint/uint32 properties of one `vertex`
// element in PLY. Anything else (ASCII data, COUNT != 1, list properties, a
// SIZE that does not match its TYPE, a data part whose length is not the
// point count times the record size) is a DataError naming the path.

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace trnsim {

/// A point cloud as read back from PCD/PLY: named fields, one row per point.
struct PointCloudFile {
  std::vector<std::string> fields;
  std::vector<std::string> types;           ///< PCD types ("F") / PLY types ("float", "double")
  std::vector<int> sizes;                   ///< bytes per field
  std::vector<std::vector<double>> points;  ///< points[i][field]
  std::string viewpoint;                    ///< PCD VIEWPOINT line (empty for PLY)
};

/// Writes x y z [+ t] points. `double_xyz` stores x y z as float64.
void WritePcd(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& xyz,
              const std::vector<float>& t, bool double_xyz,
              const std::string& viewpoint = "0 0 0 1 0 0 0");
void WritePly(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& xyz,
              const std::vector<float>& t, bool double_xyz);

/// Parse the bytes of a PCD / PLY file; `path` names it in errors.
PointCloudFile ParsePcd(std::string_view bytes, const std::filesystem::path& path);
PointCloudFile ParsePly(std::string_view bytes, const std::filesystem::path& path);
/// Read and parse a file. Throw DataError on a missing or malformed file.
PointCloudFile ReadPcd(const std::filesystem::path& path);
PointCloudFile ReadPly(const std::filesystem::path& path);

}  // namespace trnsim
