#include "sensors/lidar_io.h"

#include <gdal_priv.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>

#include "core/errors.h"
#include "core/output.h"

namespace trnsim {

namespace {

void EnsureGdal() {
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

std::filesystem::path PartialOf(const std::filesystem::path& path) {
  return std::filesystem::path(path.string() + ".partial");
}

void PrepareDir(const std::filesystem::path& path) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) throw DataError(path.parent_path(), "cannot create folder: " + ec.message());
}

nlohmann::json PoseJson(const Pose& X) {
  nlohmann::json j;
  const Eigen::Matrix3d R = X.linear();
  j["R"] = {{R(0, 0), R(0, 1), R(0, 2)}, {R(1, 0), R(1, 1), R(1, 2)}, {R(2, 0), R(2, 1), R(2, 2)}};
  j["p_m"] = {X.translation().x(), X.translation().y(), X.translation().z()};
  return j;
}

}  // namespace

void WriteRangeTiff(const std::filesystem::path& path, const std::vector<float>& values, int rows,
                    int cols) {
  EnsureGdal();
  PrepareDir(path);
  const std::filesystem::path partial = PartialOf(path);
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!drv) throw DataError(path, "GDAL has no GTiff driver");
  char** opts = nullptr;
  opts = CSLSetNameValue(opts, "COMPRESS", "DEFLATE");
  GDALDataset* ds = drv->Create(partial.c_str(), cols, rows, 1, GDT_Float32, opts);
  CSLDestroy(opts);
  if (!ds) throw DataError(path, std::string("cannot create TIFF: ") + CPLGetLastErrorMsg());
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  const CPLErr err = band->RasterIO(GF_Write, 0, 0, cols, rows, const_cast<float*>(values.data()),
                                    cols, rows, GDT_Float32, 0, 0);
  GDALClose(ds);
  if (err != CE_None) {
    std::filesystem::remove(partial);
    throw DataError(path, "cannot write TIFF data");
  }
  CommitFile(partial, path);
}

std::vector<float> ReadRangeTiff(const std::filesystem::path& path, int* rows, int* cols) {
  EnsureGdal();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  if (!ds) throw DataError(path, "cannot open raster");
  *cols = ds->GetRasterXSize();
  *rows = ds->GetRasterYSize();
  std::vector<float> v(static_cast<size_t>(*rows) * *cols);
  const CPLErr err = ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, *cols, *rows, v.data(), *cols,
                                                    *rows, GDT_Float32, 0, 0);
  GDALClose(ds);
  if (err != CE_None) throw DataError(path, "cannot read raster data");
  return v;
}

Eigen::Vector2d WriteRangePreviewPng(const std::filesystem::path& path,
                                     const std::vector<float>& values, int rows, int cols) {
  EnsureGdal();
  PrepareDir(path);
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (float v : values) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  std::vector<uint16_t> px(values.size(), 0);
  const bool any = lo <= hi;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    const double f = hi > lo ? (values[i] - lo) / (hi - lo) : 0.0;
    px[i] = static_cast<uint16_t>(1 + std::lround(f * 65534.0));
  }
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* png = GetGDALDriverManager()->GetDriverByName("PNG");
  if (!mem || !png) throw DataError(path, "GDAL has no MEM/PNG driver");
  GDALDataset* src = mem->Create("", cols, rows, 1, GDT_UInt16, nullptr);
  if (src->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, cols, rows, px.data(), cols, rows, GDT_UInt16,
                                      0, 0) != CE_None) {
    GDALClose(src);
    throw DataError(path, "cannot fill the preview");
  }
  const std::filesystem::path partial = PartialOf(path);
  GDALDataset* out = png->CreateCopy(partial.c_str(), src, FALSE, nullptr, nullptr, nullptr);
  GDALClose(src);
  if (!out) throw DataError(path, std::string("cannot write PNG: ") + CPLGetLastErrorMsg());
  GDALClose(out);
  std::error_code ec;
  std::filesystem::remove(partial.string() + ".aux.xml", ec);
  CommitFile(partial, path);
  if (!any) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  return {lo, hi};
}

