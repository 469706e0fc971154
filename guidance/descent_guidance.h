#pragma once
// Powered-descent guidance: Apollo-style acceleration-targeting ("quadratic")
// guidance for the braking and approach phases, constant-deceleration
// vertical descent, and the retrograde de-orbit burn.
//
// Braking and approach (Klumpp, "Apollo lunar descent guidance", Automatica
// 10, 1974; Cherry's E-guidance): the commanded total acceleration of the
// vehicle relative to the landing frame L is a quadratic polynomial of the
// time since the last update, a(tau) = c0 + c1 tau + c2 tau^2, whose
// coefficients put the vehicle on the phase's target position r_T, velocity
// v_T and acceleration a_T after the time-to-go T:
//   c0 = a_T - 6 (v_T + v) / T + 12 (r_T - r) / T^2
//   c1 = (-6 a_T + 30 (v_T - v)/T - 48 (r_T - r - v T)/T^2) / T
//   c2 = (6 a_T - 24 (v_T - v)/T + 36 (r_T - r - v T)/T^2) / T^2
// The plan is recomputed every guidance cycle (closed loop) until T falls
// below freeze_tgo_s, after which the last plan is flown open loop (the gains
// grow as 1/T^2) until the phase-ending event. Time-to-go counts down from the
// phase duration (braking: solved by the targeter; approach: a design value).
// The thrust acceleration is a_cmd - g - a_fictitious (gravity and the
// Coriolis and centrifugal terms of the rotating frame, all in L); its
// magnitude sets the throttle (limited to the engine's range, 10-100 %), its
// direction the thrust axis.
//
// Targets. The approach phase is designed as constant total acceleration a_A
// from the gate to the vertical-descent point V (start_height_m above the
// site, descending at v_V = sqrt(v_td^2 + 2 a_vd h_V)); with T_A its duration,
//   a_A = 2 (v_V T_A - (r_V - r_G)) / T_A^2,   v_G = v_V - a_A T_A,
// so the gate G (gate_height_m above the site's terrain, gate_range_m uprange
// along the approach azimuth) gets the velocity and acceleration that fly
// straight into the approach: the braking phase targets (r_G, v_G, a_A), the
// approach targets (r_V, v_V, a_A).
//
// Vertical descent: constant deceleration a_vd along the reference profile
// v_ref(h) = -sqrt(v_td^2 + 2 a_vd h), h the height above the site; commanded
// vertical acceleration a_vd + k_v (v_ref - v_up), horizontal acceleration a
// critically damped PD law nulling the horizontal offset and velocity.
//
// De-orbit burn: full throttle against the inertial velocity.

#include <Eigen/Core>

#include <string>

#include "core/config.h"
#include "core/nav_estimate.h"
#include "env/gravity.h"
#include "env/moon.h"
#include "guidance/phase.h"

namespace trnsim {

struct ApproachDesign {
  double gate_height_m = 1200.0;  ///< above the site's terrain
  double gate_range_m = 2000.0;   ///< horizontal distance uprange of the site
  double duration_s = 60.0;
  double azimuth_rad = kPi / 2;  ///< direction of flight over the site, from North (90 deg = East)
};

/// How the flight software knows it has landed (`touchdown_detection`).
enum class TouchdownDetection {
  /// The landing legs' contact switches: the engine is cut at contact (the
  /// truth touchdown); below an estimated height of zero the vertical descent
  /// holds the touchdown speed until then, whatever the navigation error.
  kContact,
  /// The estimate: the engine is cut when the estimated height above the site
  /// falls through cutoff_height_m, unless contact came first (a vehicle
  /// without touchdown sensors; a navigation error below the cut-off height
  /// ends in a drop).
  kEstimate,
};
std::string TouchdownDetectionToString(TouchdownDetection d);

struct VerticalDescentDesign {
  double start_height_m = 97.0;
  double deceleration_mps2 = 0.1;
  double touchdown_speed_mps = 0.8;
  TouchdownDetection touchdown_detection = TouchdownDetection::kContact;
  /// With touchdown_detection kEstimate: the estimated height above the site
  /// at which the engine is cut. Below zero, so that navigation and map
  /// errors of less than this much end in contact at the design speed.
  double cutoff_height_m = -1.0;
  double velocity_gain_per_s = 0.5;
  double horizontal_bandwidth_radps = 0.4;
  double horizontal_damping = 1.0;
};

struct DescentGuidanceConfig {
  double rate_hz = 10.0;
  ApproachDesign approach;
  VerticalDescentDesign vertical_descent;
  /// Braking-phase duration from PDI to the gate (the targeter sets it).
  double braking_duration_s = 400.0;
  /// Below this time-to-go the last plan is flown open loop.
  double freeze_tgo_s = 4.0;
};

/// Reads `guidance:` (rate_hz, approach{gate_height_m, gate_range_m,
/// duration_s, azimuth_deg}, vertical_descent{...}, freeze_tgo_s); calls Finish().
DescentGuidanceConfig LoadDescentGuidanceConfig(const ConfigNode& node);

/// Engine limits guidance must respect.
struct ThrustLimits {
  double rated_thrust_n = 0.0;  ///< at throttle 1
  double throttle_min = 0.1;
  double throttle_max = 1.0;
  /// For the reachability of a divert (Retarget): the mass with empty tanks
  /// and the exhaust velocity Isp g0. Zero: not known, a divert is not checked.
  double dry_mass_kg = 0.0;
  double exhaust_velocity_mps = 0.0;
};

/// A target state of a phase, in L.
struct PhaseTarget {
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_L = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_L = Eigen::Vector3d::Zero();
};

struct GuidanceCommand {
  Eigen::Vector3d thrust_dir_M = Eigen::Vector3d::UnitZ();  ///< unit
  double throttle = 0.0;                                    ///< 0 (engine off) or within the limits
  double throttle_demand = 0.0;                             ///< before limiting (diagnostic)
  double tgo_s = 0.0;  ///< time-to-go of the phase (NaN where none)
};

/// The outcome of a request to land elsewhere (DescentGuidance::Retarget).
/// The new site is applied only when it is reachable.
struct RetargetResult {
  bool accepted = false;
  std::string reason;                                   ///< why not, when not accepted
  Eigen::Vector2d site_en_L = Eigen::Vector2d::Zero();  ///< requested site, East/North in L [m]
  double site_height_m = 0.0;                           ///< its terrain height (onboard map)
  double delta_v_required_mps = 0.0;   ///< rest of the approach plus the vertical descent
  double delta_v_available_mps = 0.0;  ///< ve ln(m / m_dry)
  double propellant_required_kg = 0.0;
  double propellant_available_kg = 0.0;
  double peak_throttle_demand = 0.0;  ///< of the new approach plan
  std::string BriefReport() const;
};

/// Coefficients of the quadratic acceleration plan (per axis) reaching the
/// target after T seconds; see the header comment.
struct QuadraticPlan {
  Eigen::Vector3d c0, c1, c2;
  Eigen::Vector3d At(double tau) const { return c0 + tau * (c1 + tau * c2); }
};
QuadraticPlan CalcQuadraticPlan(const Eigen::Vector3d& r, const Eigen::Vector3d& v,
                                const PhaseTarget& target, double T);

class DescentGuidance {
 public:
  /// `gravity` (onboard model) must outlive the guidance. site_height_m is the
  /// terrain height of the site above the ellipsoid (from the map).
  DescentGuidance(const DescentGuidanceConfig& config, const LandingFrame& L, double site_height_m,
                  const GravityModel& gravity, const ThrustLimits& limits);

