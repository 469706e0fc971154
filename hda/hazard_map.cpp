// Gridding, per-cell hazards, site selection and truth scoring (hda/hda.h).

#include <fmt/format.h>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

#include "core/errors.h"
#include "hda/hda.h"

namespace trnsim {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
// A window needs at least this fraction of its cells with data for a plane.
constexpr double kMinWindowCoverage = 0.5;
// A gap cell is filled when at least this many of its 8 neighbours have data.
constexpr int kMinNeighboursToFill = 3;

// Summed-area table over the cells of a grid: S(i, j) = sum of v over rows
// < i and columns < j.
class SummedArea {
 public:
  SummedArea(int rows, int cols) : rows_(rows), cols_(cols), s_((rows + 1) * size_t(cols + 1)) {}
  template <typename F>
  void Build(F value) {
    for (int i = 0; i < rows_; ++i) {
      double row = 0.0;
      for (int j = 0; j < cols_; ++j) {
        row += value(i, j);
        at(i + 1, j + 1) = at(i, j + 1) + row;
      }
    }
  }
  // Sum over rows [i0, i1] and columns [j0, j1] (inclusive, clamped).
  double Sum(int i0, int j0, int i1, int j1) const {
    i0 = std::max(i0, 0);
    j0 = std::max(j0, 0);
    i1 = std::min(i1, rows_ - 1);
    j1 = std::min(j1, cols_ - 1);
    if (i0 > i1 || j0 > j1) return 0.0;
    return at(i1 + 1, j1 + 1) - at(i0, j1 + 1) - at(i1 + 1, j0) + at(i0, j0);
  }

 private:
  double& at(int i, int j) { return s_[static_cast<size_t>(i) * (cols_ + 1) + j]; }
  double at(int i, int j) const { return s_[static_cast<size_t>(i) * (cols_ + 1) + j]; }
  int rows_, cols_;
  std::vector<double> s_;
};

// Least-squares plane from centred sums (coordinates in metres relative to
// the centre): z = a + b x + c y. Returns false when singular.
struct PlaneSums {
  double n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0;
  bool Solve(double* a, double* b, double* c) const {
    Eigen::Matrix3d A;
    A << n, sx, sy, sx, sxx, sxy, sy, sxy, syy;
    const Eigen::Vector3d r(sz, sxz, syz);
    const double det = A.determinant();
    if (!(std::abs(det) > 1e-12 * std::max(1.0, n * sxx * syy))) return false;
    const Eigen::Vector3d x = A.inverse() * r;
    *a = x(0);
    *b = x(1);
    *c = x(2);
    return true;
  }
};

// 1-D squared Euclidean distance transform (Felzenszwalb & Huttenlocher 2012)
// of f (0 at features, +inf elsewhere) over n samples, in place.
void Edt1d(std::vector<double>& f, int n, std::vector<double>& d, std::vector<int>& v,
           std::vector<double>& z) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    if (f[q] == kInf) continue;
    if (f[v[k]] == kInf) {
      v[k] = q;
      continue;
    }
    double s = ((f[q] + q * double(q)) - (f[v[k]] + v[k] * double(v[k]))) / (2.0 * (q - v[k]));
    while (s <= z[k]) {
      --k;
      s = ((f[q] + q * double(q)) - (f[v[k]] + v[k] * double(v[k]))) / (2.0 * (q - v[k]));
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  if (f[v[0]] == kInf) {
    for (int q = 0; q < n; ++q) d[q] = kInf;
  } else {
    k = 0;
    for (int q = 0; q < n; ++q) {
      while (z[k + 1] < q) ++k;
      d[q] = (q - v[k]) * double(q - v[k]) + f[v[k]];
    }
  }
  for (int q = 0; q < n; ++q) f[q] = d[q];
}

// Distance [cells] from each cell to the nearest feature cell or to the
// outside of the grid (the cell just beyond the border).
std::vector<float> CalcClearanceCells(const std::vector<uint8_t>& feature, int rows, int cols) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> g(static_cast<size_t>(rows) * cols);
  for (size_t k = 0; k < g.size(); ++k) g[k] = feature[k] ? 0.0 : kInf;
  const int m = std::max(rows, cols);
  std::vector<double> f(m), d(m), z(m + 1);
  std::vector<int> v(m);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) f[i] = g[static_cast<size_t>(i) * cols + j];
    Edt1d(f, rows, d, v, z);
    for (int i = 0; i < rows; ++i) g[static_cast<size_t>(i) * cols + j] = f[i];
  }
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) f[j] = g[static_cast<size_t>(i) * cols + j];
    Edt1d(f, cols, d, v, z);
    for (int j = 0; j < cols; ++j) g[static_cast<size_t>(i) * cols + j] = f[j];
  }
  std::vector<float> out(g.size());
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double border = std::min({i + 1, j + 1, rows - i, cols - j});
      out[static_cast<size_t>(i) * cols + j] =
          static_cast<float>(std::min(std::sqrt(g[static_cast<size_t>(i) * cols + j]), border));
    }
  }
  return out;
}

