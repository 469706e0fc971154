#include "env/gravity_field.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/output.h"

// No gravity-file reader ships as a Debian package (GMAT and SHTOOLS are not
// libraries we can link), so the two small text formats are parsed here.

namespace trnsim {

void SphericalHarmonicCoefficients::Resize(int new_degree) {
  degree = new_degree;
  const std::size_t size = Index(new_degree + 1, 0);
  C.assign(size, 0.0);
  S.assign(size, 0.0);
  C[0] = 1.0;
}

SphericalHarmonicCoefficients SphericalHarmonicCoefficients::Truncated(int n_max) const {
  if (n_max < 0 || n_max > degree) {
    throw DataError(source, fmt::format("degree {} requested but the field {} has degree {}", n_max,
                                        name, degree));
  }
  SphericalHarmonicCoefficients out = *this;
  out.degree = n_max;
  out.C.resize(Index(n_max + 1, 0));
  out.S.resize(Index(n_max + 1, 0));
  return out;
}

double NormalizationFactor(int n, int m) {
  // sqrt((2 - δm0)(2n+1)(n-m)!/(n+m)!) through lgamma: finite for any degree.
  const double log_ratio = std::lgamma(n - m + 1.0) - std::lgamma(n + m + 1.0);
  return std::sqrt((m == 0 ? 1.0 : 2.0) * (2.0 * n + 1.0)) * std::exp(0.5 * log_ratio);
}

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) {
    s.remove_prefix(1);
  }
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n')) {
    s.remove_suffix(1);
  }
  return s;
}

// Splits text into lines (LF or CRLF); keeps line numbers 1-based.
std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

class LineError {
 public:
  LineError(const std::filesystem::path& path, std::size_t line) : path_(path), line_(line) {}
  [[noreturn]] void Throw(const std::string& what) const {
    throw DataError(path_, fmt::format("line {}: {}", line_, what));
  }

 private:
  const std::filesystem::path& path_;
  std::size_t line_;
};

// A double in Fortran or C notation ("1.2e-05", "1.2D-05"); the whole field must parse.
bool ParseDouble(std::string_view field, double* value) {
  field = Trim(field);
  if (field.empty()) return false;
  std::string s(field);
  std::replace(s.begin(), s.end(), 'D', 'e');
  std::replace(s.begin(), s.end(), 'd', 'e');
  const char* begin = s.data();
  if (*begin == '+') ++begin;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

bool ParseInt(std::string_view field, int* value) {
  field = Trim(field);
  if (field.empty()) return false;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), *value);
  return ec == std::errc() && ptr == field.data() + field.size();
}

std::string_view Columns(std::string_view line, std::size_t begin, std::size_t count) {
  if (begin >= line.size()) return {};
  return line.substr(begin, count);
}

void Normalize(SphericalHarmonicCoefficients* k) {
  for (int n = 1; n <= k->degree; ++n) {
    for (int m = 0; m <= n; ++m) {
      const double f = 1.0 / NormalizationFactor(n, m);
      k->C[SphericalHarmonicCoefficients::Index(n, m)] *= f;
      k->S[SphericalHarmonicCoefficients::Index(n, m)] *= f;
    }
  }
}

}  // namespace

