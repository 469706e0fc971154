#pragma once
// Hazard detection and avoidance (HDA) from flash-LIDAR point clouds.
//
// Pipeline (CalcHazardMap):
//  1. Points. Each frame's returns (Moon-fixed M) are taken into the landing
//     frame L (origin on the ellipsoid at the site, x East, y North, z Up) and
//     cropped to the region of interest; the frames are mosaicked (one cloud).
//     In flight the points of a frame are placed with the navigation estimate
//     of the sensor pose (motion compensation), so the estimate's error shows
//     in the map.
//  2. Filtering (hda/point_filter.cpp): a PCL voxel grid (leaf voxel_leaf_m,
//     centroid per voxel) thins the overlapping frames, then statistical
//     outlier removal (PCL's rule; the neighbour search by a bucket grid, or
//     PCL's own filter with outlier_method pcl) drops points whose mean
//     distance to their outlier_neighbours nearest neighbours exceeds the
//     mean of that statistic by more than outlier_stddev standard deviations.
//  3. Gridding at grid_resolution_m (cell (i, j) centred at e = e0 + j res,
//     n = n0 + i res; row 0 south): mean height of the points in the cell. A
//     cell without points is no data (NaN). Gaps up to max_fill_gap_m wide
//     (the shadows of small rocks at oblique incidence, sampling gaps) are
//     filled from their rims, floor(max_fill_gap_m / 2 / res) passes of "a
//     no-data cell with 3 or more of its 8 neighbours with data takes their
//     mean": a gap narrower than 2 max_roughness cannot hide a rock of
//     hazard height (rocks are about twice as wide as high) nor a pit of
//     hazard depth (craters are ten times as wide as deep). Wider holes keep
//     their inside as no data, and no-data cells are never safe.
//  4. Per cell: a least-squares plane z = a + b e + c n over the valid cells of
//     the footprint-sized square window (side footprint_diameter_m) centred on
//     the cell (summed-area tables: O(1) per cell). slope = atan(|(b, c)|),
//     relief = |z - plane| (roughness.tif). A cell is a hazard when its slope
//     exceeds max_slope - slope_margin or its relief max_roughness -
//     roughness_margin (the margins cover range noise), or when fewer than
//     half the window's cells have data.
//  5. Sites. A cell can be a site when every cell within the footprint radius
//     plus site_margin_m has data and is no hazard (an exact Euclidean
//     distance transform of the hazard and no-data cells; the map's border
//     counts as unknown) and it lies within max_divert_m of the target. Its
//     cost (cost.tif, NaN where it cannot be a site) is
//       w_slope slope / max_slope + w_roughness mean relief / max_roughness
//       + w_clearance (clamp(1 - (clearance - R - site_margin) / R, 0, 1)
//                      + 1 - window coverage)
//       + w_distance distance to target / scale
//     (scale: max_divert_m when finite, else the map's half diagonal). The
//     cheapest site is checked exactly: a plane fit over the footprint disk
//     (slope) and the largest deviation of a disk cell from it (roughness)
//     must both be within the limits; a site that fails is removed with its
//     neighbours and the next cheapest is tried. No site passing: `failed`.
//  6. Truth (ScoreAgainstTruth): the same per-cell rule without margins on a
//     truth elevation grid of the same geometry gives the true hazards; the
//     per-cell confusion matrix gives the false-negative rate (true hazards
//     declared safe / true hazards) and the false-positive rate (safe cells
//     declared hazards / safe cells), over cells with data in both; the
//     selected site is truly safe when the exact footprint check passes on
//     the truth grid.
//
// Frames: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "core/frames.h"
#include "env/moon.h"
#include "env/terrain.h"

