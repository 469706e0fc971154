#pragma once
// Typed sensor measurements: what a sensor model publishes to the flight
// software each tick (DESIGN.md, "Flight software and truth"). A measurement
// carries the time, the measured value, its noise (a sigma per component or a
// covariance), a validity flag and the geometry the flight software needs to
// use it (beam directions in the sensor frame S and in M, the mounting X_BS,
// the sensor attitude R_MS). It carries nothing of the truth: no true range,
// no true position. The truth behind each sample is written by the sensor's
// run model to its own log (sensors/<name>.csv) for the scorers.
//
// Attitude in these records: the simulator is 3DOF and the attitude is the
// commanded thrust axis (sim/flight.h), which the flight software itself sets,
// so R_MB and the beam directions in M are known onboard.
//
// Layouts (frames in the names, SI units):
//   ImuMeasurement            specific force f_B and angular rate w_IB_B over dt
//   AltimeterMeasurement      one slant range along dir_M
//   VelocimeterMeasurement    velocity relative to the surface, local ENU at the vehicle
//   LaserAltimeterMeasurement slant ranges along several beams
//   DopplerLidarMeasurement   ranges and line-of-sight velocities of the beams,
//                             plus the least-squares velocity in S
//   FrameMeasurement          an image or point cloud written to the run
//                             folder (camera, flash LIDAR): its path and pose
//   TrnFixMeasurement         a terrain-relative position fix of a camera: the
//                             camera position in M with its covariance
#include <Eigen/Core>

#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "core/sim_time.h"

namespace trnsim {

/// Fields every measurement has.
struct MeasurementHeader {
  std::string sensor;  ///< the model's name in the scenario (e.g. "altimeter")
  SimTime t;           ///< time of validity
  bool valid = false;  ///< a dropout is valid = false, never an exception
};

struct ImuMeasurement : MeasurementHeader {
  double dt_s = 0.0;                                           ///< sample interval
  Eigen::Vector3d f_B_mps2 = Eigen::Vector3d::Zero();          ///< specific force in B
  Eigen::Vector3d w_IB_B_radps = Eigen::Vector3d::Zero();      ///< rate of B w.r.t. I, in B
  Eigen::Vector3d dv_B_mps = Eigen::Vector3d::Zero();          ///< velocity increment over dt
  Eigen::Vector3d dtheta_B_rad = Eigen::Vector3d::Zero();      ///< angle increment over dt
  Eigen::Vector3d accel_sigma_mps2 = Eigen::Vector3d::Zero();  ///< white-noise 1-sigma
  Eigen::Vector3d gyro_sigma_radps = Eigen::Vector3d::Zero();  ///< white-noise 1-sigma
  /// Attitude at the sample time: the commanded thrust axis, known onboard
  /// (the 3DOF attitude above), for rotating f_B into M.
  Eigen::Matrix3d R_MB = Eigen::Matrix3d::Identity();
};

struct AltimeterMeasurement : MeasurementHeader {
  double range_m = std::numeric_limits<double>::quiet_NaN();
  double sigma_m = std::numeric_limits<double>::quiet_NaN();  ///< noise 1-sigma at this range
  Eigen::Vector3d dir_B = Eigen::Vector3d::UnitZ();           ///< unit beam direction in B
  Eigen::Vector3d dir_M = Eigen::Vector3d::UnitZ();           ///< unit beam direction in M
};

struct VelocimeterMeasurement : MeasurementHeader {
  /// Velocity relative to M in the local-level East-North-Up frame at the vehicle.
  Eigen::Vector3d v_enu_mps = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d sigma_mps = Eigen::Vector3d::Zero();  ///< noise 1-sigma per component
};

/// One beam of a multi-beam range (and optionally Doppler) sensor.
struct BeamMeasurement {
  bool valid = false;
  Eigen::Vector3d dir_S = Eigen::Vector3d::UnitZ();  ///< unit direction in S
  Eigen::Vector3d dir_M = Eigen::Vector3d::UnitZ();  ///< unit direction in M
  double range_m = std::numeric_limits<double>::quiet_NaN();
  double range_sigma_m = std::numeric_limits<double>::quiet_NaN();
  double los_velocity_mps = std::numeric_limits<double>::quiet_NaN();  ///< along dir, + away
  double los_sigma_mps = std::numeric_limits<double>::quiet_NaN();
};

struct LaserAltimeterMeasurement : MeasurementHeader {
  std::vector<BeamMeasurement> beams;
  Eigen::Matrix3d R_MS = Eigen::Matrix3d::Identity();  ///< sensor attitude
  Eigen::Vector3d p_BS_B = Eigen::Vector3d::Zero();    ///< sensor position on B (mounting)
};

struct DopplerLidarMeasurement : MeasurementHeader {
  std::vector<BeamMeasurement> beams;
  /// Least-squares velocity of S relative to the surface, in S, and its covariance.
  Eigen::Vector3d v_S_mps = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d cov_v_S = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d R_MS = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_BS_B = Eigen::Vector3d::Zero();
};

/// An image or a point cloud, written to the run folder as it is produced.
struct FrameMeasurement : MeasurementHeader {
  std::string product;  ///< path relative to the run folder (image, or frame folder); may be empty
  int valid_pixels = 0;
  Eigen::Matrix3d R_MS = Eigen::Matrix3d::Identity();  ///< sensor attitude at the frame time
  Eigen::Vector3d p_BS_B = Eigen::Vector3d::Zero();
  /// The lever arm R_MB p_BS_B at the frame time (onboard attitude knowledge).
  Eigen::Vector3d p_BS_M = Eigen::Vector3d::Zero();
};

/// A terrain-relative navigation fix: the position of the camera S (its
/// projection centre) in M, from registering an image against the onboard map
/// database. `valid` is false for a failed registration (the reason in
/// `reason`); a valid fix carries its covariance. The vehicle position follows
/// from the mounting: p_MB_M = p_MS_M - R_MS * R_BS^T * p_BS_B (R_MB known
/// onboard).
struct TrnFixMeasurement : MeasurementHeader {
  Eigen::Vector3d p_MS_M = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d cov_p_M = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Matrix3d R_MS = Eigen::Matrix3d::Identity();  ///< sensor attitude at the frame time
  Eigen::Vector3d p_BS_B = Eigen::Vector3d::Zero();    ///< sensor position on B (mounting)
  std::string method;                                  ///< registration method (orb, ncc, ...)
  std::string reason;  ///< why a fix failed; for a valid one empty or a note (outside the prior)
  int inliers = 0;
  double score = std::numeric_limits<double>::quiet_NaN();
};

using Measurement = std::variant<ImuMeasurement, AltimeterMeasurement, VelocimeterMeasurement,
                                 LaserAltimeterMeasurement, DopplerLidarMeasurement,
                                 FrameMeasurement, TrnFixMeasurement>;

/// The common fields of any measurement.
inline const MeasurementHeader& HeaderOf(const Measurement& m) {
  return std::visit([](const auto& x) -> const MeasurementHeader& { return x; }, m);
}

}  // namespace trnsim
