#include "env/geo_raster.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace trnsim {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kHalfPi = kPi / 2;

// Keys' cubic convolution weights (a = -0.5) for offsets -1, 0, 1, 2 at t in [0, 1].
inline void CubicWeights(double t, double w[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = -0.5 * t3 + t2 - 0.5 * t;
  w[1] = 1.5 * t3 - 2.5 * t2 + 1.0;
  w[2] = -1.5 * t3 + 2.0 * t2 + 0.5 * t;
  w[3] = 0.5 * t3 - 0.5 * t2;
}
}  // namespace

std::string InterpolationToString(Interpolation interp) {
  switch (interp) {
    case Interpolation::kBilinear:
      return "bilinear";
    case Interpolation::kBicubic:
      return "bicubic";
  }
  return "bilinear";
}

Interpolation StringToInterpolation(std::string_view name) {
  if (name == "bilinear") return Interpolation::kBilinear;
  if (name == "bicubic") return Interpolation::kBicubic;
  throw std::invalid_argument("unknown interpolation '" + std::string(name) +
                              "' (expected bilinear or bicubic)");
}

GeoGrid MakeLocalGrid(double lat_rad, double lon_rad, double size_east_m, double size_north_m,
                      double res_m, const Ellipsoid& e) {
  if (!(res_m > 0) || !(size_east_m > 0) || !(size_north_m > 0)) {
    throw std::invalid_argument("MakeLocalGrid: sizes and resolution must be positive");
  }
  const double s = std::sin(lat_rad);
  const double w = 1.0 - e.e2() * s * s;
  const double N = e.a() / std::sqrt(w);
  const double M = e.a() * (1.0 - e.e2()) / (w * std::sqrt(w));
  const double coslat = std::cos(lat_rad);
  if (coslat < 1e-6) throw std::invalid_argument("MakeLocalGrid: site too close to a pole");
  GeoGrid g;
  g.cols = std::max(2, static_cast<int>(std::lround(size_east_m / res_m)));
  g.rows = std::max(2, static_cast<int>(std::lround(size_north_m / res_m)));
  g.dlat_rad = -res_m / M;  // row 0 north
  g.dlon_rad = res_m / (N * coslat);
  g.lat0_rad = lat_rad - 0.5 * (g.rows - 1) * g.dlat_rad;
  g.lon0_rad = lon_rad - 0.5 * (g.cols - 1) * g.dlon_rad;
  return g;
}

GeoRaster::GeoRaster(const GeoGrid& grid, float fill) : grid_(grid) {
  if (grid.rows < 2 || grid.cols < 2 || grid.dlat_rad == 0.0 || !(grid.dlon_rad > 0.0) ||
      !std::isfinite(grid.lat0_rad) || !std::isfinite(grid.lon0_rad)) {
    throw std::invalid_argument("GeoRaster: bad grid geometry");
  }
  data_.assign(static_cast<size_t>(grid.rows) * grid.cols, fill);
  Update();
}

void GeoRaster::Update() {
  const double span = grid_.cols * grid_.dlon_rad;
  wraps_ = std::abs(span - 2 * kPi) < 1e-6 * 2 * kPi;
  const double lat_a = grid_.lat_of_row(0), lat_b = grid_.lat_of_row(grid_.rows - 1);
  const double lat_n = std::max(lat_a, lat_b), lat_s = std::min(lat_a, lat_b);
  const double adlat = std::abs(grid_.dlat_rad);
  north_pole_ = wraps_ && (kHalfPi - lat_n) <= adlat * (1 + 1e-6) && lat_n <= kHalfPi + 1e-12;
  south_pole_ = wraps_ && (lat_s + kHalfPi) <= adlat * (1 + 1e-6) && lat_s >= -kHalfPi - 1e-12;
  auto row_mean = [&](int r) {
    double sum = 0.0;
    int n = 0;
    for (int c = 0; c < grid_.cols; ++c) {
      const float v = at(r, c);
      if (std::isfinite(v)) {
        sum += v;
        ++n;
      }
    }
    return n > 0 ? sum / n : kNaN;
  };
  const int r_n = lat_a >= lat_b ? 0 : grid_.rows - 1;
  const int r_s = lat_a >= lat_b ? grid_.rows - 1 : 0;
  north_pole_value_ = north_pole_ ? row_mean(r_n) : kNaN;
  south_pole_value_ = south_pole_ ? row_mean(r_s) : kNaN;
}