namespace trnsim {

/// The lander's tolerances (vehicle YAML block `hda:`; REFERENCE.md ALHAT:
/// 0.30 m rocks, 10 deg slopes).
struct HdaVehicleConfig {
  double footprint_diameter_m = 12.0;       ///< footprint_diameter_m
  double max_slope_rad = 10.0 * kDegToRad;  ///< max_slope_deg
  double max_roughness_m = 0.30;            ///< max_roughness_m
};

/// Reads the optional `hda` mapping of a vehicle YAML root (footprint_diameter_m,
/// max_slope_deg, max_roughness_m); defaults when absent. ConfigError on bad
/// values. Marks `hda` as read on `vehicle_root`.
HdaVehicleConfig LoadHdaVehicleConfig(const ConfigNode& vehicle_root);

/// How statistical outliers are searched: kGrid (a bucket grid in
/// East/North, hda/point_filter.cpp; the default, fast) or kPcl
/// (pcl::StatisticalOutlierRemoval with a k-d tree); both apply PCL's rule.
enum class OutlierMethod { kGrid, kPcl };
std::string OutlierMethodToString(OutlierMethod m);
/// "grid" or "pcl"; throws ConfigError otherwise.
OutlierMethod StringToOutlierMethod(std::string_view name);

struct HdaConfig {
  HdaVehicleConfig vehicle;
  double grid_resolution_m = 0.1;    ///< [0.02, 1]
  double max_region_size_m = 200.0;  ///< the map is at most this square around the target
  double voxel_leaf_m = 0.05;        ///< 0: no voxel filter
  /// Gaps (shadows) up to this wide are filled; 0: none (see step 3).
  double max_fill_gap_m = 0.6;
  int outlier_neighbours = 8;  ///< 0: no outlier removal
  double outlier_stddev = 3.0;
  OutlierMethod outlier_method = OutlierMethod::kGrid;
  double roughness_margin_m = 0.05;
  double slope_margin_rad = 1.0 * kDegToRad;
  double site_margin_m = 0.5;
  double max_divert_m = std::numeric_limits<double>::infinity();
  double w_slope = 1.0;
  double w_roughness = 1.0;
  double w_clearance = 1.0;
  double w_distance = 1.0;
  int max_site_checks = 200;

  /// Throws ConfigError (file "hda config") naming the bad key.
  void Validate() const;
};

/// Reads HdaConfig keys (all optional; slope_margin_deg in degrees) and the
/// vehicle block from `vehicle`; Finish()es `node`.
HdaConfig LoadHdaConfig(const ConfigNode& node, const HdaVehicleConfig& vehicle);

/// One frame's returns in M.
struct HdaFrame {
  std::vector<Eigen::Vector3d> points_M;
  Pose X_MS = Pose::Identity();  ///< sensor pose at the frame start (for the log)
};

/// A regular East/North grid in L with heights (NaN = no data).
struct ElevationGrid {
  int rows = 0;
  int cols = 0;
  double resolution_m = 0.1;
  double e0_m = 0.0;  ///< East of cell (0, 0)'s centre
  double n0_m = 0.0;  ///< North of cell (0, 0)'s centre (row 0 south)
  std::vector<float> z_m;