// Fills narrow gaps: `passes` times, a no-data cell with at least
// kMinNeighboursToFill of its 8 neighbours with data (in the previous pass)
// takes their mean, so a gap up to 2 * passes cells wide closes and a wider
// hole keeps its inside (only its rim, `passes` cells deep, is filled).
void FillNarrowGaps(ElevationGrid* g, int passes) {
  for (int pass = 0; pass < passes; ++pass) {
    const std::vector<float> src = g->z_m;
    bool changed = false;
    for (int i = 0; i < g->rows; ++i) {
      for (int j = 0; j < g->cols; ++j) {
        if (!std::isnan(src[g->index(i, j)])) continue;
        int n = 0;
        double sum = 0.0;
        for (int di = -1; di <= 1; ++di) {
          for (int dj = -1; dj <= 1; ++dj) {
            const int ii = i + di, jj = j + dj;
            if (ii < 0 || jj < 0 || ii >= g->rows || jj >= g->cols) continue;
            const float z = src[g->index(ii, jj)];
            if (!std::isnan(z)) {
              ++n;
              sum += z;
            }
          }
        }
        if (n >= kMinNeighboursToFill) {
          g->z_m[g->index(i, j)] = static_cast<float>(sum / n);
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
}

int HalfWindowCells(const ElevationGrid& g, double diameter_m) {
  return std::max(1, static_cast<int>(std::lround(0.5 * diameter_m / g.resolution_m)));
}

}  // namespace

bool ElevationGrid::CellOf(double e_m, double n_m, int* i, int* j) const {
  const long jj = std::lround((e_m - e0_m) / resolution_m);
  const long ii = std::lround((n_m - n0_m) / resolution_m);
  if (ii < 0 || jj < 0 || ii >= rows || jj >= cols) return false;
  *i = static_cast<int>(ii);
  *j = static_cast<int>(jj);
  return true;
}

ElevationGrid SampleElevationGrid(const TerrainSource& terrain, const LandingFrame& L,
                                  const ElevationGrid& geometry) {
  ElevationGrid g = geometry;
  g.z_m.assign(static_cast<size_t>(g.rows) * g.cols, kNaNf);
  const Ellipsoid& ell = L.ellipsoid();
  for (int i = 0; i < g.rows; ++i) {
    for (int j = 0; j < g.cols; ++j) {
      const Geodetic q = L.GeodeticOfL(Eigen::Vector3d(g.e_of(j), g.n_of(i), 0.0));
      if (!terrain.Covers(q.lat_rad, q.lon_rad)) continue;
      const double h = terrain.CalcHeight(q.lat_rad, q.lon_rad);
      if (!std::isfinite(h)) continue;
      const Eigen::Vector3d p_L = L.ToL(ell.CalcCartesian({q.lat_rad, q.lon_rad, h}));
      g.z_m[g.index(i, j)] = static_cast<float>(p_L.z());
    }
  }
  return g;
}

SiteCheck CalcSiteCheck(const ElevationGrid& g, double e_m, double n_m, double diameter_m) {
  SiteCheck s;
  const double r = 0.5 * diameter_m;
  const double r2 = r * r;
  const int h = static_cast<int>(std::ceil(r / g.resolution_m)) + 1;
  int ic = 0, jc = 0;
  if (!g.CellOf(e_m, n_m, &ic, &jc)) return s;
  PlaneSums ps;
  bool complete = true;
  std::vector<Eigen::Vector3d> cells;
  for (int i = ic - h; i <= ic + h; ++i) {
    const double y = g.n_of(i) - n_m;
    for (int j = jc - h; j <= jc + h; ++j) {
      const double x = g.e_of(j) - e_m;
      if (x * x + y * y > r2) continue;
      if (i < 0 || j < 0 || i >= g.rows || j >= g.cols || std::isnan(g.at(i, j))) {
        complete = false;
        continue;
      }
      const double z = g.at(i, j);
      cells.emplace_back(x, y, z);
      ps.n += 1;
      ps.sx += x;
      ps.sy += y;
      ps.sz += z;
      ps.sxx += x * x;
      ps.sxy += x * y;
      ps.syy += y * y;
      ps.sxz += x * z;
      ps.syz += y * z;
    }
  }
  double a = 0, b = 0, c = 0;
  if (cells.size() < 3 || !ps.Solve(&a, &b, &c)) return s;
  double rough = 0.0;
  for (const Eigen::Vector3d& q : cells) {
    rough = std::max(rough, std::abs(q.z() - (a + b * q.x() + c * q.y())));
  }
  s.complete = complete;
  s.slope_rad = std::atan(std::hypot(b, c));
  s.roughness_m = rough;
  s.height_m = a;
  return s;
}

void CalcCellHazards(const ElevationGrid& g, const HdaVehicleConfig& vehicle,
                     double roughness_margin_m, double slope_margin_rad, std::vector<float>* hazard,
                     std::vector<float>* slope_deg, std::vector<float>* roughness_m) {
  const int rows = g.rows, cols = g.cols;
  const size_t n = static_cast<size_t>(rows) * cols;
  hazard->assign(n, kNaNf);
  slope_deg->assign(n, kNaNf);
  roughness_m->assign(n, kNaNf);
  // Heights relative to their mean and coordinates in metres relative to
  // cell (0, 0) keep the sums well conditioned.
  double zsum = 0.0;
  int64_t zn = 0;
  for (float z : g.z_m) {
    if (!std::isnan(z)) {
      zsum += z;
      ++zn;
    }
  }
  if (zn == 0) return;
  const double zref = zsum / static_cast<double>(zn);
  const double res = g.resolution_m;
  auto valid = [&](int i, int j) { return !std::isnan(g.at(i, j)); };
  auto zc = [&](int i, int j) { return static_cast<double>(g.at(i, j)) - zref; };
  SummedArea S1(rows, cols), Sx(rows, cols), Sy(rows, cols), Sz(rows, cols), Sxx(rows, cols),
      Sxy(rows, cols), Syy(rows, cols), Sxz(rows, cols), Syz(rows, cols);
  S1.Build([&](int i, int j) { return valid(i, j) ? 1.0 : 0.0; });
  Sx.Build([&](int i, int j) { return valid(i, j) ? j * res : 0.0; });
  Sy.Build([&](int i, int j) { return valid(i, j) ? i * res : 0.0; });
  Sz.Build([&](int i, int j) { return valid(i, j) ? zc(i, j) : 0.0; });
  Sxx.Build([&](int i, int j) { return valid(i, j) ? j * res * j * res : 0.0; });
  Sxy.Build([&](int i, int j) { return valid(i, j) ? j * res * i * res : 0.0; });
  Syy.Build([&](int i, int j) { return valid(i, j) ? i * res * i * res : 0.0; });
  Sxz.Build([&](int i, int j) { return valid(i, j) ? j * res * zc(i, j) : 0.0; });
  Syz.Build([&](int i, int j) { return valid(i, j) ? i * res * zc(i, j) : 0.0; });
  const int h = HalfWindowCells(g, vehicle.footprint_diameter_m);
  const double window_cells = (2.0 * h + 1.0) * (2.0 * h + 1.0);
  const double max_slope = vehicle.max_slope_rad - slope_margin_rad;
  const double max_relief = vehicle.max_roughness_m - roughness_margin_m;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      if (!valid(i, j)) continue;
      const size_t k = g.index(i, j);
      const int i0 = i - h, i1 = i + h, j0 = j - h, j1 = j + h;
      PlaneSums ps;
      ps.n = S1.Sum(i0, j0, i1, j1);
      if (ps.n < kMinWindowCoverage * window_cells) {
        (*hazard)[k] = 1.0f;
        continue;
      }
      // Centre the sums on the cell: x' = x - xc, y' = y - yc.
      const double xc = j * res, yc = i * res;
      const double sx = Sx.Sum(i0, j0, i1, j1), sy = Sy.Sum(i0, j0, i1, j1);
      const double sz = Sz.Sum(i0, j0, i1, j1);
      ps.sx = sx - ps.n * xc;
      ps.sy = sy - ps.n * yc;
      ps.sz = sz;
      ps.sxx = Sxx.Sum(i0, j0, i1, j1) - 2.0 * xc * sx + ps.n * xc * xc;
      ps.syy = Syy.Sum(i0, j0, i1, j1) - 2.0 * yc * sy + ps.n * yc * yc;
      ps.sxy = Sxy.Sum(i0, j0, i1, j1) - xc * sy - yc * sx + ps.n * xc * yc;
      ps.sxz = Sxz.Sum(i0, j0, i1, j1) - xc * sz;
      ps.syz = Syz.Sum(i0, j0, i1, j1) - yc * sz;
      double a = 0, b = 0, c = 0;
      if (!ps.Solve(&a, &b, &c)) {
        (*hazard)[k] = 1.0f;
        continue;
      }
      const double slope = std::atan(std::hypot(b, c));
      const double relief = std::abs(zc(i, j) - a);
      (*slope_deg)[k] = static_cast<float>(slope * kRadToDeg);
      (*roughness_m)[k] = static_cast<float>(relief);
      (*hazard)[k] = (slope > max_slope || relief > max_relief) ? 1.0f : 0.0f;
    }
  }
}

HdaResult CalcHazardMapFromGrid(const ElevationGrid& grid, const HdaConfig& config,
                                const Eigen::Vector2d& target_en_m) {
  config.Validate();
  HdaResult r;
  r.target_en_m = target_en_m;
  r.elevation = grid;
  const int rows = grid.rows, cols = grid.cols;
  const size_t n = static_cast<size_t>(rows) * cols;
  CalcCellHazards(grid, config.vehicle, config.roughness_margin_m, config.slope_margin_rad,
                  &r.hazard, &r.slope_deg, &r.roughness_m);
  int64_t data = 0, hazards = 0;
  std::vector<uint8_t> feature(n, 0);
  for (size_t k = 0; k < n; ++k) {
    if (std::isnan(r.hazard[k])) {
      feature[k] = 1;
    } else {
      ++data;
      if (r.hazard[k] > 0.5f) {
        ++hazards;
        feature[k] = 1;
      }
    }
  }
  r.data_fraction = n > 0 ? static_cast<double>(data) / static_cast<double>(n) : 0.0;
  r.hazard_fraction = data > 0 ? static_cast<double>(hazards) / static_cast<double>(data) : 1.0;
  r.cost.assign(n, kNaNf);
  if (data == 0) {
    r.reason = "no cell of the map has data";
    return r;
  }
  const double res = grid.resolution_m;
  const std::vector<float> clearance_cells = CalcClearanceCells(feature, rows, cols);
  const double radius_m = 0.5 * config.vehicle.footprint_diameter_m;
  const double need_m = radius_m + config.site_margin_m;
  // Window statistics for the cost: coverage and mean relief.
  const int h = HalfWindowCells(grid, config.vehicle.footprint_diameter_m);
  const double window_cells = (2.0 * h + 1.0) * (2.0 * h + 1.0);
  SummedArea S1(rows, cols), Sr(rows, cols);
  S1.Build([&](int i, int j) { return std::isnan(grid.at(i, j)) ? 0.0 : 1.0; });
  Sr.Build([&](int i, int j) {
    const float v = r.roughness_m[grid.index(i, j)];
    return std::isnan(v) ? 0.0 : static_cast<double>(v);
  });
  const double half_diag = 0.5 * std::hypot(cols * res, rows * res);
  const double dist_scale = std::isfinite(config.max_divert_m) ? config.max_divert_m : half_diag;
  const HdaVehicleConfig& v = config.vehicle;
  bool any_clear = false, any_reachable = false;
  using Entry = std::pair<float, size_t>;
  std::vector<Entry> candidates;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const size_t k = grid.index(i, j);
      const double clear_m = clearance_cells[k] * res;
      if (feature[k] || !(clear_m > need_m)) continue;
      any_clear = true;
      const double dist =
          std::hypot(grid.e_of(j) - target_en_m.x(), grid.n_of(i) - target_en_m.y());
      if (dist > config.max_divert_m) continue;
      any_reachable = true;
      const int i0 = i - h, i1 = i + h, j0 = j - h, j1 = j + h;
      const double cnt = S1.Sum(i0, j0, i1, j1);
      const double mean_relief = cnt > 0 ? Sr.Sum(i0, j0, i1, j1) / cnt : 0.0;
      const double coverage = cnt / window_cells;
      const double cost =
          config.w_slope * r.slope_deg[k] * kDegToRad / v.max_slope_rad +
          config.w_roughness * mean_relief / v.max_roughness_m +
          config.w_clearance *
              (std::clamp(1.0 - (clear_m - need_m) / radius_m, 0.0, 1.0) + (1.0 - coverage)) +
          config.w_distance * dist / dist_scale;
      r.cost[k] = static_cast<float>(cost);
      candidates.emplace_back(static_cast<float>(cost), k);
    }
  }
  if (candidates.empty()) {
    r.reason = !any_clear ? "no safe site: every footprint touches a hazard or a cell without data"
                          : fmt::format("no safe site within the divert range ({:.1f} m)",
                                        config.max_divert_m);
    (void)any_reachable;
    return r;
  }
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap(std::greater<Entry>(),
                                                                           std::move(candidates));
  std::vector<uint8_t> rejected(n, 0);
  const int reject_h = std::max(1, static_cast<int>(std::lround(0.25 * radius_m / res)));
  while (!heap.empty() && r.sites_checked < config.max_site_checks) {
    const size_t k = heap.top().second;
    heap.pop();
    if (rejected[k]) continue;
    const int i = static_cast<int>(k / cols), j = static_cast<int>(k % cols);
    ++r.sites_checked;
    const SiteCheck s = CalcSiteCheck(grid, grid.e_of(j), grid.n_of(i), v.footprint_diameter_m);
    // The exact check keeps the margins of the per-cell rule.
    const bool safe = s.complete && s.slope_rad <= v.max_slope_rad - config.slope_margin_rad &&
                      s.roughness_m <= v.max_roughness_m - config.roughness_margin_m;
    if (safe) {
      r.status = HdaStatus::kOk;
      r.site_en_m = Eigen::Vector2d(grid.e_of(j), grid.n_of(i));
      r.site = s;
      return r;
    }
    for (int di = -reject_h; di <= reject_h; ++di) {
      for (int dj = -reject_h; dj <= reject_h; ++dj) {
        const int ii = i + di, jj = j + dj;
        if (ii >= 0 && jj >= 0 && ii < rows && jj < cols) rejected[grid.index(ii, jj)] = 1;
      }
    }
  }
  r.reason = fmt::format(
      "no safe site: the {} cheapest candidate footprints exceed the slope or roughness limit",
      r.sites_checked);
  return r;
}