GeoBox GeoRaster::bounds() const {
  GeoBox b;
  const double lat_a = grid_.lat_of_row(0), lat_b = grid_.lat_of_row(grid_.rows - 1);
  b.lat_min_rad = south_pole_ ? -kHalfPi : std::min(lat_a, lat_b);
  b.lat_max_rad = north_pole_ ? kHalfPi : std::max(lat_a, lat_b);
  if (wraps_) {
    b.lon_min_rad = -kPi;
    b.lon_max_rad = kPi;
  } else {
    b.lon_min_rad = WrapLongitude(grid_.lon0_rad);
    b.lon_max_rad = WrapLongitude(grid_.lon_of_col(grid_.cols - 1));
  }
  b.global = wraps_ && north_pole_ && south_pole_;
  return b;
}

bool GeoRaster::ToGrid(double lat, double lon, double* v, double* u, double* pole_t,
                       double* pole_value) const {
  if (!std::isfinite(lat) || !std::isfinite(lon)) return false;
  // Reflect across a pole.
  if (lat > kHalfPi) {
    lat = kPi - lat;
    lon += kPi;
  } else if (lat < -kHalfPi) {
    lat = -kPi - lat;
    lon += kPi;
  }
  *pole_t = 0.0;
  *pole_value = 0.0;
  const double last = grid_.rows - 1;
  double vv = (lat - grid_.lat0_rad) / grid_.dlat_rad;
  constexpr double kEps = 1e-9;
  if (vv < -kEps || vv > last + kEps) {
    const double lat_a = grid_.lat0_rad, lat_b = grid_.lat_of_row(last);
    const double lat_n = std::max(lat_a, lat_b), lat_s = std::min(lat_a, lat_b);
    if (north_pole_ && lat > lat_n) {
      *pole_t = std::min(1.0, (lat - lat_n) / std::max(kHalfPi - lat_n, 1e-300));
      *pole_value = north_pole_value_;
      vv = lat_a >= lat_b ? 0.0 : last;
    } else if (south_pole_ && lat < lat_s) {
      *pole_t = std::min(1.0, (lat_s - lat) / std::max(lat_s + kHalfPi, 1e-300));
      *pole_value = south_pole_value_;
      vv = lat_a >= lat_b ? last : 0.0;
    } else {
      return false;
    }
  }
  *v = std::clamp(vv, 0.0, last);
  double d = lon - grid_.lon0_rad;
  if (wraps_) {
    double uu = d / grid_.dlon_rad;
    uu -= std::floor(uu / grid_.cols) * grid_.cols;
    if (uu >= grid_.cols) uu = 0.0;
    *u = uu;
    return true;
  }
  d = WrapLongitude(d);
  if (d < -kEps * grid_.dlon_rad) d += 2 * kPi;
  const double uu = d / grid_.dlon_rad;
  const double lastc = grid_.cols - 1;
  if (uu > lastc + kEps) return false;
  *u = std::clamp(uu, 0.0, lastc);
  return true;
}

int GeoRaster::WrapCol(int c) const {
  if (wraps_) {
    c %= grid_.cols;
    return c < 0 ? c + grid_.cols : c;
  }
  return std::clamp(c, 0, grid_.cols - 1);
}

double GeoRaster::Bilinear(double v, double u) const {
  int r0 = static_cast<int>(std::floor(v));
  r0 = std::min(r0, grid_.rows - 2);
  const double fv = v - r0;
  int c0 = static_cast<int>(std::floor(u));
  if (!wraps_) c0 = std::min(c0, grid_.cols - 2);
  const double fu = u - c0;
  const int c1 = WrapCol(c0 + 1);
  c0 = WrapCol(c0);
  const double h00 = at(r0, c0), h01 = at(r0, c1), h10 = at(r0 + 1, c0), h11 = at(r0 + 1, c1);
  return (1 - fv) * ((1 - fu) * h00 + fu * h01) + fv * ((1 - fu) * h10 + fu * h11);
}

double GeoRaster::Bicubic(double v, double u) const {
  int r0 = static_cast<int>(std::floor(v));
  r0 = std::min(r0, grid_.rows - 2);
  const double fv = v - r0;
  int c0 = static_cast<int>(std::floor(u));
  if (!wraps_) c0 = std::min(c0, grid_.cols - 2);
  const double fu = u - c0;
  double wr[4], wc[4];
  CubicWeights(fv, wr);
  CubicWeights(fu, wc);
  int cols[4];
  for (int j = 0; j < 4; ++j) cols[j] = WrapCol(c0 - 1 + j);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    const int r = std::clamp(r0 - 1 + i, 0, grid_.rows - 1);
    const float* row = &data_[static_cast<size_t>(r) * grid_.cols];
    const double line =
        wc[0] * row[cols[0]] + wc[1] * row[cols[1]] + wc[2] * row[cols[2]] + wc[3] * row[cols[3]];
    sum += wr[i] * line;
  }
  return sum;
}

