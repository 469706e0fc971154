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

template <typename T>
void Put(std::string* out, T v) {
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));  // little-endian hosts only (x86-64, aarch64)
  out->append(buf, sizeof(T));
}

std::string PackPoints(const std::vector<Eigen::Vector3d>& xyz, const std::vector<float>& t,
                       bool double_xyz) {
  std::string data;
  data.reserve(xyz.size() * (double_xyz ? 28 : 16));
  for (size_t i = 0; i < xyz.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (double_xyz) {
        Put<double>(&data, xyz[i][k]);
      } else {
        Put<float>(&data, static_cast<float>(xyz[i][k]));
      }
    }
    if (!t.empty()) Put<float>(&data, t[i]);
  }
  return data;
}

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path, "cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double ReadValue(const char* p, const std::string& type, int size) {
  if ((type == "F" && size == 4) || type == "float" || type == "float32") {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if ((type == "F" && size == 8) || type == "double" || type == "float64") {
    double v;
    std::memcpy(&v, p, 8);
    return v;
  }
  if ((type == "U" && size == 4) || type == "uint" || type == "uint32") {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if ((type == "I" && size == 4) || type == "int" || type == "int32") {
    int32_t v;
    std::memcpy(&v, p, 4);
    return v;
  }
  throw std::invalid_argument("unsupported field type " + type);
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

void WritePcd(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& xyz,
              const std::vector<float>& t, bool double_xyz, const std::string& viewpoint) {
  const bool has_t = !t.empty();
  const char* s = double_xyz ? "8" : "4";
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format (trnsim flash LIDAR)\n"
    << "VERSION 0.7\n"
    << "FIELDS x y z" << (has_t ? " t" : "") << "\n"
    << "SIZE " << s << " " << s << " " << s << (has_t ? " 4" : "") << "\n"
    << "TYPE F F F" << (has_t ? " F" : "") << "\n"
    << "COUNT 1 1 1" << (has_t ? " 1" : "") << "\n"
    << "WIDTH " << xyz.size() << "\nHEIGHT 1\n"
    << "VIEWPOINT " << viewpoint << "\n"
    << "POINTS " << xyz.size() << "\nDATA binary\n";
  WriteFileAtomically(path, h.str() + PackPoints(xyz, t, double_xyz));
}

void WritePly(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& xyz,
              const std::vector<float>& t, bool double_xyz) {
  const char* type = double_xyz ? "double" : "float";
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment trnsim flash LIDAR\n"
    << "element vertex " << xyz.size() << "\n"
    << "property " << type << " x\nproperty " << type << " y\nproperty " << type << " z\n";
  if (!t.empty()) h << "property float t\n";
  h << "end_header\n";
  WriteFileAtomically(path, h.str() + PackPoints(xyz, t, double_xyz));
}

namespace {
// Decodes `count` binary little-endian records of pc->fields from bytes[pos..]
// (the data part of a PCD or PLY file).
void DecodeRecords(const std::filesystem::path& path, const std::string& bytes, size_t pos,
                   int64_t count, const char* size_message, PointCloudFile* pc) {
  size_t rec = 0;
  for (int s : pc->sizes) rec += static_cast<size_t>(s);
  if (bytes.size() - pos != static_cast<size_t>(count) * rec) throw DataError(path, size_message);
  pc->points.resize(count);
  try {
    for (int64_t i = 0; i < count; ++i) {
      const char* p = bytes.data() + pos + i * rec;
      for (size_t f = 0; f < pc->fields.size(); ++f) {
        pc->points[i].push_back(ReadValue(p, pc->types[f], pc->sizes[f]));
        p += pc->sizes[f];
      }
    }
  } catch (const std::invalid_argument& e) {
    throw DataError(path, e.what());
  }
}
}  // namespace

PointCloudFile ReadPcd(const std::filesystem::path& path) {
  const std::string bytes = ReadAll(path);
  PointCloudFile pc;
  size_t pos = 0;
  int64_t npoints = -1;
  std::vector<int> counts;
  bool binary = false;
  while (pos < bytes.size()) {
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) throw DataError(path, "PCD header is not terminated");
    const std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "FIELDS") {
      for (std::string f; ls >> f;) pc.fields.push_back(f);
    } else if (key == "SIZE") {
      for (int v; ls >> v;) pc.sizes.push_back(v);
    } else if (key == "TYPE") {
      for (std::string v; ls >> v;) pc.types.push_back(v);
    } else if (key == "COUNT") {
      for (int v; ls >> v;) counts.push_back(v);
    } else if (key == "POINTS") {
      ls >> npoints;
    } else if (key == "VIEWPOINT") {
      pc.viewpoint = line.substr(10);
    } else if (key == "DATA") {
      std::string mode;
      ls >> mode;
      binary = mode == "binary";
      if (!binary) throw DataError(path, "only binary PCD is supported, got DATA " + mode);
      break;
    }
  }
  if (!binary || npoints < 0 || pc.fields.empty() || pc.fields.size() != pc.sizes.size() ||
      pc.fields.size() != pc.types.size()) {
    throw DataError(path, "malformed PCD header");
  }
  for (int c : counts) {
    if (c != 1) throw DataError(path, "PCD fields with COUNT != 1 are not supported");
  }
  DecodeRecords(path, bytes, pos, npoints, "PCD data size does not match POINTS x record size",
                &pc);
  return pc;
}

PointCloudFile ReadPly(const std::filesystem::path& path) {
  const std::string bytes = ReadAll(path);
  PointCloudFile pc;
  size_t pos = 0;
  int64_t nvert = -1;
  bool ok_format = false, ended = false;
  while (pos < bytes.size()) {
    const size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) break;
    const std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string f;
      ls >> f;
      ok_format = f == "binary_little_endian";
    } else if (key == "element") {
      std::string name;
      ls >> name >> nvert;
      if (name != "vertex") throw DataError(path, "only a vertex element is supported");
    } else if (key == "property") {
      std::string type, name;
      ls >> type >> name;
      pc.types.push_back(type);
      pc.fields.push_back(name);
      pc.sizes.push_back(type == "double" || type == "float64" ? 8 : 4);
    } else if (key == "end_header") {
      ended = true;
      break;
    }
  }
  if (bytes.rfind("ply\n", 0) != 0 || !ok_format || !ended || nvert < 0 || pc.fields.empty()) {
    throw DataError(path, "malformed or unsupported PLY header");
  }
  DecodeRecords(path, bytes, pos, nvert, "PLY data size does not match the vertex count", &pc);
  return pc;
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