  double e_of(int j) const { return e0_m + j * resolution_m; }
  double n_of(int i) const { return n0_m + i * resolution_m; }
  size_t index(int i, int j) const { return static_cast<size_t>(i) * cols + j; }
  float at(int i, int j) const { return z_m[index(i, j)]; }
  /// Cell containing (e, n); false outside.
  bool CellOf(double e_m, double n_m, int* i, int* j) const;
};

/// Samples a terrain source at the cell centres of `geometry` (its z_m is
/// replaced): z in L of the terrain point below (e, n), NaN where the source
/// has no data.
ElevationGrid SampleElevationGrid(const TerrainSource& terrain, const LandingFrame& L,
                                  const ElevationGrid& geometry);

enum class HdaStatus { kOk, kFailed };
std::string HdaStatusToString(HdaStatus s);
/// "ok" or "failed"; throws ConfigError otherwise.
HdaStatus StringToHdaStatus(std::string_view name);

/// Slope and roughness of the footprint disk at (e, n): exact check.
struct SiteCheck {
  bool complete = false;  ///< every disk cell has data
  double slope_rad = std::numeric_limits<double>::quiet_NaN();
  double roughness_m = std::numeric_limits<double>::quiet_NaN();
  double height_m = std::numeric_limits<double>::quiet_NaN();  ///< plane height at the centre
  bool IsSafe(const HdaVehicleConfig& v) const {
    return complete && slope_rad <= v.max_slope_rad && roughness_m <= v.max_roughness_m;
  }
};
SiteCheck CalcSiteCheck(const ElevationGrid& grid, double e_m, double n_m, double diameter_m);

/// The result of CalcHazardMap, success or not (Ceres-style summary).
struct HdaResult {
  HdaStatus status = HdaStatus::kFailed;
  std::string reason;  ///< why `failed` (empty when ok)
  Eigen::Vector2d site_en_m = Eigen::Vector2d::Zero();
  SiteCheck site;
  double hazard_fraction = 0.0;  ///< hazard cells / cells with data
  double data_fraction = 0.0;    ///< cells with data / cells
  int frames_used = 0;
  int64_t points_in = 0;        ///< returns in the region of interest
  int64_t points_filtered = 0;  ///< after the voxel and outlier filters
  int sites_checked = 0;
  Eigen::Vector2d target_en_m = Eigen::Vector2d::Zero();

  ElevationGrid elevation;
  std::vector<float> slope_deg;    ///< per cell, NaN where no plane
  std::vector<float> roughness_m;  ///< per cell relief |z - plane|
  std::vector<float> hazard;       ///< 1 hazard, 0 safe, NaN no data
  std::vector<float> cost;         ///< NaN where the cell cannot be a site

  bool ok() const { return status == HdaStatus::kOk; }
  std::string BriefReport() const;
};

/// Builds the hazard map of `frames` in L and selects a site near
/// target_en_m. Throws DataError("hda", ...) when no frame has a point in
/// the region; otherwise returns a result (failed when no site is safe).
HdaResult CalcHazardMap(const std::vector<HdaFrame>& frames, const LandingFrame& L,
                        const HdaConfig& config,
                        const Eigen::Vector2d& target_en_m = Eigen::Vector2d::Zero());

/// The map steps after the points are in L (gridding onward), for tests and
/// for callers with their own points.
HdaResult CalcHazardMapFromPoints(const std::vector<Eigen::Vector3f>& points_L,
                                  const HdaConfig& config, const Eigen::Vector2d& target_en_m);

/// The per-cell maps and the site choice from a ready grid.
HdaResult CalcHazardMapFromGrid(const ElevationGrid& grid, const HdaConfig& config,
                                const Eigen::Vector2d& target_en_m);

/// Per-cell hazards of a grid (1, 0, NaN) with the given margins, with the
/// slope [deg] and relief [m] maps.
void CalcCellHazards(const ElevationGrid& grid, const HdaVehicleConfig& vehicle,
                     double roughness_margin_m, double slope_margin_rad, std::vector<float>* hazard,
                     std::vector<float>* slope_deg, std::vector<float>* roughness_m);

/// The filters of step 2 (PCL): voxel grid then statistical outlier removal.
std::vector<Eigen::Vector3f> FilterPoints(const std::vector<Eigen::Vector3f>& points_L,
                                          const HdaConfig& config);

struct HdaTruthScore {
  int64_t true_positive = 0;   ///< true hazard, declared hazard
  int64_t false_negative = 0;  ///< true hazard, declared safe
  int64_t false_positive = 0;  ///< truly safe, declared hazard
  int64_t true_negative = 0;   ///< truly safe, declared safe
  int64_t no_data = 0;         ///< cells without data in the map (never declared safe)
  double false_negative_rate = 0.0;
  double false_positive_rate = 0.0;
  bool site_truly_safe = false;  ///< false when failed
  SiteCheck site_truth;
};

/// Scores `result` against a truth grid of the same geometry.
HdaTruthScore ScoreAgainstTruth(const HdaResult& result, const ElevationGrid& truth,
                                const HdaConfig& config);

}  // namespace trnsim
