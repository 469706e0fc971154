#pragma once
// One simulated flight from the initial orbit to touchdown: 3DOF dynamics in
// the rotating Moon-fixed frame M (truth), the flight software that flies it
// (sim/flight_software.h: navigation estimate, onboard decisions, guidance),
// the phase sequencer and the multi-rate scheduler (the "flight software
// interface" of DESIGN.md).
//
// Dynamics (in M, rotating at w = [0, 0, 2.661699e-6] rad/s about +z):
//   dp/dt = v
//   dv/dt = g(p) + (T / m) u - 2 w x v - w x (w x p)     (gravity, thrust, Coriolis, centrifugal)
//   dm/dt = -T / (Isp g0)
//   d(dV)/dt = T / m                                      (accumulated thrust delta-V)
// with the thrust T and its unit direction u held constant between
// flight-software steps (zero-order hold). Integration: adaptive
// Dormand-Prince RK45 (sim/integrator.h); segments end exactly at the
// scheduler's ticks.
//
// Truth events (roots of the truth state; they end the dynamics or a burn):
//   deorbit (a time), deorbit_cutoff (finite burn: accumulated dV reached),
//   touchdown (height above the truth terrain through 0), impact,
//   propellant_depleted (mass down to the dry mass), periapsis (radial
//   velocity through 0: outcome "no_pdi").
// Onboard decisions (taken on the navigation estimate, with the onboard map's
// site height): pdi (estimated altitude descending through pdi_altitude_m),
// approach (estimated height above the site through the gate height),
// vertical_descent (through the vertical-descent start height) and, with
// touchdown_detection: estimate, the engine cut-off at touchdown detection
// (through cutoff_height_m; by default contact cuts it). With a continuous
// navigation source (perfect navigation) they are located by root finding on
// the estimate; otherwise they are checked at each flight-software step.
// Scheduling: the flight-software step runs at guidance.rate_hz in the powered
// phases (and in the descent coast for a source that is not continuous); tick-sampled models
// (sim/scheduler.h) at their own periods, before the step when both fall on the same tick;
// dense-output models (the IMU) and the trajectory record (output_rate_hz) from the integrator's
// dense output, so they never cut the steps; plus a record at every event. All tick times are
// integer microseconds (SimTime) since the epoch.

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "env/gravity.h"
#include "env/moon.h"
#include "env/terrain.h"
#include "guidance/descent_guidance.h"
#include "guidance/phase.h"
#include "nav/nav_source.h"
#include "render/ray_caster.h"
#include "sim/faults.h"
#include "sim/integrator.h"
#include "sim/scheduler.h"
#include "sim/vehicle.h"

namespace trnsim {
class FlightSoftware;
}  // namespace trnsim