void WriteFlashLidarFrame(const std::filesystem::path& dir, const FlashLidarFrame& frame,
                          const FlashLidar& sensor, const FrameMetadata& meta) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw DataError(dir, "cannot create folder: " + ec.message());
  const FlashLidarConfig& c = sensor.config();
  WriteRangeTiff(dir / "range.tif", frame.range_m, frame.rows, frame.cols);
  const Eigen::Vector2d span =
      WriteRangePreviewPng(dir / "range_preview.png", frame.range_m, frame.rows, frame.cols);
  std::vector<Eigen::Vector3d> pts_S(frame.points_S.size());
  for (size_t i = 0; i < pts_S.size(); ++i) pts_S[i] = frame.points_S[i].cast<double>();
  WritePcd(dir / "cloud_S.pcd", pts_S, frame.point_time_s, false);
  const Eigen::Quaterniond q(frame.X_MS.linear());
  std::ostringstream vp;
  vp.precision(17);
  vp << frame.X_MS.translation().x() << " " << frame.X_MS.translation().y() << " "
     << frame.X_MS.translation().z() << " " << q.w() << " " << q.x() << " " << q.y() << " "
     << q.z();
  // cloud_M's VIEWPOINT is the sensor's pose in M at the frame start.
  WritePcd(dir / "cloud_M.pcd", frame.points_M, frame.point_time_s, true, vp.str());
  if (c.write_ply) {
    WritePly(dir / "cloud_S.ply", pts_S, frame.point_time_s, false);
    WritePly(dir / "cloud_M.ply", frame.points_M, frame.point_time_s, true);
  }
  nlohmann::json j;
  j["sensor"] = c.name;
  j["t_us"] = frame.t.us();
  j["t_s"] = frame.t.seconds();
  j["rows"] = frame.rows;
  j["cols"] = frame.cols;
  j["X_MS"] = PoseJson(frame.X_MS);
  if (meta.X_LS) j["X_LS"] = PoseJson(*meta.X_LS);
  if (std::isfinite(meta.site_lat_rad)) {
    j["site"] = {{"lat_deg", meta.site_lat_rad * kRadToDeg},
                 {"lon_deg", meta.site_lon_rad * kRadToDeg}};
  }
  j["intrinsics"] = {
      {"model", "pinhole: d_S = normalize((col + 0.5 - cx) / fx, (row + 0.5 - cy) / fy, 1)"},
      {"fx", sensor.fx()},
      {"fy", sensor.fy()},
      {"cx", 0.5 * frame.cols},
      {"cy", 0.5 * frame.rows},
      {"fov_x_deg", c.fov_x_rad * kRadToDeg},
      {"fov_y_deg", c.fov_y_rad * kRadToDeg},
      {"beam_divergence_mrad", c.beam_divergence_rad * 1e3},
      {"subrays", c.subrays}};
  j["timing"] = {{"rate_hz", c.rate_hz},
                 {"scan", ScanPatternToString(c.scan)},
                 {"readout_time_s", c.readout_time_s},
                 {"pixel_time", "cloud t field: seconds after t_s"}};
  j["noise"] = {{"range_noise_sigma_m", c.range_noise_sigma_m},
                {"dropout_probability", c.dropout_probability},
                {"min_range_m", c.min_range_m},
                {"max_range_m", c.max_range_m}};
  j["preview"] = {
      {"file", "range_preview.png"},
      {"encoding", "uint16: 0 = no return, 1 + round(65534 (r - min) / (max - min))"},
      {"min_range_m", std::isfinite(span[0]) ? nlohmann::json(span[0]) : nlohmann::json()},
      {"max_range_m", std::isfinite(span[1]) ? nlohmann::json(span[1]) : nlohmann::json()}};
  j["valid_pixels"] = frame.valid_count();
  j["no_return_pixels"] = frame.rows * frame.cols - frame.valid_count();
  j["seed"] = meta.seed;
  if (!meta.terrain.empty()) j["terrain"] = meta.terrain;
  j["files"] = {{"range", "range.tif"}, {"cloud_S", "cloud_S.pcd"}, {"cloud_M", "cloud_M.pcd"}};
  if (c.write_ply) {
    j["files"]["cloud_S_ply"] = "cloud_S.ply";
    j["files"]["cloud_M_ply"] = "cloud_M.ply";
  }
  WriteFileAtomically(dir / "frame.json", j.dump(2) + "\n");
}

}  // namespace trnsim
