#pragma once
// A gimbal for a narrow-field flash LIDAR: the boresight steps over a grid of
// aim points on the ground around a site, one frame per point, so that the
// mosaic of the frames covers a region a single frame cannot at the ground
// sampling a hazard map needs (ALHAT's hazard detection LIDAR: ~0.1 m from
// ~1 km; Epp et al., "ALHAT", IEEE Aerospace 2008).
//
// Scan pattern (GimbalConfig): rows x cols aim points spaced spacing_m apart
// in the landing frame L (East/North), centred on aim_en_m, visited in a
// serpentine (boustrophedon) order starting at the south-west corner:
//   aim(k) = aim_en_m + ((c - (cols - 1) / 2) spacing, (r - (rows - 1) / 2) spacing),
//   r = k / cols, c = k % cols (reversed on odd rows); the pattern repeats.
// Pointing (CalcAimedX_MS): S z along the line of sight from the sensor to
// the aim point, S x along L's East projected onto the image plane (image
// rows then run roughly southward, as in the nadir pose), S y = z x x.
//
// YAML (a scenario's flash-LIDAR block, `pointing: gimbal`):
//   gimbal: {grid: [rows, cols], spacing_m: 36, aim_en_m: [0, 0]}
//
// Rotation convention: core/frames.h (R_AB maps B-coordinates to A).

#include <Eigen/Core>

#include <vector>

#include "core/config.h"
#include "core/frames.h"
#include "env/moon.h"

namespace trnsim {

struct GimbalConfig {
  int rows = 3;
  int cols = 3;
  double spacing_m = 36.0;
  Eigen::Vector2d aim_en_m = Eigen::Vector2d::Zero();
  int points() const { return rows * cols; }
};

/// Reads grid [rows, cols], spacing_m and aim_en_m (all optional) and Finish()es.
GimbalConfig LoadGimbalConfig(const ConfigNode& node);

/// Aim point k (any k >= 0: the pattern repeats), East/North in L.
Eigen::Vector2d CalcGimbalAim(const GimbalConfig& config, int k);

/// X_MS of a sensor at p_MS_M looking at the point aim_M, image x along the
/// East of L (see the header comment). The line of sight must not be
/// vertical-parallel to East (it never is for a point below the sensor).
Pose CalcAimedX_MS(const Eigen::Vector3d& p_MS_M, const Eigen::Vector3d& aim_M,
                   const LandingFrame& L);

}  // namespace trnsim