double GeoRaster::Sample(double lat, double lon, Interpolation interp) const {
  double v = 0, u = 0, t = 0, pole = 0;
  if (!ToGrid(lat, lon, &v, &u, &t, &pole)) return kNaN;
  double h = Bilinear(v, u);
  if (interp == Interpolation::kBicubic && std::isfinite(h)) {
    const double hc = Bicubic(v, u);
    if (std::isfinite(hc)) h = hc;  // else: a hole in the outer ring, keep bilinear
  }
  if (t > 0.0) h = (1.0 - t) * h + t * pole;
  return h;
}

bool GeoRaster::Covers(double lat, double lon) const {
  double v = 0, u = 0, t = 0, pole = 0;
  return ToGrid(lat, lon, &v, &u, &t, &pole);
}

int64_t GeoRaster::CountNoData() const {
  return std::count_if(data_.begin(), data_.end(), [](float x) { return std::isnan(x); });
}

double GeoRaster::CalcSpacing_m(double radius_m) const {
  const double lat_c = grid_.lat_of_row(0.5 * (grid_.rows - 1));
  const double dy = std::abs(grid_.dlat_rad) * radius_m;
  const double dx = grid_.dlon_rad * radius_m * std::max(std::cos(lat_c), 1e-6);
  return std::min(dx, dy);
}

GeoRaster SampleTerrain(const TerrainSource& source, const GeoGrid& grid) {
  GeoRaster out(grid);
  for (int r = 0; r < grid.rows; ++r) {
    const double lat = grid.lat_of_row(r);
    for (int c = 0; c < grid.cols; ++c) {
      out.at(r, c) = static_cast<float>(source.CalcHeight(lat, grid.lon_of_col(c)));
    }
  }
  out.Update();
  return out;
}

GeoRaster SampleTerrain(const TerrainSource& source, const GeoGrid& grid, double spacing_m,
                        int threads) {
  source.PrefetchGrid(grid, spacing_m, threads);
  GeoRaster out(grid);
  for (int r = 0; r < grid.rows; ++r) {
    const double lat = grid.lat_of_row(r);
    for (int c = 0; c < grid.cols; ++c) {
      out.at(r, c) = static_cast<float>(source.CalcHeightAt(lat, grid.lon_of_col(c), spacing_m));
    }
  }
  out.Update();
  return out;
}

}  // namespace trnsim