// GMAT .cof layout (read from LP165P.cof, Fortran-style fixed columns, 0-based):
//   "COMMENT   k"  followed by k free-text lines
//   "POTFIELD" degree [8,11) order [11,14) (int) [14,17) then GM [m^3/s^2],
//              reference radius [m], normalized flag (1 = fully normalized)
//   "RECOEF  " n [8,11) m [11,14) C [14,38) S [38,59) (S absent when m = 0);
//              C and S touch when S is negative, so the columns, not spaces, split them.
//   "END"
SphericalHarmonicCoefficients ParseCofText(std::string_view text,
                                           const std::filesystem::path& path) {
  SphericalHarmonicCoefficients k;
  k.source = path.string();
  k.name = path.stem().string();
  const std::vector<std::string_view> lines = SplitLines(text);
  bool have_header = false;
  bool normalized = true;
  bool ended = false;
  std::vector<char> seen;
  for (std::size_t i = 0; i < lines.size() && !ended; ++i) {
    const LineError err(path, i + 1);
    const std::string_view line = lines[i];
    const std::string_view trimmed = Trim(line);
    if (trimmed.empty()) continue;
    if (trimmed.starts_with("COMMENT")) {
      int count = 0;
      const std::string_view rest = Trim(trimmed.substr(7));
      if (!rest.empty() && !ParseInt(rest, &count)) err.Throw("bad COMMENT line count");
      i += static_cast<std::size_t>(std::max(count, 0));
      continue;
    }
    if (trimmed.starts_with("END")) {
      ended = true;
      continue;
    }
    if (line.starts_with("POTFIELD")) {
      if (have_header) err.Throw("second POTFIELD line");
      int degree = 0;
      int order = 0;
      if (!ParseInt(Columns(line, 8, 3), &degree) || !ParseInt(Columns(line, 11, 3), &order) ||
          degree < 0 || order < 0 || order > degree) {
        err.Throw("bad POTFIELD degree/order (columns 9-14)");
      }
      // GM, radius and flag are positive numbers separated by blanks.
      std::vector<double> values;
      std::string_view rest = Columns(line, 17, std::string_view::npos);
      while (!Trim(rest).empty()) {
        rest = Trim(rest);
        const std::size_t sp = rest.find_first_of(" \t");
        double v = 0.0;
        if (!ParseDouble(rest.substr(0, sp), &v)) {
          err.Throw(fmt::format("bad POTFIELD number '{}'", rest.substr(0, sp)));
        }
        values.push_back(v);
        if (sp == std::string_view::npos) break;
        rest = rest.substr(sp);
      }
      if (values.size() < 3) err.Throw("POTFIELD needs GM, reference radius and normalized flag");
      k.gm_m3ps2 = values[0];
      k.reference_radius_m = values[1];
      normalized = values[2] != 0.0;
      if (!(k.gm_m3ps2 > 0.0) || !(k.reference_radius_m > 0.0)) {
        err.Throw("GM and reference radius must be positive");
      }
      k.Resize(degree);
      seen.assign(k.C.size(), 0);
      have_header = true;
      continue;
    }
    if (line.starts_with("RECOEF")) {
      if (!have_header) err.Throw("RECOEF before the POTFIELD header");
      int n = 0;
      int m = 0;
      if (!ParseInt(Columns(line, 8, 3), &n) || !ParseInt(Columns(line, 11, 3), &m)) {
        err.Throw("bad degree/order (columns 9-14)");
      }
      if (n < 0 || m < 0 || m > n) err.Throw(fmt::format("bad degree/order n={} m={}", n, m));
      if (n > k.degree) {
        err.Throw(fmt::format("degree {} exceeds the POTFIELD degree {}", n, k.degree));
      }
      double c = 0.0;
      double s = 0.0;
      if (!ParseDouble(Columns(line, 14, 24), &c)) {
        err.Throw(
            fmt::format("bad C coefficient '{}' (columns 15-38)", Trim(Columns(line, 14, 24))));
      }
      const std::string_view s_field = Trim(Columns(line, 38, std::string_view::npos));
      if (!s_field.empty() && !ParseDouble(s_field, &s)) {
        err.Throw(fmt::format("bad S coefficient '{}' (columns 39-59)", s_field));
      }
      const std::size_t idx = SphericalHarmonicCoefficients::Index(n, m);
      if (seen[idx]) err.Throw(fmt::format("duplicate coefficient n={} m={}", n, m));
      seen[idx] = 1;
      k.C[idx] = c;
      k.S[idx] = s;
      continue;
    }
    err.Throw(fmt::format("unrecognised line '{}'", trimmed.substr(0, 40)));
  }
  if (!have_header) throw DataError(path, "no POTFIELD header line (not a GMAT .cof file?)");
  if (!ended) throw DataError(path, "no END line (truncated file?)");
  if (!normalized) Normalize(&k);
  return k;
}