namespace trnsim {

enum class Outcome {
  kLanded,           ///< touchdown within the touchdown limits
  kCrashed,          ///< touchdown (or terrain impact) faster than the limits
  kOutOfPropellant,  ///< tanks empty before touchdown
  kNoPdi,            ///< periapsis passed without reaching the PDI altitude
  kGateMissed,       ///< a phase's end never came (time-to-go long overdue)
  kTargetingFailed,  ///< the targeter could not meet the gates (no flight)
  kTimeout,          ///< max_flight_time_s reached
  kStopped,          ///< stopped on request after a phase (targeting runs)
};
std::string OutcomeToString(Outcome outcome);
Outcome StringToOutcome(std::string_view name);

/// How the de-orbit burn is flown.
enum class BurnModel { kImpulsive, kFinite };
std::string BurnModelToString(BurnModel model);
BurnModel StringToBurnModel(std::string_view name);

/// The initial circular orbit, oriented so that its ground track passes over
/// the site (azimuth = the approach azimuth) at the estimated arrival time.
struct OrbitConfig {
  double altitude_m = 100000.0;  ///< above the equatorial radius
  double initial_phase_rad =
      4.1887902047863905;        ///< orbit angle of the start before the site (240 deg)
  double arrival_time_s = -1.0;  ///< time the orbit plane is aligned for; < 0: estimated
};

/// The parameters the targeter solves.
struct FlightPlan {
  double deorbit_time_s = 1000.0;
  double deorbit_delta_v_mps = 18.0;
  double braking_duration_s = 400.0;
};

struct FlightOptions {
  double pdi_altitude_m = 19300.0;
  /// Scheduled models that run in the descent coast (the altimeter: REFERENCE.md,
  /// "altimeter from 20 km truth altitude") start ticking when the altitude
  /// falls through this value; above it the coast keeps its long steps.
  double coast_models_altitude_m = 20000.0;
  BurnModel burn_model = BurnModel::kImpulsive;
  double output_rate_hz = 1.0;
  double max_flight_time_s = 30000.0;
  /// Stop when the propellant is used up (targeting runs ignore the tanks).
  bool limit_propellant = true;
  /// Stop after this phase has ended (kLanded: fly to the end).
  FlightPhase stop_after = FlightPhase::kLanded;
  /// Also propagate a coasting copy from PDI to periapsis (targeting).
  bool measure_periapsis = false;
  /// Touchdown faster than these is a crash.
  double max_touchdown_vertical_speed_mps = 3.0;
  double max_touchdown_horizontal_speed_mps = 1.5;
  /// A phase whose time-to-go is this long overdue is a missed gate.
  double max_overdue_s = 60.0;
  Rk45Options coast_integrator{};
  Rk45Options powered_integrator{};
};

/// A state at an event or output time.
struct FlightSample {
  double t_s = 0.0;
  FlightPhase phase = FlightPhase::kOrbit;
  SimState y = SimState::Zero();
  double thrust_n = 0.0;
  double throttle = 0.0;
};

struct EventRecord {
  std::string name;
  double t_s = 0.0;
  double altitude_m = 0.0;  ///< geodetic, above the ellipsoid
  double height_m = 0.0;    ///< above the terrain below
  double speed_mps = 0.0;   ///< relative to M
  double mass_kg = 0.0;
  double dv_mps = 0.0;  ///< accumulated thrust delta-V
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_L = Eigen::Vector3d::Zero();
};

struct PhaseStats {
  FlightPhase phase = FlightPhase::kOrbit;
  double start_s = 0.0;
  double end_s = 0.0;
  double delta_v_mps = 0.0;
  double propellant_kg = 0.0;
  double max_throttle_demand = 0.0;
  double min_throttle_demand = std::numeric_limits<double>::infinity();
  double first_throttle_demand = std::numeric_limits<double>::quiet_NaN();
  /// Time of the largest demand since the phase start [s], and the smallest
  /// demand before it (a sag before the peak marks the inefficient braking
  /// branch, sim/targeter.h).
  double max_throttle_demand_after_s = 0.0;
  double min_throttle_demand_before_peak = std::numeric_limits<double>::infinity();
};

struct FlightResult {
  Outcome outcome = Outcome::kTimeout;
  std::string reason;
  std::vector<EventRecord> events;
  std::vector<PhaseStats> phases;
  double periapsis_altitude_m = std::numeric_limits<double>::quiet_NaN();
  double periapsis_time_s = std::numeric_limits<double>::quiet_NaN();
  /// Errors at the approach gate (braking target) and at the vertical-descent
  /// point (approach target): vehicle minus target, in L.
  Eigen::Vector3d gate_position_error_L =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d gate_velocity_error_L =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d vd_position_error_L =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d vd_velocity_error_L =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Throttle the braking guidance demands at PDI (also when the flight
  /// stops after the descent coast).
  double pdi_throttle_demand = std::numeric_limits<double>::quiet_NaN();
  /// Diverts requested of guidance (accepted or not).
  std::vector<RetargetResult> diverts;
  /// Time the engine was cut at touchdown detection (NaN: not before touchdown).
  double engine_cutoff_time_s = std::numeric_limits<double>::quiet_NaN();
  /// Measurements delivered to the flight software.
  long measurements_delivered = 0;
  /// State right after the de-orbit burn (cut-off for a finite burn).
  FlightSample post_deorbit;
  FlightSample final_state;
  long steps = 0;
  long evaluations = 0;

  const EventRecord* FindEvent(std::string_view name) const;
  const PhaseStats* FindPhase(FlightPhase phase) const;
};

/// The world and vehicle a flight runs in. All references must outlive the
/// simulator.
struct FlightWorld {
  const GravityModel* gravity = nullptr;           ///< truth gravity
  const GravityModel* guidance_gravity = nullptr;  ///< onboard model (often the same)
  const TerrainSource* terrain = nullptr;          ///< truth terrain (touchdown, height)
  /// The flight software's map (site and divert heights); null: the truth
  /// terrain (tests and the targeter, which plans on the same map).
  const TerrainSource* onboard_map = nullptr;
  const RayCaster* ray_caster = nullptr;   ///< for scheduled models (may be null without models)
  const RayCaster* frame_scene = nullptr;  ///< ModelContext::frame_scene
  const LandingFrame* landing_frame = nullptr;
  double site_height_m = 0.0;  ///< terrain height of the site, from the onboard map
  const VehicleConfig* vehicle = nullptr;
};

/// A scripted request to land elsewhere (the stand-in for a hazard-avoidance
/// divert): when the estimated height above the site first falls through
/// at_height_m in the braking or approach phase, the flight software asks
/// guidance to retarget to site_en_L (East/North in L).
struct DivertRequest {
  double at_height_m = 500.0;
  Eigen::Vector2d site_en_L = Eigen::Vector2d::Zero();
};

/// The right-hand side of the 3DOF equations above for thrust thrust_n [N]
/// along the unit vector u_M and mass flow mass_flow_kgps [kg/s].
SimState CalcStateDerivative(const GravityModel& gravity, const SimState& y, double thrust_n,
                             const Eigen::Vector3d& u_M, double mass_flow_kgps);

/// Initial state (p, v in M, mass, dV = 0) of the orbit for the world's site.
SimState CalcInitialState(const OrbitConfig& orbit, const LandingFrame& L, double azimuth_rad,
                          double mass_kg, double gm);

class FlightSimulator {
 public:
  FlightSimulator(const FlightWorld& world, const OrbitConfig& orbit,
                  const DescentGuidanceConfig& guidance, const FlightOptions& options);

