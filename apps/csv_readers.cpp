#include "apps/csv_readers.h"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <cmath>
#include <sstream>

#include "core/errors.h"
#include "core/output.h"

namespace trnsim::apps {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitCsv(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(
        Trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

std::vector<GravityPointRow> ParseGravityPointsCsv(std::string_view text,
                                                   const std::filesystem::path& path) {
  std::istringstream in{std::string(text)};
  std::string line;
  int line_no = 0;
  std::array<int, 5> col{-1, -1, -1, -1, -1};  // name, x_m, y_m, z_m, N
  static constexpr std::array<const char*, 5> kNames{"name", "x_m", "y_m", "z_m", "N"};
  std::size_t n_fields = 0;
  std::vector<GravityPointRow> rows;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    const std::vector<std::string_view> f = SplitCsv(line);
    if (n_fields == 0) {
      for (std::size_t i = 0; i < f.size(); ++i) {
        for (std::size_t k = 0; k < kNames.size(); ++k) {
          if (f[i] == kNames[k]) col[k] = static_cast<int>(i);
        }
      }
      for (std::size_t k = 0; k < kNames.size(); ++k) {
        if (col[k] < 0) {
          throw DataError(path, fmt::format("line {}: header lacks column '{}' (needs "
                                            "name,x_m,y_m,z_m,N)",
                                            line_no, kNames[k]));
        }
      }
      n_fields = f.size();
      continue;
    }
    if (f.size() != n_fields) {
      throw DataError(
          path, fmt::format("line {}: {} fields, the header has {}", line_no, f.size(), n_fields));
    }
    GravityPointRow row;
    row.name = std::string(f[col[0]]);
    for (int k = 0; k < 3; ++k) {
      const std::string_view v = f[col[k + 1]];
      double value = 0.0;
      const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), value);
      if (v.empty() || ec != std::errc() || ptr != v.data() + v.size() || !std::isfinite(value)) {
        throw DataError(
            path, fmt::format("line {}: bad number '{}' in column {}", line_no, v, kNames[k + 1]));
      }
      row.p_MQ_M[k] = value;
    }
    const std::string_view nv = f[col[4]];
    const auto [ptr, ec] = std::from_chars(nv.data(), nv.data() + nv.size(), row.N);
    if (nv.empty() || ec != std::errc() || ptr != nv.data() + nv.size() || row.N < 0) {
      throw DataError(path,
                      fmt::format("line {}: bad degree N '{}' (an integer >= 0)", line_no, nv));
    }
    if (row.p_MQ_M.norm() < 1.0) {
      throw DataError(path, fmt::format("line {}: point at the Moon's centre", line_no));
    }
    row.line = line_no;
    rows.push_back(std::move(row));
  }
  if (n_fields == 0) throw DataError(path, "empty file (needs a header name,x_m,y_m,z_m,N)");
  return rows;
}

std::vector<TrajectoryRow> ParseTrajectoryCsv(std::string_view text,
                                              const std::filesystem::path& path) {
  std::istringstream in{std::string(text)};
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream h(line);
    std::string c;
    while (std::getline(h, c, ',')) cols.push_back(c);
  }
  auto col = [&](const std::string& name) {
    for (size_t i = 0; i < cols.size(); ++i) {
      if (cols[i] == name) return i;
    }
    throw DataError(path, "no column " + name);
  };
  const size_t it = col("t_s"), ie = col("east_m"), in_ = col("north_m"), iu = col("up_m");
  std::vector<TrajectoryRow> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) f.push_back(c);
    if (f.size() < cols.size()) continue;
    auto num = [&](size_t i) {
      const double v = ParseCsvNumber(path, line_no, cols[i], f[i]);
      if (!std::isfinite(v)) {
        throw DataError(path, fmt::format("line {}: column {} is not finite", line_no, cols[i]));
      }
      return v;
    };
    rows.push_back({num(it), {num(ie), num(in_), num(iu)}});
  }
  if (rows.size() < 2) throw DataError(path, "fewer than two trajectory rows");
  return rows;
}

}  // namespace trnsim::apps