// PDS SHADR: header "R_km, GM_km3s2, sigmaGM, degree, order, normalization, lon, lat",
// then "n, m, C, S, sigmaC, sigmaS" lines; commas and/or blanks separate fields.
SphericalHarmonicCoefficients ParseShadrText(std::string_view text,
                                             const std::filesystem::path& path) {
  SphericalHarmonicCoefficients k;
  k.source = path.string();
  k.name = path.stem().string();
  const std::vector<std::string_view> lines = SplitLines(text);
  auto fields_of = [](std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',')) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != ',') ++j;
      out.push_back(line.substr(i, j - i));
      i = j;
    }
    return out;
  };
  bool have_header = false;
  int normalization = 1;
  std::vector<char> seen;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const LineError err(path, i + 1);
    const std::string_view trimmed = Trim(lines[i]);
    if (trimmed.empty() || trimmed.front() == '#') continue;
    const std::vector<std::string_view> f = fields_of(trimmed);
    if (!have_header) {
      if (f.size() < 6) err.Throw("SHADR header needs R, GM, sigma, degree, order, normalization");
      double r_km = 0.0;
      double gm_km3 = 0.0;
      double sigma = 0.0;
      int degree = 0;
      int order = 0;
      if (!ParseDouble(f[0], &r_km) || !(r_km > 0.0)) err.Throw("bad reference radius (km)");
      if (!ParseDouble(f[1], &gm_km3) || !(gm_km3 > 0.0)) err.Throw("bad GM (km^3/s^2)");
      if (!ParseDouble(f[2], &sigma)) err.Throw("bad GM uncertainty");
      if (!ParseInt(f[3], &degree) || degree < 0) err.Throw("bad degree");
      if (degree > kMaxGravityFileDegree) {
        err.Throw(
            fmt::format("degree {} above the supported maximum {}", degree, kMaxGravityFileDegree));
      }
      if (!ParseInt(f[4], &order) || order < 0 || order > degree) err.Throw("bad order");
      if (!ParseInt(f[5], &normalization) || normalization < 0 || normalization > 1) {
        err.Throw("normalization state must be 0 (unnormalized) or 1 (fully normalized)");
      }
      k.reference_radius_m = r_km * 1e3;
      k.gm_m3ps2 = gm_km3 * 1e9;
      k.Resize(degree);
      seen.assign(k.C.size(), 0);
      have_header = true;
      continue;
    }
    if (f.size() < 4) err.Throw("expected n, m, C, S[, sigmaC, sigmaS]");
    int n = 0;
    int m = 0;
    double c = 0.0;
    double s = 0.0;
    if (!ParseInt(f[0], &n) || !ParseInt(f[1], &m) || n < 0 || m < 0 || m > n) {
      err.Throw(fmt::format("bad degree/order '{}, {}'", f[0], f[1]));
    }
    if (n > k.degree) err.Throw(fmt::format("degree {} exceeds the header degree {}", n, k.degree));
    if (!ParseDouble(f[2], &c)) err.Throw(fmt::format("bad C coefficient '{}'", f[2]));
    if (!ParseDouble(f[3], &s)) err.Throw(fmt::format("bad S coefficient '{}'", f[3]));
    for (std::size_t j = 4; j < f.size(); ++j) {
      double sigma = 0.0;
      if (!ParseDouble(f[j], &sigma)) err.Throw(fmt::format("bad number '{}'", f[j]));
    }
    const std::size_t idx = SphericalHarmonicCoefficients::Index(n, m);
    if (seen[idx]) err.Throw(fmt::format("duplicate coefficient n={} m={}", n, m));
    seen[idx] = 1;
    k.C[idx] = c;
    k.S[idx] = s;
  }
  if (!have_header) throw DataError(path, "empty SHADR file (no header line)");
  if (k.C[0] != 1.0 && seen[0]) {
    throw DataError(path, fmt::format("C00 = {} (expected 1)", k.C[0]));
  }
  k.C[0] = 1.0;
  if (normalization == 0) Normalize(&k);
  return k;
}

SphericalHarmonicCoefficients ReadGravityCoefficients(const std::filesystem::path& path) {
  const std::string text = ReadTextFile(path);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext == ".cof") return ParseCofText(text, path);
  if (ext == ".tab" || ext == ".sha") return ParseShadrText(text, path);
  const std::string_view head = Trim(std::string_view(text).substr(0, 64));
  if (head.starts_with("COMMENT") || head.starts_with("POTFIELD")) return ParseCofText(text, path);
  return ParseShadrText(text, path);
}

}  // namespace trnsim