  /// Models to tick (not owned; may be empty).
  void set_models(std::vector<ScheduledModel*> models) { models_ = std::move(models); }
  /// Called at every output time and every event (in time order).
  void set_recorder(std::function<void(const FlightSample&)> recorder) {
    recorder_ = std::move(recorder);
  }
  /// The navigation source the flight software flies on (not owned; must
  /// outlive Fly()). Null (the default): perfect navigation, a copy of truth.
  void set_nav_source(NavSource* nav) { nav_ = nav; }
  /// Called with every estimate the flight software computes (t ascending),
  /// with the truth state at the same time for the recorder's error columns.
  void set_estimate_recorder(
      std::function<void(const NavEstimate&, const SimState& truth, FlightPhase)> recorder) {
    estimate_recorder_ = std::move(recorder);
  }
  /// Called at the start of every phase with the truth state, before the
  /// flight software starts the phase (the recorder's hook; the runner hands
  /// the navigation filter its initial knowledge there).
  void set_phase_listener(
      std::function<void(FlightPhase, double t_s, const SimState& truth)> listener) {
    phase_listener_ = std::move(listener);
  }
  /// Sensor faults applied to the published measurements (sim/faults.h).
  void set_faults(const FaultConfig& faults) { faults_ = faults; }
  /// Flies perfect navigation with a constant knowledge error (estimate minus
  /// truth, in M): sim/perfect_nav.h. Ignored when a nav source is set.
  void set_nav_error(const Eigen::Vector3d& dp_M, const Eigen::Vector3d& dv_M) {
    nav_error_ = std::make_pair(dp_M, dv_M);
  }
  /// A scripted divert (none by default).
  void set_divert(const DivertRequest& divert) { divert_ = divert; }
  /// Called with the flight software of each Fly() once it is built, before
  /// the flight starts (to subscribe flight-software consumers to its bus,
  /// e.g. hazard detection, sim/hda_model.h).
  void set_flight_software_hook(std::function<void(FlightSoftware&)> hook) {
    fsw_hook_ = std::move(hook);
  }
  /// Called about every `period_s` of wall time with the sim time (progress line).
  void set_progress(std::function<void(double t_s, FlightPhase phase)> progress) {
    progress_ = std::move(progress);
  }

  /// Flies `plan`. Never throws for a flight that goes wrong: the outcome says so.
  FlightResult Fly(const FlightPlan& plan);

  const DescentGuidanceConfig& guidance_config() const { return guidance_config_; }
  const FlightOptions& options() const { return options_; }
  /// Changes where the flight stops (the targeter's cheaper coast-only runs).
  void set_stop_after(FlightPhase phase) { options_.stop_after = phase; }
  const SimState& initial_state() const { return y0_; }

 private:
  FlightWorld world_;
  OrbitConfig orbit_;
  DescentGuidanceConfig guidance_config_;
  FlightOptions options_;
  SimState y0_;
  std::vector<ScheduledModel*> models_;
  NavSource* nav_ = nullptr;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> nav_error_;
  std::optional<DivertRequest> divert_;
  std::function<void(const NavEstimate&, const SimState&, FlightPhase)> estimate_recorder_;
  std::function<void(const FlightSample&)> recorder_;
  std::function<void(double, FlightPhase)> progress_;
  std::function<void(FlightPhase, double, const SimState&)> phase_listener_;
  FaultConfig faults_;
  std::function<void(FlightSoftware&)> fsw_hook_;
};

}  // namespace trnsim