HdaResult CalcHazardMapFromPoints(const std::vector<Eigen::Vector3f>& points_L,
                                  const HdaConfig& config, const Eigen::Vector2d& target_en_m) {
  config.Validate();
  if (points_L.empty()) throw DataError("hda", "no point in the region of interest");
  const std::vector<Eigen::Vector3f> pts = FilterPoints(points_L, config);
  if (pts.empty()) throw DataError("hda", "no point left after the point filters");
  const double res = config.grid_resolution_m;
  const double half = 0.5 * config.max_region_size_m;
  double emin = target_en_m.x() + half, emax = target_en_m.x() - half;
  double nmin = target_en_m.y() + half, nmax = target_en_m.y() - half;
  for (const Eigen::Vector3f& p : pts) {
    emin = std::min(emin, double(p.x()));
    emax = std::max(emax, double(p.x()));
    nmin = std::min(nmin, double(p.y()));
    nmax = std::max(nmax, double(p.y()));
  }
  emin = std::max(emin, target_en_m.x() - half);
  emax = std::min(emax, target_en_m.x() + half);
  nmin = std::max(nmin, target_en_m.y() - half);
  nmax = std::min(nmax, target_en_m.y() + half);
  ElevationGrid g;
  g.resolution_m = res;
  const long j_lo = std::lround(emin / res), j_hi = std::lround(emax / res);
  const long i_lo = std::lround(nmin / res), i_hi = std::lround(nmax / res);
  g.cols = static_cast<int>(std::max(1L, j_hi - j_lo + 1));
  g.rows = static_cast<int>(std::max(1L, i_hi - i_lo + 1));
  g.e0_m = j_lo * res;
  g.n0_m = i_lo * res;
  const size_t n = static_cast<size_t>(g.rows) * g.cols;
  std::vector<double> sum(n, 0.0);
  std::vector<int> count(n, 0);
  for (const Eigen::Vector3f& p : pts) {
    int i = 0, j = 0;
    if (!g.CellOf(p.x(), p.y(), &i, &j)) continue;
    sum[g.index(i, j)] += p.z();
    ++count[g.index(i, j)];
  }
  g.z_m.assign(n, kNaNf);
  for (size_t k = 0; k < n; ++k) {
    if (count[k] > 0) g.z_m[k] = static_cast<float>(sum[k] / count[k]);
  }
  FillNarrowGaps(&g, static_cast<int>(std::floor(0.5 * config.max_fill_gap_m / res + 1e-9)));
  HdaResult r = CalcHazardMapFromGrid(g, config, target_en_m);
  r.points_in = static_cast<int64_t>(points_L.size());
  r.points_filtered = static_cast<int64_t>(pts.size());
  return r;
}