  /// Marks the start of `phase` at the estimate's time (resets time-to-go).
  void StartPhase(FlightPhase phase, const NavEstimate& nav);
  /// The command for the current phase (zero throttle in coast phases).
  GuidanceCommand CalcCommand(const NavEstimate& nav);

  /// Moves the landing site to site_en_L (East/North in L, metres from the
  /// original site; terrain height site_height_m from the onboard map) during
  /// braking or approach. Checks that the rest of the descent to the new site
  /// fits in the remaining delta-V and propellant, and within the throttle
  /// limits, by integrating the new quadratic plan over the remaining
  /// time-to-go (thrust acceleration |a_plan - g|, the apparent gravity held at
  /// the vehicle) plus the vertical descent's (g + a_vd) T_vd; applies the new
  /// targets only when it does. Not accepted in other phases or once the plan
  /// is frozen (time-to-go below freeze_tgo_s).
  RetargetResult Retarget(const Eigen::Vector2d& site_en_L, double site_height_m,
                          const NavEstimate& nav);

  /// The onboard decision that ends `phase`, as a function of the estimate:
  /// it falls through zero (descending) at the approach gate (braking), at the
  /// vertical-descent start (approach) and at the engine cut-off height above
  /// the site (vertical descent). NaN for other phases.
  double CalcPhaseEndFunction(FlightPhase phase, const NavEstimate& nav) const;

  FlightPhase phase() const { return phase_; }
  const PhaseTarget& braking_target() const { return braking_target_; }
  const PhaseTarget& approach_target() const { return approach_target_; }
  const LandingFrame& landing_frame() const { return L_; }
  double site_height_m() const { return site_height_m_; }
  /// The landing site, East/North in L (zero unless retargeted).
  const Eigen::Vector2d& site_en_L() const { return site_en_L_; }
  const DescentGuidanceConfig& config() const { return config_; }
  /// Height above the site (geodetic altitude minus the site's terrain height).
  double CalcHeightAboveSite(const Eigen::Vector3d& p_MB_M) const;
  /// Gravity plus Coriolis and centrifugal accelerations at (p, v), in M.
  Eigen::Vector3d CalcApparentGravity(const Eigen::Vector3d& p_MB_M,
                                      const Eigen::Vector3d& v_MB_M) const;

 private:
  GuidanceCommand ThrustFor(const Eigen::Vector3d& a_total_L, const NavEstimate& nav,
                            double tgo) const;

  DescentGuidanceConfig config_;
  LandingFrame L_;
  double site_height_m_;
  Eigen::Vector2d site_en_L_ = Eigen::Vector2d::Zero();
  const GravityModel& gravity_;
  ThrustLimits limits_;
  PhaseTarget braking_target_;
  PhaseTarget approach_target_;
  FlightPhase phase_ = FlightPhase::kOrbit;
  double phase_start_s_ = 0.0;
  bool frozen_ = false;
  QuadraticPlan plan_{};
  double plan_t0_s_ = 0.0;
};

}  // namespace trnsim
