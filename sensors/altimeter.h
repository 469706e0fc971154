#pragma once
// Radar altimeter (REFERENCE.md, Table 4 and equation (1)):
//
//   h_sensor = h_truth (1 + SF) + (p_noise * h_truth + h_noise) + h_bias
//
// SF ~ N(0, scale_factor_sigma) and h_bias ~ N(0, bias_sigma_m) are drawn once
// per instance (per run); p_noise ~ N(0, noise_fraction_sigma) and
// h_noise ~ N(0, noise_floor_sigma_m) are drawn per sample. h_truth is the
// range along the beam, from a RayCaster: the beam points along the local
// vertical (pointing kNadir, "nadir": the geodetic down at the vehicle) or along
// a body-fixed boresight (kBody, "body": R_MB * boresight_B). A sample is
// valid when the truth range lies in [min_range_m, max_range_m] and the speed
// relative to the surface is <= max_speed_mps; otherwise valid = false and the
// measured value is NaN (a dropout is data, not an error). The random draws are
// made for every sample, valid or not, so the stream stays aligned in time.

#include <Eigen/Core>

#include <limits>
#include <string>
#include <string_view>

#include "core/config.h"
#include "core/rng.h"
#include "core/sim_time.h"
#include "core/state.h"
#include "env/terrain.h"
#include "render/ray_caster.h"

namespace trnsim {

/// Where the beam points: the local vertical or a body-fixed boresight.
enum class AltimeterPointing { kNadir, kBody };
std::string AltimeterPointingToString(AltimeterPointing pointing);
/// "nadir" or "body"; throws ConfigError (key "pointing") otherwise.
AltimeterPointing StringToAltimeterPointing(std::string_view name);

struct AltimeterConfig {  // REFERENCE.md Table 4 / eq. (1)
  double rate_hz = 5.0;
  double max_range_m = 20000.0;  ///< valid only for truth range in [min_range_m, max_range_m]
  double min_range_m = 1.0;
  double max_speed_mps = 1750.0;
  double bias_sigma_m = 0.5;
  double scale_factor_sigma = 0.001;
  double noise_fraction_sigma = 0.00025;                   ///< p_noise: 1-sigma fraction of range
  double noise_floor_sigma_m = 0.05;                       ///< h_noise
  AltimeterPointing pointing = AltimeterPointing::kNadir;  ///< kBody: boresight_B via R_MB
  Eigen::Vector3d boresight_B = Eigen::Vector3d(0, 0, -1);
};

/// Reads the keys above from `node` (all optional), validates them (ranges,
/// pointing name, non-zero boresight) and calls Finish(). Throws ConfigError
/// naming the key.
AltimeterConfig LoadAltimeterConfig(const ConfigNode& node);

struct AltimeterSample {
  SimTime t;
  bool valid = false;
  double truth_range_m = std::numeric_limits<double>::quiet_NaN();  ///< slant range along the beam
  double measured_range_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN when invalid
  double truth_height_m =
      std::numeric_limits<double>::quiet_NaN();  ///< height above terrain (REFERENCE)
};

class Altimeter {
 public:
  /// Draws the bias and the scale factor once from `rng`; later per-sample
  /// noise comes from the same stream.
  Altimeter(const AltimeterConfig& config, Rng rng);

  /// One sample at truth.t. `ray_caster` gives the range along the beam,
  /// `terrain` the height above terrain.
  AltimeterSample CalcSample(const KinematicState& truth, const RayCaster& ray_caster,
                             const TerrainSource& terrain);

  double bias_m() const { return bias_m_; }
  double scale_factor() const { return scale_factor_; }
  const AltimeterConfig& config() const { return config_; }

 private:
  AltimeterConfig config_;
  Rng rng_;
  double bias_m_ = 0.0;
  double scale_factor_ = 0.0;
};

}  // namespace trnsim