HdaResult CalcHazardMap(const std::vector<HdaFrame>& frames, const LandingFrame& L,
                        const HdaConfig& config, const Eigen::Vector2d& target_en_m) {
  config.Validate();
  const double half = 0.5 * config.max_region_size_m;
  std::vector<Eigen::Vector3f> pts;
  int used = 0;
  for (const HdaFrame& f : frames) {
    bool any = false;
    for (const Eigen::Vector3d& p_M : f.points_M) {
      const Eigen::Vector3d p = L.ToL(p_M);
      if (std::abs(p.x() - target_en_m.x()) > half || std::abs(p.y() - target_en_m.y()) > half)
        continue;
      pts.emplace_back(p.cast<float>());
      any = true;
    }
    used += any ? 1 : 0;
  }
  if (pts.empty()) {
    throw DataError("hda", fmt::format("no return of the {} frames lies within {:.0f} m of the "
                                       "target (E {:.1f}, N {:.1f} m in the landing frame)",
                                       frames.size(), half, target_en_m.x(), target_en_m.y()));
  }
  HdaResult r = CalcHazardMapFromPoints(pts, config, target_en_m);
  r.frames_used = used;
  return r;
}

HdaTruthScore ScoreAgainstTruth(const HdaResult& result, const ElevationGrid& truth,
                                const HdaConfig& config) {
  TRNSIM_DEMAND(truth.rows == result.elevation.rows && truth.cols == result.elevation.cols);
  HdaTruthScore s;
  std::vector<float> hazard, slope, relief;
  CalcCellHazards(truth, config.vehicle, 0.0, 0.0, &hazard, &slope, &relief);
  for (size_t k = 0; k < hazard.size(); ++k) {
    if (std::isnan(hazard[k])) continue;
    const float d = result.hazard[k];
    const bool true_hazard = hazard[k] > 0.5f;
    if (std::isnan(d)) {
      ++s.no_data;
    } else if (true_hazard) {
      ++(d > 0.5f ? s.true_positive : s.false_negative);
    } else {
      ++(d > 0.5f ? s.false_positive : s.true_negative);
    }
  }
  const int64_t pos = s.true_positive + s.false_negative;
  const int64_t neg = s.false_positive + s.true_negative;
  s.false_negative_rate = pos > 0 ? static_cast<double>(s.false_negative) / pos : 0.0;
  s.false_positive_rate = neg > 0 ? static_cast<double>(s.false_positive) / neg : 0.0;
  if (result.ok()) {
    s.site_truth = CalcSiteCheck(truth, result.site_en_m.x(), result.site_en_m.y(),
                                 config.vehicle.footprint_diameter_m);
    s.site_truly_safe = s.site_truth.IsSafe(config.vehicle);
  }
  return s;
}

}  // namespace trnsim
