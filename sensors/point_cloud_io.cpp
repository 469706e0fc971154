#include "sensors/point_cloud_io.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/errors.h"
#include "core/output.h"

namespace trnsim {

namespace {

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

// The scalar kinds a record field may hold.
enum class FieldKind { kFloat32, kFloat64, kUint32, kInt32 };

// The kind of a PCD (TYPE, SIZE) pair or a PLY property type (size 0: from
// the name); false when unsupported.
bool KindOf(const std::string& type, int size, FieldKind* kind) {
  if (type == "F" && size == 4)
    *kind = FieldKind::kFloat32;
  else if (type == "F" && size == 8)
    *kind = FieldKind::kFloat64;
  else if (type == "U" && size == 4)
    *kind = FieldKind::kUint32;
  else if (type == "I" && size == 4)
    *kind = FieldKind::kInt32;
  else if (size == 0 && (type == "float" || type == "float32"))
    *kind = FieldKind::kFloat32;
  else if (size == 0 && (type == "double" || type == "float64"))
    *kind = FieldKind::kFloat64;
  else if (size == 0 && (type == "uint" || type == "uint32"))
    *kind = FieldKind::kUint32;
  else if (size == 0 && (type == "int" || type == "int32"))
    *kind = FieldKind::kInt32;
  else
    return false;
  return true;
}

int SizeOf(FieldKind k) { return k == FieldKind::kFloat64 ? 8 : 4; }

double ReadValue(const char* p, FieldKind kind) {
  switch (kind) {
    case FieldKind::kFloat32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case FieldKind::kFloat64: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    case FieldKind::kUint32: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case FieldKind::kInt32: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
  return 0.0;
}

// Decodes `count` binary little-endian records of `kinds` from bytes[pos..]
// (the data part of a PCD or PLY file).
void DecodeRecords(const std::filesystem::path& path, std::string_view bytes, size_t pos,
                   int64_t count, const std::vector<FieldKind>& kinds, const char* size_message,
                   PointCloudFile* pc) {
  size_t rec = 0;
  for (FieldKind k : kinds) rec += static_cast<size_t>(SizeOf(k));
  const size_t data = bytes.size() - pos;
  // count * rec == data, checked without overflow (rec > 0: at least one field).
  if (count < 0 || data % rec != 0 || static_cast<uint64_t>(count) != data / rec) {
    throw DataError(path, size_message);
  }
  pc->points.assign(static_cast<size_t>(count), std::vector<double>(kinds.size()));
  for (size_t i = 0; i < static_cast<size_t>(count); ++i) {
    const char* p = bytes.data() + pos + i * rec;
    for (size_t f = 0; f < kinds.size(); ++f) {
      pc->points[i][f] = ReadValue(p, kinds[f]);
      p += SizeOf(kinds[f]);
    }
  }
}

// The next header line of bytes[*pos..] (without '\n'); false at the end.
bool NextLine(std::string_view bytes, size_t* pos, std::string* line) {
  if (*pos >= bytes.size()) return false;
  const size_t eol = bytes.find('\n', *pos);
  if (eol == std::string_view::npos) return false;
  *line = std::string(bytes.substr(*pos, eol - *pos));
  if (!line->empty() && line->back() == '\r') line->pop_back();
  *pos = eol + 1;
  return true;
}

}  // namespace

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

PointCloudFile ParsePcd(std::string_view bytes, const std::filesystem::path& path) {
  PointCloudFile pc;
  size_t pos = 0;
  int64_t npoints = -1;
  std::vector<int> counts;
  bool data_line = false;
  std::string line;
  while (!data_line) {
    if (!NextLine(bytes, &pos, &line)) {
      throw DataError(path, "PCD header is not terminated (no DATA line)");
    }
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
      if (!(ls >> npoints) || npoints < 0) throw DataError(path, "bad PCD POINTS line");
    } else if (key == "VIEWPOINT") {
      std::string rest;
      std::getline(ls >> std::ws, rest);
      pc.viewpoint = rest;
    } else if (key == "DATA") {
      std::string mode;
      ls >> mode;
      if (mode != "binary") throw DataError(path, "only binary PCD is supported, got DATA " + mode);
      data_line = true;
    }
  }
  if (npoints < 0 || pc.fields.empty() || pc.fields.size() != pc.sizes.size() ||
      pc.fields.size() != pc.types.size()) {
    throw DataError(path, "malformed PCD header (FIELDS, SIZE, TYPE and POINTS must agree)");
  }
  for (int c : counts) {
    if (c != 1) throw DataError(path, "PCD fields with COUNT != 1 are not supported");
  }
  std::vector<FieldKind> kinds(pc.fields.size());
  for (size_t f = 0; f < kinds.size(); ++f) {
    if (!KindOf(pc.types[f], pc.sizes[f], &kinds[f])) {
      throw DataError(path, "unsupported PCD field '" + pc.fields[f] + "' (TYPE " + pc.types[f] +
                                ", SIZE " + std::to_string(pc.sizes[f]) + ")");
    }
  }
  DecodeRecords(path, bytes, pos, npoints, kinds,
                "PCD data size does not match POINTS x record size", &pc);
  return pc;
}

PointCloudFile ParsePly(std::string_view bytes, const std::filesystem::path& path) {
  PointCloudFile pc;
  if (!bytes.starts_with("ply\n") && !bytes.starts_with("ply\r\n")) {
    throw DataError(path, "not a PLY file (no 'ply' magic line)");
  }
  size_t pos = 0;
  int64_t nvert = -1;
  bool ok_format = false, ended = false, have_element = false;
  std::vector<FieldKind> kinds;
  std::string line;
  while (!ended && NextLine(bytes, &pos, &line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string f;
      ls >> f;
      ok_format = f == "binary_little_endian";
      if (!ok_format) throw DataError(path, "only binary_little_endian PLY is supported");
    } else if (key == "element") {
      std::string name;
      ls >> name >> nvert;
      if (name != "vertex" || have_element) {
        throw DataError(path, "only a single vertex element is supported");
      }
      if (!ls || nvert < 0) throw DataError(path, "bad PLY vertex count");
      have_element = true;
    } else if (key == "property") {
      std::string type, name;
      ls >> type >> name;
      FieldKind kind;
      if (!have_element || !KindOf(type, 0, &kind)) {
        throw DataError(path, "unsupported PLY property '" + line + "'");
      }
      kinds.push_back(kind);
      pc.types.push_back(type);
      pc.fields.push_back(name);
      pc.sizes.push_back(SizeOf(kind));
    } else if (key == "end_header") {
      ended = true;
    }
  }
  if (!ok_format || !ended || nvert < 0 || pc.fields.empty()) {
    throw DataError(path, "malformed or unsupported PLY header");
  }
  DecodeRecords(path, bytes, pos, nvert, kinds, "PLY data size does not match the vertex count",
                &pc);
  return pc;
}

PointCloudFile ReadPcd(const std::filesystem::path& path) { return ParsePcd(ReadAll(path), path); }

PointCloudFile ReadPly(const std::filesystem::path& path) { return ParsePly(ReadAll(path), path); }

}  // namespace trnsim
