#pragma once
// Gravity models: potential and acceleration at a Moon-fixed point p_MQ_M.
//
// Sign convention: U is the (positive) geopotential, U = GM/r for a point mass,
// and the gravitational acceleration is a = grad U.

#include <Eigen/Core>

#include <filesystem>
#include <memory>
#include <string>

namespace trnsim {

class GravityModel {
 public:
  virtual ~GravityModel() = default;
  /// Gravitational potential U [m^2/s^2] at p_MQ_M [m].
  virtual double CalcPotential(const Eigen::Vector3d& p_MQ_M) const = 0;
  /// Gravitational acceleration a_MQ_M = grad U [m/s^2] at p_MQ_M [m].
  virtual Eigen::Vector3d CalcAcceleration(const Eigen::Vector3d& p_MQ_M) const = 0;
  /// Potential and acceleration together (one recursion for both).
  virtual void CalcPotentialAndAcceleration(const Eigen::Vector3d& p_MQ_M, double* U,
                                            Eigen::Vector3d* a) const {
    *U = CalcPotential(p_MQ_M);
    *a = CalcAcceleration(p_MQ_M);
  }
  virtual double gm() const = 0;
  /// Degree in use (0 for a point mass).
  virtual int degree() const = 0;
  /// e.g. "point-mass", "LP165P 165x165 (file ...)", "builtin LP165P 4x4".
  virtual std::string description() const = 0;
};

/// Builds the model named by `spec`: "point-mass", "builtin" (the embedded
/// low-degree LP165P terms) or a path to a .cof / SHADR .tab/.sha file;
/// degree < 0 means the file's full degree. Throws DataError / ConfigError.
std::unique_ptr<GravityModel> MakeGravityModel(const std::string& spec, int degree);

}  // namespace trnsim