namespace trnsim {

bool ReferenceSurface::IsSimulationEllipsoid() const {
  if (kind == Kind::kNone) return true;
  if (kind == Kind::kSphere) return false;
  const Ellipsoid& e = Ellipsoid::Moon();
  return std::abs(equatorial_radius_m - e.a()) < 1e-3 && std::abs(polar_radius_m - e.b()) < 1e-3;
}

std::string ReferenceKindToString(ReferenceSurface::Kind kind) {
  switch (kind) {
    case ReferenceSurface::Kind::kNone:
      return "none";
    case ReferenceSurface::Kind::kSphere:
      return "sphere";
    case ReferenceSurface::Kind::kEllipsoid:
      return "ellipsoid";
  }
  return "none";
}

ReferenceSurface::Kind StringToReferenceKind(std::string_view name) {
  if (name == "none") return ReferenceSurface::Kind::kNone;
  if (name == "sphere") return ReferenceSurface::Kind::kSphere;
  if (name == "ellipsoid") return ReferenceSurface::Kind::kEllipsoid;
  throw std::invalid_argument("unknown reference surface '" + std::string(name) +
                              "' (expected none, sphere or ellipsoid)");
}

std::string ReferenceSurface::ToString() const {
  char buf[128];
  switch (kind) {
    case Kind::kNone:
      return "none (heights above the simulation ellipsoid)";
    case Kind::kSphere:
      std::snprintf(buf, sizeof buf, "sphere R=%.1f m", equatorial_radius_m);
      return buf;
    case Kind::kEllipsoid:
      std::snprintf(buf, sizeof buf, "ellipsoid a=%.1f m b=%.1f m", equatorial_radius_m,
                    polar_radius_m);
      return buf;
  }
  return "none";
}

namespace {
Ellipsoid NativeEllipsoid(const ReferenceSurface& ref) {
  if (ref.kind == ReferenceSurface::Kind::kNone) return Ellipsoid::Moon();
  if (!(ref.equatorial_radius_m > 0) || !(ref.polar_radius_m > 0) ||
      ref.polar_radius_m > ref.equatorial_radius_m) {
    throw std::invalid_argument("reference surface: bad radii (" + ref.ToString() + ")");
  }
  return Ellipsoid(ref.equatorial_radius_m, ref.polar_radius_m);
}
}  // namespace

RasterTerrain::RasterTerrain(GeoRaster raster, ReferenceSurface reference, Interpolation interp,
                             std::string description)
    : raster_(std::move(raster)),
      reference_(reference),
      interp_(interp),
      description_(std::move(description)),
      identity_(reference.IsSimulationEllipsoid()),
      native_(NativeEllipsoid(reference)) {
  resolution_m_ = raster_.CalcSpacing_m(Ellipsoid::Moon().a());
}

double RasterTerrain::CalcNativeLatitude(double lat) const {
  if (identity_) return lat;
  const Ellipsoid& e = Ellipsoid::Moon();
  const double sl = std::sin(lat), cl = std::cos(lat);
  const double N = e.a() / std::sqrt(1.0 - e.e2() * sl * sl);
  const double rho = N * cl, z = N * (1.0 - e.e2()) * sl;
  if (reference_.kind == ReferenceSurface::Kind::kSphere) return std::atan2(z, rho);
  return native_.CalcGeodetic(Eigen::Vector3d(rho, 0.0, z)).lat_rad;
}

double RasterTerrain::CalcHeight(double lat, double lon) const {
  if (identity_) return raster_.Sample(lat, lon, interp_);
  if (!std::isfinite(lat) || !std::isfinite(lon)) return kNaN;
  lat = std::clamp(lat, -kHalfPi, kHalfPi);
  const Ellipsoid& e = Ellipsoid::Moon();
  const double sl = std::sin(lat), cl = std::cos(lat);
  const double N = e.a() / std::sqrt(1.0 - e.e2() * sl * sl);
  const double rho_c = N * cl, z_c = N * (1.0 - e.e2()) * sl;  // ellipsoid point (meridian plane)
  constexpr int kMaxIter = 8;
  constexpr double kTol_m = 1e-4;  // 0.1 mm; typically 3 passes
  double H = 0.0;
  if (reference_.kind == ReferenceSurface::Kind::kSphere) {
    const double R = reference_.equatorial_radius_m;
    const double cn = rho_c * cl + z_c * sl;      // C . n
    const double cc = rho_c * rho_c + z_c * z_c;  // |C|^2
    for (int i = 0; i < kMaxIter; ++i) {
      const double psi = std::atan2(z_c + H * sl, rho_c + H * cl);
      const double h = raster_.Sample(psi, lon, interp_);
      if (!std::isfinite(h)) return kNaN;
      const double rt = R + h;
      const double H_new = -cn + std::sqrt(std::max(0.0, cn * cn - cc + rt * rt));
      const bool done = std::abs(H_new - H) < kTol_m;
      H = H_new;
      if (done) break;
    }
    return H;
  }
  for (int i = 0; i < kMaxIter; ++i) {
    const Geodetic g = native_.CalcGeodetic(Eigen::Vector3d(rho_c + H * cl, 0.0, z_c + H * sl));
    const double h = raster_.Sample(g.lat_rad, lon, interp_);
    if (!std::isfinite(h)) return kNaN;
    const double dH = h - g.alt_m;  // the normals are parallel to ~1e-4 rad
    H += dH;
    if (std::abs(dH) < kTol_m) break;
  }
  return H;
}

bool RasterTerrain::Covers(double lat, double lon) const {
  return raster_.Covers(CalcNativeLatitude(lat), lon);
}

GeoBox RasterTerrain::bounds() const {
  GeoBox b = raster_.bounds();
  if (identity_) return b;
  // Geodetic latitude of the native bounds (at h = 0).
  auto to_geodetic = [&](double native_lat) {
    if (std::abs(native_lat) >= kHalfPi) return native_lat;
    Eigen::Vector3d p;
    if (reference_.kind == ReferenceSurface::Kind::kSphere) {
      const double R = reference_.equatorial_radius_m;
      p = Eigen::Vector3d(R * std::cos(native_lat), 0.0, R * std::sin(native_lat));
    } else {
      p = native_.CalcCartesian({native_lat, 0.0, 0.0});
    }
    return Ellipsoid::Moon().CalcGeodetic(p).lat_rad;
  };
  b.lat_min_rad = to_geodetic(b.lat_min_rad);
  b.lat_max_rad = to_geodetic(b.lat_max_rad);
  return b;
}

}  // namespace trnsim
